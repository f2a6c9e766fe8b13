"""The search of a manipulation task: the cheapest planned sequence of primitives within the budget.

``plan_task(task)`` goes through the candidate sequences (``solver.task.sequences``)
fewest primitives first and plans each (``grasps.plan_grasps``: a grasp for
every primitive, regrasps between; ``manipulation.assemble``: the modes
scheduled along the whole of it).  A candidate's cost is
``cost.primitive * primitives + cost.regrasp * regrasps + cost.switch * switches``;
as it is at least ``cost.primitive`` times its primitives, the search stops
once no candidate left can be cheaper than the best one planned, and returns
that one.  A primitive no grasp holds at all is remembered, and candidates
with it are skipped.

Without a plan the result says why (``status`` ``unreachable``: the goal's
face is not one the object rests on, no tumbles lead there, the yaw or the
position cannot be fixed with the primitives allowed, no grasp holds some
primitive at the least stability; ``budget``: the budget was spent first)
and how close the search came (``closest``).

The planner's worker calls it with ``progress(plans, budget)`` and
``cancelled()``; it returns a frozen ``Manipulation`` with every step and
sample for playing it back.
"""

from __future__ import annotations

import heapq
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from solver.studies.executor import Executor
from solver.task.assignment import plan_grasps
from solver.task.evaluator import BudgetSpent, Evaluator
from solver.task.floor import resting_faces
from solver.task.grasps import Failure, GraspPlan
from solver.task.manipulation import Manipulation, Step, Totals, assemble, pose_dict
from solver.task.primitives import Primitive
from solver.task.sequences import Candidate, Census, candidates
from solver.task.task_file import Task, read_task
from solver.tolerances import DEFAULT, Tolerances


def describe(prim: Primitive) -> str:
    """Describe a primitive in words (for reasons)."""
    d = prim.detail
    if prim.kind == "tumble":
        return f"tumble from face {d['from_face']} onto face {d['to_face']}"
    face = _face(prim)
    if prim.kind == "slide":
        return f"slide by ({d['vector'][0]:.3g}, {d['vector'][1]:.3g}) m on face {face}"
    return f"pivot by {d['angle_deg']:.3g} deg about a vertex of face {face}"


def _face(prim: Primitive) -> Any:
    return prim.detail.get("from_face", prim.mechanics[1])


@dataclass
class _State:
    """What the search has found so far."""

    best: tuple[tuple[Step, ...], Totals, Candidate] | None = None
    failures: list[tuple[Candidate, Failure]] = field(default_factory=list)
    hopeless: dict[tuple[Any, ...], float | None] = field(default_factory=dict)
    tried: int = 0
    current: Candidate | None = None


def _plan_candidate(ev: Evaluator, task: Task, cand: Candidate, regrasp: bool, st: _State) -> bool:
    """Plan one candidate (with or without regrasps); True when it needs a regrasp it was not given."""
    st.tried += not regrasp or task.cost.regrasp == 0.0
    st.current = cand
    plan = plan_grasps(ev, task, cand.primitives, regrasp)
    if isinstance(plan, Failure):
        if plan.needs_regrasp:
            return True
        st.failures.append((cand, plan))
        if plan.alone:
            st.hopeless[cand.primitives[plan.index].mechanics] = plan.best
        return False
    out = assemble(ev, task, cand.primitives, plan)
    if out is None:
        return False
    steps, totals = out
    if st.best is None or totals.cost < st.best[1].cost - 1e-12:
        st.best = (steps, totals, cand)
    return False


def _search(ev: Evaluator, task: Task, census: Census, st: _State) -> bool:
    """Plan the candidates by their least possible cost; True when the search ran to its end.

    A candidate is planned first without regrasps (its least cost: ``cost.primitive`` per primitive); one
    that needs a regrasp comes back with that least cost raised by ``cost.regrasp``, planned with regrasps
    only if no cheaper manipulation has been found by then.  False: the budget stopped it.
    """
    w = task.cost
    gen = candidates(task, census)
    pending = next(gen, None)
    heap: list[tuple[float, int, bool, Candidate]] = []
    order = 0
    try:
        while True:
            while pending is not None and (not heap or w.primitive * pending.count <= heap[0][0]):
                heapq.heappush(heap, (w.primitive * pending.count, order, w.regrasp == 0.0, pending))
                order += 1
                pending = next(gen, None)
            if not heap:
                return True
            bound, _k, regrasp, cand = heapq.heappop(heap)
            if st.best is not None and bound >= st.best[1].cost - 1e-12:
                return True
            if any(p.mechanics in st.hopeless for p in cand.primitives):
                continue
            if _plan_candidate(ev, task, cand, regrasp, st):
                heapq.heappush(heap, (bound + w.regrasp, order, True, cand))
                order += 1
    except BudgetSpent:
        return False


def _before_search(task: Task) -> str | None:
    """Why the goal cannot be reached whatever the fingers do, as far as the faces tell (None: it may be)."""
    faces = resting_faces(task.body)
    goal = faces[task.goal.face]
    if not goal.stable:
        return (
            f"the goal rests the object on face {goal.face}, where it does not stay at rest: "
            "its centre of mass is not over that face"
        )
    return None


def _kinematic_reason(task: Task, census: Census) -> str:
    """Why no candidate sequence exists at all."""
    faces = resting_faces(task.body)
    start, goal = faces[task.start.face].face, faces[task.goal.face].face
    depth = task.budget.primitives
    if census.paths == 0:
        if "tumble" not in task.primitives and start != goal:
            return f"the goal rests the object on face {goal}, the start on face {start}, and tumble is not allowed"
        return f"no sequence of at most {depth} tumbles over resting faces leads from face {start} to {goal}"
    if census.yaw_off:
        off = math.degrees(min(census.yaw_off))
        return f"the tumbles reach face {goal} with the yaw off by {off:.3g} deg or more, and pivot is not allowed"
    if census.outside:
        return f"every sequence of at most {depth} primitives leaves the working area"
    if census.slide_off:
        d = min(census.slide_off)
        return f"the other primitives leave the object {d:.3g} m or more from the goal, and slide is not allowed"
    return f"no sequence of at most {depth} primitives reaches the goal"


def _closest(task: Task, st: _State) -> dict[str, Any] | None:
    """How close the search came: the candidate planned furthest before it failed."""
    if not st.failures and st.current is None:
        return None
    if st.failures:
        cand, fail = max(st.failures, key=lambda cf: (cf[1].index, -math.inf if cf[1].best is None else cf[1].best))
        index, best = fail.index, fail.best
    else:
        assert st.current is not None
        cand, index, best = st.current, 0, None
    done = cand.primitives[:index]
    pose = done[-1].end if done else task.start
    failed = cand.primitives[index]
    return {
        "sequence": [p.kind for p in cand.primitives],
        "primitives_planned": index,
        "failed": {"kind": failed.kind, "what": describe(failed), "best_least_stability": best},
        "reached": pose_dict(task, pose),
        "distance_to_goal": float(np.hypot(*np.subtract(task.goal.position, pose.position))),
    }


def _failure_reason(task: Task, st: _State) -> str:
    cand, fail = max(st.failures, key=lambda cf: (cf[1].index, -math.inf if cf[1].best is None else cf[1].best))
    what = describe(cand.primitives[fail.index])
    z = task.min_stability
    if fail.alone:
        best = (
            "no placement found had a stable mode at every sample"
            if fail.best is None
            else (f"the highest least z found along it was {fail.best:.3g}")
        )
        head = f"no placement of the fingers holds the {what} at z >= {z:g}: {best}"
    else:
        head = f"the fingers cannot be regrasped for the {what} while the object stays at z >= {z:g}"
    others = len({c.primitives[f.index].mechanics for c, f in st.failures})
    return head + (f" ({len(st.failures)} candidate sequences tried, {others} primitives failed)" if others > 1 else "")


def _outcome(task: Task, ev: Evaluator, census: Census, st: _State, complete: bool, t0: float) -> Manipulation:
    search = {
        "solves": ev.plans,
        "budget": task.budget.solves,
        "candidates": st.tried,
        "complete": complete,
        "seconds": time.perf_counter() - t0,
    }
    if st.best is not None:
        steps, totals, _cand = st.best
        return Manipulation(task, "planned", None, steps, totals, None, search)
    if not complete:
        reason = f"the budget of {task.budget.solves} plans was spent after {st.tried} candidate sequences"
        return Manipulation(task, "budget", reason, (), None, _closest(task, st), search)
    if not st.failures:
        reason = _kinematic_reason(task, census) if census.built == 0 else "no candidate sequence could be scheduled"
        return Manipulation(task, "unreachable", reason, (), None, _closest(task, st), search)
    return Manipulation(task, "unreachable", _failure_reason(task, st), (), None, _closest(task, st), search)


def plan_task(
    source: Task | str | os.PathLike[str] | Mapping[str, Any],
    *,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
    cancelled: Callable[[], bool] | None = None,
    tol: Tolerances = DEFAULT,
    warm: bool = False,
) -> Manipulation:
    """Plan a manipulation task: the cheapest sequence of primitives found within the budget.

    Parameters
    ----------
    source : Task, path or dict
        A task (``read_task``), or what ``read_task`` reads.
    executor : Executor, optional
        An entered ``solver.studies.executor.Executor`` (None: this process).
    progress : callable, optional
        ``progress(plans, budget)`` as plans are solved.
    cancelled : callable, optional
        Checked as plans are solved: true stops the search with ``TaskCancelled``.
    tol : Tolerances
    warm : bool
        Warm-start the search's plans along each primitive's samples (the same z to rounding; the file's
        numbers come from cold solves either way).  Off by default: measured slower on the paper's Example 2
        (1.16x the CPU time, median of 6 interleaved pairs), as most placements stop after a sample or two.

    Returns
    -------
    Manipulation
        ``planned`` with its steps, or ``unreachable`` / ``budget`` with the reason and how close it came.
    """
    task = source if isinstance(source, Task) else read_task(source, tol=tol)
    t0 = time.perf_counter()
    ev = Evaluator(task, executor, progress, cancelled, tol, warm)
    census, st = Census(), _State()
    early = _before_search(task)
    if early is not None:
        search = {"solves": 0, "budget": task.budget.solves, "candidates": 0, "complete": True, "seconds": 0.0}
        return Manipulation(task, "unreachable", early, (), None, None, search)
    complete = _search(ev, task, census, st)
    return _outcome(task, ev, census, st, complete, t0)


def plan_sequence(
    task: Task,
    primitives: Sequence[Primitive],
    grasps: Sequence[np.ndarray] | None = None,
    *,
    executor: Executor | None = None,
    tol: Tolerances = DEFAULT,
    evaluator: Evaluator | None = None,
) -> Manipulation:
    """Plan one given sequence of primitives (say, one built by hand), with given grasps or the planner's.

    ``grasps``: per primitive the finger points (n, 3) [m]; fingers that differ between consecutive
    grasps are regrasped one at a time in the first order whose lifts hold.  The result is ``planned``
    when every sample holds at the least stability, ``unreachable`` with the reason otherwise.
    ``evaluator``: an ``Evaluator`` of the same task kept across calls (its plans are remembered).
    """
    from solver.task.grasps import hand_plan

    t0 = time.perf_counter()
    ev = evaluator if evaluator is not None else Evaluator(task, executor, tol=tol)
    st = _State()
    cand = Candidate(tuple(primitives), ())
    plan: GraspPlan | Failure | str = (
        plan_grasps(ev, task, primitives) if grasps is None else hand_plan(ev, task, primitives, grasps)
    )
    if isinstance(plan, str):
        search = {"solves": ev.plans, "budget": task.budget.solves, "candidates": 1, "complete": True, "seconds": 0.0}
        return Manipulation(task, "unreachable", plan, (), None, None, search)
    if isinstance(plan, Failure):
        st.failures.append((cand, plan))
    else:
        out = assemble(ev, task, primitives, plan)
        if out is not None:
            st.best = (*out, cand)
    return _outcome(task, ev, Census(built=1), st, True, t0)


__all__ = ["describe", "plan_sequence", "plan_task"]
