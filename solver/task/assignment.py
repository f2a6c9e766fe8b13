"""Grasps for a sequence of primitives: a pool of grasps, and the assignment with the fewest regrasps.

``plan_grasps`` plans the fingers along a candidate manipulation in three
stages:

1. **Cover.** The primitives, hardest first (the most distinct samples: a
   tumble before a slide), each get grasps from a placement search along
   their own samples (``Planner.search``, all fingers placed, seeded with the
   grasps so far) unless a grasp found already holds them.  A primitive no
   grasp holds makes the sequence fail (``Failure.alone``).
2. **Assign.** Every grasp of the pool is checked on every primitive
   (``Planner.holds``: every sample at or above the least stability, the
   fingers on faces off the floor and clear of it), and dynamic programming
   picks one per primitive with the fewest fingers moved between them (each
   a regrasp; from the scenario's grasp too when the fingers start there).
3. **Refine.** Where the assignment regrasps, a search along both sides of
   the regrasp (seeded with both grasps) looks for one grasp that holds
   them all, and, when several fingers move, searches that move fewer
   (the others held) look for cheaper regrasps; then the assignment is made
   again.  Every regrasp left is checked finger by finger with the object at
   rest (``Planner.regrasp``); one that cannot be made is barred and the
   assignment made again.

With ``regrasp`` False a sequence that needs a regrasp fails with
``needs_regrasp`` (the search comes back to it when regrasps can pay).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from solver.task.evaluator import Evaluator
from solver.task.grasps import CHOICES, Failure, GraspPlan, Planner, Regrasp, start_grasp
from solver.task.primitives import Primitive
from solver.task.samples import Grasp
from solver.task.task_file import Task

#: An assignment: per primitive the index of its grasp in the pool.
Assignment = tuple[int, ...]


def _add(pool: list[Grasp], found: Sequence[Grasp]) -> None:
    """Add the first ``CHOICES`` of ``found`` that are not in the pool yet."""
    for g in found[:CHOICES]:
        if all(g.differs(h) for h in pool):
            pool.append(g)


def _cover(pl: Planner, pool: list[Grasp]) -> Failure | None:
    """Search grasps for every primitive no grasp of the pool holds, hardest first (stage 1)."""
    order = sorted(range(len(pl.prims)), key=lambda i: (-len(pl.fams[i].data), i))
    for i in order:
        if any(pl.holds(g, i) for g in pool):
            continue
        base = pool[0] if pool else start_grasp(pl.task)
        found = pl.search([i], base, tuple(range(base.n)), seeds=pool)
        if not found:
            return Failure(i, pl.best.get(i), pl.searched)
        _add(pool, found)
    return None


def _assign(
    pl: Planner, pool: list[Grasp], start: Grasp | None, barred: set[tuple[int, int, int]]
) -> Assignment | None:
    """Return the assignment with the fewest fingers moved (stage 2), None when none exists.

    ``barred``: transitions (primitive, grasp before, grasp after) that cannot be made.  Ties go to the
    earlier grasps of the pool (the larger least z of their search).
    """
    m, count = len(pl.prims), len(pool)
    ok = [[pl.holds(g, j) for g in pool] for j in range(m)]
    cost: list[float] = [float(len(start.differs(g))) if start is not None else 0.0 for g in pool]
    cost = [c if ok[0][k] and (0, -1, k) not in barred else math.inf for k, c in enumerate(cost)]
    back: list[list[int]] = []
    for j in range(1, m):
        new: list[float] = [math.inf] * count
        arg = [0] * count
        for b in range(count):
            if not ok[j][b]:
                continue
            for a in range(count):
                step = 0 if a == b else len(pool[a].differs(pool[b]))
                c = cost[a] + step + (math.inf if (j, a, b) in barred else 0)
                if c < new[b]:
                    new[b], arg[b] = c, a
        cost, back = new, [*back, arg]
    if not cost or min(cost) == math.inf:
        return None
    k = min(range(count), key=lambda i: (cost[i], i))
    out = [k]
    for arg in reversed(back):
        k = arg[k]
        out.append(k)
    return tuple(reversed(out))


def _moves(pool: list[Grasp], start: Grasp | None, a: Assignment) -> list[tuple[int, Grasp, Grasp]]:
    """Return the regrasps of an assignment: (before primitive j, grasp before, grasp after)."""
    out = []
    if start is not None and start.differs(pool[a[0]]):
        out.append((0, start, pool[a[0]]))
    for j in range(1, len(a)):
        if a[j] != a[j - 1]:
            out.append((j, pool[a[j - 1]], pool[a[j]]))
    return out


def _runs(a: Assignment, j: int) -> tuple[list[int], list[int]]:
    """Return the primitives held by the grasp before a change at j, and by the one after."""
    lo = j - 1
    while lo > 0 and a[lo - 1] == a[j - 1]:
        lo -= 1
    hi = j
    while hi + 1 < len(a) and a[hi + 1] == a[j]:
        hi += 1
    return list(range(lo, j)), list(range(j, hi + 1))


def _refine(pl: Planner, pool: list[Grasp], start: Grasp | None, a: Assignment, partial: bool) -> bool:
    """Search grasps that save regrasps of the assignment (stage 3); True when the pool grew."""
    size = len(pool)
    for j, before, after in _moves(pool, start, a):
        if j > 0:  # one grasp for both sides of the regrasp
            left, right = _runs(a, j)
            _add(pool, pl.search([*left, *right], before, tuple(range(before.n)), seeds=[after]))
        moved = before.differs(after)
        if partial and len(moved) > 1:  # fewer fingers moved, the others held
            _, right = _runs(a, j) if j > 0 else ([], [k for k in range(len(a)) if a[k] == a[0]])
            for k in range(1, len(moved)):
                for move in itertools.combinations(moved, k):
                    _add(pool, pl.search(right, before, move, seeds=[after]))
    return len(pool) > size


def _verified(pl: Planner, pool: list[Grasp], start: Grasp | None, a: Assignment) -> list[tuple[Regrasp, ...]] | int:
    """Make the regrasps of an assignment finger by finger; the index of the first that cannot be made."""
    steps: list[tuple[Regrasp, ...]] = [() for _ in a]
    for j, before, after in _moves(pool, start, a):
        pose = pl.prims[j - 1].end if j > 0 else pl.task.start
        made = pl.regrasp(pose, before, after)
        if made is None:
            return j
        steps[j] = made
    return steps


def plan_grasps(ev: Evaluator, task: Task, prims: Sequence[Primitive], regrasp: bool = True) -> GraspPlan | Failure:
    """Plan the grasps and regrasps of the primitives in order (see the module docstring), or say what failed.

    ``regrasp`` False: without regrasps (a failure that ``needs_regrasp`` where one would be needed).
    """
    pl = Planner(ev, task, prims)
    start = start_grasp(task) if task.start_grasp == "scenario" else None
    pool: list[Grasp] = [] if start is None else [start]
    failed = _cover(pl, pool)
    if failed is not None:
        return failed
    barred: set[tuple[int, int, int]] = set()
    refined, last = False, 0
    while True:
        a = _assign(pl, pool, start, barred)
        if a is None:  # every assignment needs a regrasp that cannot be made
            return Failure(last, pl.best.get(last), pl.searched, alone=False)
        moves = _moves(pool, start, a)
        if moves and not refined:
            refined = True
            if _refine(pl, pool, start, a, partial=regrasp):
                continue
        if moves and not regrasp:
            return Failure(moves[0][0], pl.best.get(moves[0][0]), pl.searched, alone=False, needs_regrasp=True)
        steps = _verified(pl, pool, start, a)
        if isinstance(steps, int):
            last = steps
            barred.add((last, a[last - 1] if last > 0 else -1, a[last]))
            continue
        return GraspPlan(tuple(pool[k] for k in a), tuple(steps))


__all__ = ["plan_grasps"]
