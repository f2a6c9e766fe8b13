"""Grasps along a sequence of primitives: where the fingers go for each one, and the regrasps between.

Along a candidate manipulation (its primitives in order) the fingers keep
their grasp as long as it holds: every sample of the next primitive at or
above the least stability (``Evaluator.holds``).  When it does not:

- while the fingers have not been regrasped yet and started off the object,
  a grasp is searched that holds the whole stretch so far and the new
  primitive (the placement search along all their samples, seeded with the
  grasp so far): no regrasp;
- otherwise the fingers are regrasped: first moving one finger (each in
  turn, the others held), then two, ... then all of them, each a placement
  search along the new primitive's samples.  A regrasp moves its fingers one
  at a time, the object at rest on the floor; each lift is checked as a plan
  of the object held by the fingers that stay, at or above the least
  stability, in some order of the fingers.

Among the grasps a search finds, the one that also holds the most of the
primitives after it is taken (then the largest least z).  Fingers never touch
a face that lies on the floor at some sample of their primitives, nor a face
the task does not allow.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from solver.mechanics.faces import faces_of
from solver.studies.placement import Placement
from solver.studies.stability_map import PointResult
from solver.task.evaluator import Evaluator, Family, family
from solver.task.floor import Pose, rotation_of
from solver.task.primitives import Primitive
from solver.task.samples import Grasp, finger_entries, grasp_from_points, sample_data, solved_data
from solver.task.task_file import Task

#: Grasps of a search compared for how many following primitives they hold.
CHOICES = 4


@dataclass(frozen=True)
class Regrasp:
    """One finger moved with the object at rest in ``pose``: from ``before`` to ``after`` (grasps)."""

    finger: int
    pose: Pose
    before: Grasp
    after: Grasp


@dataclass(frozen=True)
class GraspPlan:
    """Grasps for a sequence: ``grasps[i]`` holds primitive i; ``regrasps[i]`` come just before it."""

    grasps: tuple[Grasp, ...]
    regrasps: tuple[tuple[Regrasp, ...], ...]


@dataclass(frozen=True)
class Failure:
    """No grasp holds primitive ``index`` at the least stability; ``best`` is the highest least z found.

    ``alone``: no grasp of all the fingers holds the primitive at all (so no sequence with it can be
    planned); otherwise the grasps found could not be reached by a regrasp.  ``needs_regrasp``: the
    sequence was planned without regrasps, and it needs one here.
    """

    index: int
    best: float | None
    searched: int
    alone: bool = True
    needs_regrasp: bool = False


def start_grasp(task: Task) -> Grasp:
    """Return the scenario's own finger points as a grasp (the start grasp of ``start_grasp: scenario``)."""
    return grasp_from_points(task.body, np.array([f.point for f in task.scenario.fingers]))


def usable_faces(task: Task, prims: Sequence[Primitive]) -> list[int]:
    """Return the body faces fingers may touch along ``prims``: allowed, and on the floor at no sample."""
    floor = {f for p in prims for f in p.floor_faces}
    allowed = range(len(faces_of(task.body))) if task.allow_faces is None else task.allow_faces
    return [f for f in allowed if f not in floor]


def family_of(task: Task, prim: Primitive) -> Family:
    """Return the samples of ``prim`` as the planner solves them (the scenario's fingers standing in)."""
    read = task.scenario.data
    out = []
    for s in prim.samples:
        data = sample_data(read, s.rotation, prim.motion() if s.moving else None, list(read["fingers"]))
        out.append(solved_data(data, s.rotation))
    return family(out)


def rest_data(task: Task, pose: Pose, grasp: Grasp, present: Sequence[int]) -> dict[str, object]:
    """Return the solved scenario of the object at rest in ``pose`` held by the fingers ``present``."""
    R = rotation_of(task.body, pose)
    data = sample_data(task.scenario.data, R, None, finger_entries(task.scenario.data["fingers"], grasp, present))
    return solved_data(data, R)


def _joined(families: Sequence[Family]) -> Family:
    return family([d for f in families for d in f.data])


def _found(result: Placement, base: Grasp, move: tuple[int, ...], floor: float) -> list[tuple[Grasp, PointResult]]:
    """Return the placements of a search at or above the floor, as grasps (``base`` with ``move`` placed)."""
    out = []
    for p in result.placements:
        if p.result.stability is None or p.result.stability < floor:
            continue
        P, N, F = base.points.copy(), base.normals.copy(), list(base.faces)
        for j, i in enumerate(move):
            P[i], N[i], F[i] = p.points[j], p.normals[j], p.faces[j]
        out.append((Grasp(P, N, tuple(F)), p.result))
    return out


class _Planner:
    """The greedy grasp planning of one sequence (see the module docstring)."""

    def __init__(self, ev: Evaluator, task: Task, prims: Sequence[Primitive]) -> None:
        self.ev, self.task, self.prims = ev, task, list(prims)
        self.fams = [family_of(task, p) for p in prims]
        self.faces = [set(usable_faces(task, [p])) for p in prims]
        self.best: dict[int, float] = {}  # per primitive, the highest least z a search found for it
        self.searched = 0

    def on_faces(self, g: Grasp, i: int) -> bool:
        return all(f in self.faces[i] for f in g.faces)

    def clear(self, g: Grasp, i: int) -> bool:
        """Every fingertip at least the task's clearance above the floor at every sample of primitive i."""
        for s in self.prims[i].samples:
            up = s.rotation[2]
            low = float(np.min(self.task.body.hull_vertices @ up))
            if float(np.min(g.points @ up)) - low < self.task.clearance - 1e-12:
                return False
        return True

    def holds(self, g: Grasp, i: int) -> bool:
        if not self.on_faces(g, i) or not self.clear(g, i):
            return False
        r = self.ev.holds(g, self.fams[i])
        return r.stability is not None and r.stability >= self.ev.floor

    def run(self, g: Grasp, i: int) -> int:
        """How many primitives from i on ``g`` holds in a row."""
        k = i
        while k < len(self.prims) and self.holds(g, k):
            k += 1
        return k - i

    def search(
        self, i: int, fams: Sequence[Family], base: Grasp, move: tuple[int, ...], faces: set[int]
    ) -> list[Grasp]:
        """Return the grasps at or above the floor that a search for fingers ``move`` finds.

        ``base`` holds the other fingers, and seeds the search when its fingers are on ``faces``.
        """
        fam = _joined(fams)
        seeds = [base] if all(base.faces[i] in faces for i in move) else []
        result = self.ev.search(fam, base, move, sorted(faces), seeds=seeds)
        self.searched += result.solves
        top = result.placements[0].result.stability if result.placements else None
        if top is not None and top > self.best.get(i, -math.inf):
            self.best[i] = top
        found = _found(result, base, move, self.ev.floor)
        for g, r in found:
            self.ev.remember(fam, g, r)
        return [g for g, _r in found]

    def choose(self, options: list[Grasp], i: int) -> Grasp | None:
        """Return the option that holds the most primitives after i (then the first: the largest least z)."""
        if not options:
            return None
        ranked = [(self.run(g, i + 1), -k, g) for k, g in enumerate(options[:CHOICES])]
        return max(ranked, key=lambda t: (t[0], t[1]))[2]

    def regrasp(self, pose: Pose, old: Grasp, new: Grasp) -> tuple[Regrasp, ...] | None:
        """Return the fingers that differ moved one at a time, in the first order whose every lift holds."""
        moving = old.differs(new)
        for order in itertools.permutations(moving):
            cur, steps, ok = old, [], True
            for i in order:
                present = [j for j in range(old.n) if j != i]
                (r,) = self.ev.exhaustive([rest_data(self.task, pose, cur, present)])
                if r.best.stability is None or r.best.stability < self.ev.floor:
                    ok = False
                    break
                nxt = cur.moved(new, [i])
                steps.append(Regrasp(i, pose, cur, nxt))
                cur = nxt
            if ok:
                return tuple(steps)
        return None


def _first_stretch(pl: _Planner, i: int, held: Grasp, stretch: list[int]) -> Grasp | None:
    """Return a grasp of all fingers that holds primitives ``stretch`` and i (no regrasp yet, fingers started off)."""
    faces = set.intersection(*(pl.faces[k] for k in [*stretch, i]))
    options = pl.search(i, [pl.fams[k] for k in [*stretch, i]], held, tuple(range(held.n)), faces)
    return pl.choose(options, i)


def _new_grasp(pl: _Planner, i: int, held: Grasp) -> tuple[Grasp, tuple[Regrasp, ...]] | bool:
    """Regrasp before primitive i, the fewest fingers moved (each subset's own search), in a feasible order.

    Without one: whether some grasp of all the fingers holds the primitive (its regrasp failing).
    """
    pose = pl.prims[i - 1].end if i > 0 else pl.task.start
    n = held.n
    options: list[Grasp] = []
    for k in range(1, n + 1):
        for move in itertools.combinations(range(n), k):
            faces = pl.faces[i]
            if any(held.faces[j] not in faces for j in range(n) if j not in move):
                continue
            options = pl.search(i, [pl.fams[i]], held, move, faces)
            for g in sorted(options[:CHOICES], key=lambda g: -pl.run(g, i)):
                steps = pl.regrasp(pose, held, g)
                if steps is not None:
                    return g, steps
    return bool(options)


def plan_grasps(ev: Evaluator, task: Task, prims: Sequence[Primitive], regrasp: bool = True) -> GraspPlan | Failure:
    """Grasps and regrasps for the primitives in order (see the module docstring), or the first failure.

    ``regrasp`` False: without regrasps (a failure that ``needs_regrasp`` where one would be needed).
    """
    pl = _Planner(ev, task, prims)
    held = start_grasp(task) if task.start_grasp == "scenario" else None
    regrasped = task.start_grasp == "scenario"
    grasps: list[Grasp] = []
    regrasps: list[tuple[Regrasp, ...]] = []
    for i in range(len(prims)):
        if held is not None and pl.holds(held, i):
            grasps.append(held)
            regrasps.append(())
            continue
        if not regrasped:
            stretch = list(range(i))
            got = _first_stretch(pl, i, held if held is not None else start_grasp(task), stretch)
            if got is not None:
                grasps = [got] * i + [got]
                regrasps.append(())
                held = got
                continue
            if not stretch:  # nothing holds the first primitive by itself
                return Failure(i, pl.best.get(i), pl.searched)
        assert held is not None
        if not regrasp:
            return Failure(i, pl.best.get(i), pl.searched, alone=False, needs_regrasp=True)
        new = _new_grasp(pl, i, held)
        if isinstance(new, bool):
            return Failure(i, pl.best.get(i), pl.searched, alone=not new)
        held, steps = new
        regrasped = True
        grasps.append(held)
        regrasps.append(steps)
    return GraspPlan(tuple(grasps), tuple(regrasps))


def hand_plan(ev: Evaluator, task: Task, prims: Sequence[Primitive], points: Sequence[np.ndarray]) -> GraspPlan | str:
    """Check given grasps (finger points (n, 3) per primitive): the plan, or why not in words.

    Each grasp must hold its primitive, and each change must be a feasible regrasp.
    """
    if len(points) != len(prims):
        return f"{len(points)} grasps for {len(prims)} primitives"
    pl = _Planner(ev, task, prims)
    held = start_grasp(task) if task.start_grasp == "scenario" else None
    grasps: list[Grasp] = []
    regrasps: list[tuple[Regrasp, ...]] = []
    for i, P in enumerate(points):
        g = grasp_from_points(task.body, np.asarray(P, dtype=float))
        if not pl.holds(g, i):
            return f"the grasp of primitive {i} does not hold it at z >= {task.min_stability:g}"
        steps: tuple[Regrasp, ...] = ()
        if held is not None and held.differs(g):
            found = pl.regrasp(pl.prims[i - 1].end if i > 0 else task.start, held, g)
            if found is None:
                return f"no order of moving the fingers regrasps them before primitive {i}"
            steps = found
        grasps.append(g)
        regrasps.append(steps)
        held = g
    return GraspPlan(tuple(grasps), tuple(regrasps))


__all__ = [
    "Failure",
    "GraspPlan",
    "Regrasp",
    "family_of",
    "hand_plan",
    "plan_grasps",
    "rest_data",
    "start_grasp",
    "usable_faces",
]
