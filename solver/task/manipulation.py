"""A planned manipulation: its steps and samples, the modes scheduled along all of it, the file.

``assemble`` turns a sequence of primitives and its grasps (``solver.task.grasps``)
into steps: each regrasp (one finger moved, the object at rest) and each
primitive, with every sample's complete scenario.  Every sample is solved
exhaustively (cold), and the modes are scheduled along the whole
manipulation at once (``solver.studies.schedule``, with the lifted fingers
of regrasps absent): the fewest finger-mode switches, then the largest sum
of z, among the combinations at or above max(min_stability, min_fraction z*)
at each sample.  ``Manipulation.to_dict()`` is the ``graspless-manipulation/1``
file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.io.plan_file import Choice
from solver.modes import Mode
from solver.studies import schedule as sch
from solver.studies.sweep import SampleResult
from solver.task.evaluator import Evaluator
from solver.task.floor import Pose, resting_faces, rotation_of
from solver.task.grasps import GraspPlan
from solver.task.primitives import Primitive
from solver.task.rotations import axis_angle
from solver.task.samples import Grasp, finger_entries, sample_data, solved_data
from solver.task.task_file import Task

FloatArray = NDArray[np.float64]
MANIPULATION_FORMAT = "graspless-manipulation/1"
STATUSES = ("planned", "unreachable", "budget")


@dataclass(frozen=True, eq=False)
class Sample:
    """One sample of a step: its complete scenario, where the object is, the fingers and their schedule.

    ``fingers``: the task's fingers touching the object (the scenario's fingers, in this order);
    ``points``: per task finger its point (3,) [m] or None when lifted; ``modes`` and ``f_com`` [N] of the
    touching fingers; ``stability`` the scheduled combination's z.  ``turned`` [rad]: a tumble's or
    pivot's turn so far.
    """

    scenario: dict[str, Any]
    rotation: FloatArray
    position: tuple[float, float]
    fingers: tuple[int, ...]
    points: tuple[tuple[float, float, float] | None, ...]
    modes: tuple[Mode, ...]
    f_com: tuple[float | None, ...]
    stability: float
    moving: bool
    turned: float

    def to_dict(self) -> dict[str, Any]:
        """Return the sample as in the manipulation file."""
        return {
            "scenario": self.scenario,
            "position": [float(self.position[0]) + 0.0, float(self.position[1]) + 0.0],
            "fingers": list(self.fingers),
            "finger_points": [None if p is None else [float(v) + 0.0 for v in p] for p in self.points],
            "modes": [m.value for m in self.modes],
            "f_com": [None if f is None else float(f) + 0.0 for f in self.f_com],
            "stability": float(self.stability),
            "moving": self.moving,
            "turned_deg": math.degrees(self.turned),
        }


@dataclass(frozen=True, eq=False)
class Step:
    """One step: ``kind`` (``slide``, ``tumble``, ``pivot`` or ``regrasp``), its samples and details."""

    kind: str
    samples: tuple[Sample, ...]
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def least_stability(self) -> float:
        """The least scheduled z over the step's samples."""
        return min(s.stability for s in self.samples)

    def to_dict(self) -> dict[str, Any]:
        """Return the step as in the manipulation file."""
        return {
            "kind": self.kind,
            **self.detail,
            "least_stability": self.least_stability,
            "samples": [s.to_dict() for s in self.samples],
        }


@dataclass(frozen=True)
class Totals:
    """The counts of a manipulation and its cost (``Cost.of``)."""

    primitives: int
    regrasps: int
    switches: int
    least_stability: float
    cost: float

    def to_dict(self) -> dict[str, Any]:
        """Return the ``totals`` of the file."""
        return {
            "primitives": self.primitives,
            "regrasps": self.regrasps,
            "switches": self.switches,
            "least_stability": self.least_stability,
            "cost": self.cost,
        }


@dataclass(frozen=True, eq=False)
class Manipulation:
    """The outcome of ``plan_task``: ``status`` ``planned`` (with its steps), ``unreachable`` or ``budget``.

    ``reason`` says why there is no plan; ``closest`` how close the search came; ``search`` what it spent.
    """

    task: Task
    status: str
    reason: str | None
    steps: tuple[Step, ...]
    totals: Totals | None
    closest: dict[str, Any] | None
    search: dict[str, Any]

    @property
    def planned(self) -> bool:
        """Whether a manipulation was found."""
        return self.status == "planned"

    def samples(self) -> list[Sample]:
        """Every sample in order, step after step."""
        return [s for st in self.steps for s in st.samples]

    def to_dict(self) -> dict[str, Any]:
        """Return the ``graspless-manipulation/1`` file."""
        return {
            "format": MANIPULATION_FORMAT,
            "task": self.task.name,
            "status": self.status,
            "reason": self.reason,
            "start": pose_dict(self.task, self.task.start),
            "goal": pose_dict(self.task, self.task.goal),
            "steps": [s.to_dict() for s in self.steps],
            "totals": None if self.totals is None else self.totals.to_dict(),
            "closest": self.closest,
            "search": self.search,
            "task_file": self.task.to_dict(),
        }

    def to_json(self, indent: int | None = 1) -> str:
        """Return the file as strict JSON text."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)


def pose_dict(task: Task, pose: Pose) -> dict[str, Any]:
    """Return a pose as in the file: its rotation (axis, degrees), position, resting face and yaw."""
    axis, angle = axis_angle(rotation_of(task.body, pose))
    return {
        "rotation": {"axis": axis, "angle_deg": angle},
        "position": [pose.position[0], pose.position[1]],
        "face": resting_faces(task.body)[pose.face].face,
        "yaw_deg": math.degrees(pose.yaw),
    }


@dataclass(frozen=True)
class _Draft:
    """A sample before its schedule: the file's scenario, the solved one, and where things are."""

    data: dict[str, Any]
    solved: dict[str, Any]
    rotation: FloatArray
    position: tuple[float, float]
    present: tuple[int, ...]
    grasp: Grasp
    moving: bool
    turned: float


def _drafts(task: Task, prims: Sequence[Primitive], plan: GraspPlan) -> list[tuple[str, dict[str, Any], list[_Draft]]]:
    """Every step's samples in order, unscheduled."""
    fingers = task.scenario.data["fingers"]
    n = task.scenario.n
    out: list[tuple[str, dict[str, Any], list[_Draft]]] = []
    for prim, grasp, regrasps in zip(prims, plan.grasps, plan.regrasps, strict=True):
        for rg in regrasps:
            present = tuple(j for j in range(n) if j != rg.finger)
            R = rotation_of(task.body, rg.pose)
            data = sample_data(task.scenario.data, R, None, finger_entries(fingers, rg.before, present))
            draft = _Draft(data, solved_data(data, R), R, rg.pose.position, present, rg.before, False, 0.0)
            detail = {
                "finger": rg.finger,
                "from": rg.before.points[rg.finger].tolist(),
                "to": rg.after.points[rg.finger].tolist(),
                "from_face": rg.before.faces[rg.finger],
                "to_face": rg.after.faces[rg.finger],
            }
            out.append(("regrasp", detail, [draft]))
        entries = finger_entries(fingers, grasp, range(n))
        drafts = []
        for s in prim.samples:
            data = sample_data(task.scenario.data, s.rotation, prim.motion() if s.moving else None, entries)
            solved = solved_data(data, s.rotation)
            drafts.append(_Draft(data, solved, s.rotation, s.position, tuple(range(n)), grasp, s.moving, s.turned))
        out.append((prim.kind, dict(prim.detail), drafts))
    return out


def _stage(task: Task, r: SampleResult, present: tuple[int, ...], n: int, stable_z: float) -> list[tuple[int, Any]]:
    """Return the eligible combinations of a sample: (index into ``admissible``, (force mask over every finger, z))."""
    zs = [a.stability for a in r.admissible]
    el = sch.eligible(zs, r.best.stability, task.min_stability, task.min_fraction, stable_z)
    out = []
    for i in el:
        mask = [False] * n
        for j, m in zip(present, r.admissible[i].modes, strict=True):
            mask[j] = m is Mode.FORCE
        out.append((i, (tuple(mask), float(r.admissible[i].stability or 0.0))))
    return out


def _point(d: _Draft, j: int) -> tuple[float, float, float] | None:
    if j not in d.present:
        return None
    x, y, z = (float(v) for v in d.grasp.points[j])
    return x, y, z


def _sample(d: _Draft, choice: Choice, n: int) -> Sample:
    points = tuple(_point(d, j) for j in range(n))
    z = float(choice.stability or 0.0)
    return Sample(d.data, d.rotation, d.position, d.present, points, choice.modes, choice.f_com, z, d.moving, d.turned)


def assemble(
    ev: Evaluator, task: Task, prims: Sequence[Primitive], plan: GraspPlan
) -> tuple[tuple[Step, ...], Totals] | None:
    """Return the steps of a planned sequence and their totals, the modes scheduled along all of it.

    None when some sample has no eligible combination (it cannot be scheduled at the least stability).
    """
    n = task.scenario.n
    groups = _drafts(task, prims, plan)
    drafts = [d for _k, _det, ds in groups for d in ds]
    results = ev.exhaustive([d.solved for d in drafts])
    stages = [_stage(task, r, d.present, n, ev.tol.stable_z) for r, d in zip(results, drafts, strict=True)]
    if any(not s for s in stages):
        return None
    present = [tuple(j in d.present for j in range(n)) for d in drafts]
    result = sch.schedule([[c for _i, c in s] for s in stages], present)
    chosen = [results[k].admissible[stages[k][c][0]] for k, c in enumerate(result.chosen) if c is not None]
    steps, k = [], 0
    for kind, detail, ds in groups:
        samples = tuple(_sample(d, chosen[k + j], n) for j, d in enumerate(ds))
        k += len(ds)
        steps.append(Step(kind, samples, detail))
    counts = (len(prims), sum(len(r) for r in plan.regrasps), result.switches)
    least = min(s.least_stability for s in steps)
    return tuple(steps), Totals(*counts, least, task.cost.of(*counts))


__all__ = ["MANIPULATION_FORMAT", "STATUSES", "Manipulation", "Sample", "Step", "Totals", "assemble", "pose_dict"]
