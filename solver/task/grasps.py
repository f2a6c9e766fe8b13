"""Grasps on the object along primitives: which grasp holds which primitive, the searches, the regrasps.

A grasp **holds** a primitive when its fingers are on faces that touch the
floor at no sample (and that the task allows), every fingertip stays the
task's clearance above the floor, and every sample of the primitive is at
or above the least stability with the fingers there (``Evaluator.holds``).
Grasps come from placement searches along a primitive's samples, or several
primitives' (``Planner.search``).  A **regrasp** moves fingers one at a time
with the object at rest on the floor; each lift is checked as a plan of the
object held by the fingers that stay, at or above the least stability, in
the first order of the fingers where every lift holds (``Planner.regrasp``).
How grasps are assigned to the primitives of a sequence is
``solver.task.assignment``'s.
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

#: The grasps of a search kept in the pool (the best ones by their least z).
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


class Planner:
    """What grasp planning asks of one sequence: which grasp holds which primitive, searches, regrasps."""

    def __init__(self, ev: Evaluator, task: Task, prims: Sequence[Primitive]) -> None:
        self.ev, self.task, self.prims = ev, task, list(prims)
        self.fams = [family_of(task, p) for p in prims]
        self.faces = [set(usable_faces(task, [p])) for p in prims]
        self.best: dict[int, float] = {}  # per primitive, the highest least z a search found for it
        self.searched = 0

    def on_faces(self, g: Grasp, i: int) -> bool:
        """Whether every finger of ``g`` is on a face primitive i lets fingers touch."""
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
        """Whether ``g`` holds primitive i (see the module docstring)."""
        if not self.on_faces(g, i) or not self.clear(g, i):
            return False
        r = self.ev.holds(g, self.fams[i])
        return r.stability is not None and r.stability >= self.ev.floor

    def search(
        self, run: Sequence[int], base: Grasp, move: tuple[int, ...], seeds: Sequence[Grasp] = ()
    ) -> list[Grasp]:
        """Return the grasps at or above the floor that a search for fingers ``move`` finds along primitives ``run``.

        ``base`` holds the other fingers; ``seeds`` (and ``base``) whose fingers are on the faces all those
        primitives allow seed the search.  The highest least z found counts for the run's first primitive.
        """
        i = run[0]
        fam = _joined([self.fams[k] for k in run])
        faces = set.intersection(*(self.faces[k] for k in run))
        starts = [g for g in (base, *seeds) if all(g.faces[j] in faces for j in move)]
        result = self.ev.search(fam, base, move, sorted(faces), seeds=starts)
        self.searched += result.solves
        top = result.placements[0].result.stability if result.placements else None
        if top is not None and top > self.best.get(i, -math.inf):
            self.best[i] = top
        found = _found(result, base, move, self.ev.floor)
        for g, r in found:
            self.ev.remember(fam, g, r)
        return [g for g, _r in found]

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


def hand_plan(ev: Evaluator, task: Task, prims: Sequence[Primitive], points: Sequence[np.ndarray]) -> GraspPlan | str:
    """Check given grasps (finger points (n, 3) per primitive): the plan, or why not in words.

    Each grasp must hold its primitive, and each change must be a feasible regrasp.
    """
    if len(points) != len(prims):
        return f"{len(points)} grasps for {len(prims)} primitives"
    pl = Planner(ev, task, prims)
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
    "Planner",
    "Regrasp",
    "family_of",
    "hand_plan",
    "rest_data",
    "start_grasp",
    "usable_faces",
]
