"""Reading ``graspless-task/1`` files into a checked, frozen ``Task``.

A task names a scenario (the object, the floor's friction, the fingers with
their mu and f_max: the fingers available), the start and goal of the object
on the floor, the tolerances of the goal, the primitives allowed, the working
area, the least stability to keep along the way, the cost weights and a
budget.  Every violation raises ``TaskError`` (a ``solver.ScenarioError``)
naming the task's key in dotted form (``goal.position``,
``scenario.fingers[1].point``) and the reason; nothing is planned.

A start or goal is ``{"rotation": {"axis": [...], "angle_deg": a},
"position": [x, y]}`` (the object's rotation, object to world, as in a
scenario's ``pose``; where the object frame's origin stands over the floor)
or ``{"face": i, "yaw_deg": y, "position": [x, y]}`` (a face index as in the
map files, turned down by the least rotation, then turned by the yaw about
the vertical).  Either must rest the object on a face of its convex hull
within the angle tolerance.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.fields import brief, mapping, number, vector
from solver.io.reading import parse_scenario_json, read_scenario_file
from solver.io.scenario import Scenario, load_scenario, rotation_matrix
from solver.task.floor import Pose, footprint, pose_of, resting_faces, rotation_of
from solver.task.primitives import KINDS
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

TASK_FORMAT = "graspless-task/1"
#: The most primitives a manipulation may have (``budget.primitives``).
MAX_PRIMITIVES = 12
#: The primitives a task allows when it does not say.
DEFAULT_PRIMITIVES = ("slide", "tumble")


class TaskError(ScenarioError):
    """A task breaks ``graspless-task/1``: ``key`` names the task's key, ``reason`` says why."""


@dataclass(frozen=True)
class Cost:
    """The cost weights: per primitive, per regrasp (one finger moved), per finger-mode switch."""

    primitive: float = 1.0
    regrasp: float = 1.0
    switch: float = 1.0

    def of(self, primitives: int, regrasps: int, switches: int) -> float:
        """Return the cost of a manipulation with these counts."""
        return self.primitive * primitives + self.regrasp * regrasps + self.switch * switches


@dataclass(frozen=True)
class Budget:
    """What the search may spend: plans solved, primitives in a manipulation, placements per grasp search."""

    solves: int = 20000
    primitives: int = 4
    placements: int = 120


@dataclass(frozen=True, eq=False)
class Task:
    """A checked task (see the module docstring); ``to_dict()`` gives it back as read.

    Attributes
    ----------
    scenario : Scenario
        The task's scenario as read: its fingers are the fingers available.
    start, goal : Pose
        On resting faces (``solver.task.floor``); the start snapped onto its face, the goal as given.
    goal_rotation : (3, 3) float
        The goal's rotation as given.
    position_tolerance : float
        [m], how far the end may stand from the goal's position.
    angle_tolerance : float
        [rad], the largest angle between the end's rotation and the goal's.
    primitives : tuple of str
        The primitives allowed (``slide``, ``tumble``, ``pivot``).
    min_stability, min_fraction : float
        Every sample keeps z >= max(min_stability, min_fraction * its best z).
    step : float
        [rad], the largest turn between samples of a tumble or pivot.
    area : ((float, float), (float, float)) or None
        The working area's x and y ranges [m]: every hull vertex stays inside.
    start_grasp : str
        ``free`` (the fingers start off the object) or ``scenario`` (at the scenario's points).
    allow_faces : tuple of int or None
        Faces the fingers may touch (None: all).
    margin : float or None
        [m] how close a finger may come to its face's edges (None: 2 % of the largest extent).
    clearance : float
        [m] the least height of a fingertip above the floor at every sample.
    """

    name: str
    scenario: Scenario
    start: Pose
    goal: Pose
    goal_rotation: FloatArray
    position_tolerance: float
    angle_tolerance: float
    primitives: tuple[str, ...]
    min_stability: float
    min_fraction: float
    cost: Cost
    budget: Budget
    step: float
    area: tuple[tuple[float, float], tuple[float, float]] | None
    start_grasp: str
    allow_faces: tuple[int, ...] | None
    margin: float | None
    clearance: float
    seed: int
    data: Mapping[str, Any]

    @property
    def body(self) -> Any:
        """The object (``solver.mechanics.geometry.Body``)."""
        return self.scenario.body

    def to_dict(self) -> dict[str, Any]:
        """Return the task as read: its scenario embedded as read (defaults filled in)."""
        out = copy.deepcopy(dict(self.data))
        out["scenario"] = self.scenario.to_dict()
        return out


def _reraise(fn: Callable[..., Any], *args: Any, **kw: Any) -> Any:
    try:
        return fn(*args, **kw)
    except TaskError:
        raise
    except ScenarioError as exc:
        raise TaskError(exc.key, exc.reason) from None


def _num(value: Any, key: str, lo: float | None = None, lo_open: bool = False, hi: float | None = None) -> float:
    x = float(_reraise(number, value, key, lo=lo, lo_open=lo_open))
    if hi is not None and x > hi:
        raise TaskError(key, f"must be at most {hi:g}, got {x:g}")
    return x


def _int(value: Any, key: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise TaskError(key, f"must be a whole number from {lo} to {hi}, got {brief(value)}")
    return int(value)


def _map(value: Any, key: str) -> Mapping[str, Any]:
    out: Mapping[str, Any] = _reraise(mapping, value, key)
    return out


def _section(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    return _map(data[key], key) if key in data else {}


def _scenario(value: Any, base_dir: Path | None, tol: Tolerances) -> Scenario:
    if isinstance(value, dict):
        raw, sdir = value, base_dir
    elif isinstance(value, str) and value:
        path = Path(value) if base_dir is None else base_dir / value
        raw = _reraise(read_scenario_file, path)
        sdir = path.resolve().parent
    else:
        raise TaskError("scenario", f"must be a scenario object or a path, got {brief(value)}")
    try:
        scenario = load_scenario(raw, base_dir=sdir, tol=tol)
    except ScenarioError as exc:
        raise TaskError(f"scenario.{exc.key}", exc.reason) from None
    if "floor" not in scenario.data["environment"]:
        raise TaskError("scenario.environment", "a task needs a floor (environment.floor), not explicit contacts")
    if scenario.n < 1:
        raise TaskError("scenario.fingers", "a task needs at least one finger")
    return scenario


def _rotation(spec: Mapping[str, Any], key: str, scenario: Scenario) -> FloatArray:
    """Return the rotation of a start or goal: ``rotation`` (axis, angle) or ``face`` and ``yaw_deg``."""
    if ("rotation" in spec) == ("face" in spec):
        raise TaskError(key, "needs exactly one of rotation or face")
    if "rotation" in spec:
        rot = _map(spec["rotation"], f"{key}.rotation")
        axis = _reraise(vector, rot.get("axis", [0, 0, 1]), f"{key}.rotation.axis")
        if not np.linalg.norm(axis) > 0:
            raise TaskError(f"{key}.rotation.axis", "must be a non-zero vector")
        return rotation_matrix(axis, _num(rot.get("angle_deg", 0.0), f"{key}.rotation.angle_deg"))
    faces = resting_faces(scenario.body)
    face = spec["face"]
    known = sorted(f.face for f in faces if f.face is not None)
    if isinstance(face, bool) or not isinstance(face, int) or face not in known:
        raise TaskError(f"{key}.face", f"must be a face the object can rest on, one of {known}, got {brief(face)}")
    facet = next(f for f in faces if f.face == face)
    yaw = math.radians(_num(spec.get("yaw_deg", 0.0), f"{key}.yaw_deg"))
    return rotation_of(scenario.body, Pose(facet.index, yaw, (0.0, 0.0)))


def _pose(value: Any, key: str, scenario: Scenario, angle_tol: float) -> tuple[Pose, FloatArray]:
    spec = _map(value, key)
    if "position" not in spec:
        raise TaskError(f"{key}.position", "is required")
    xy = _reraise(vector, spec["position"], f"{key}.position", 2)
    R = _rotation(spec, key, scenario)
    pose, off = pose_of(scenario.body, R, (float(xy[0]), float(xy[1])))
    if off > angle_tol:
        face = resting_faces(scenario.body)[pose.face].face
        raise TaskError(
            f"{key}.rotation" if "rotation" in spec else f"{key}.face",
            f"does not rest the object on a face: the nearest (face {face}) is {math.degrees(off):.3g} deg off, "
            f"more than tolerance.angle_deg = {math.degrees(angle_tol):g}",
        )
    return pose, R


def _area(value: Any) -> tuple[tuple[float, float], tuple[float, float]] | None:
    if value is None:
        return None
    area = _map(value, "area")
    out = []
    for axis in ("x", "y"):
        if axis not in area:
            raise TaskError(f"area.{axis}", "is required: [low, high] in metres")
        lo, hi = _reraise(vector, area[axis], f"area.{axis}", 2)
        if not lo < hi:
            raise TaskError(f"area.{axis}", f"must be [low, high] with low < high, got {[lo, hi]}")
        out.append((float(lo), float(hi)))
    return out[0], out[1]


def inside_area(task: Task, R: FloatArray, position: tuple[float, float]) -> bool:
    """Whether every hull vertex of the object, rotated by R and standing at ``position``, is in the area."""
    if task.area is None:
        return True
    xy = footprint(task.body, R, position)
    (x0, x1), (y0, y1) = task.area
    slack = 1e-9 * task.body.extent
    return bool(
        np.all(
            (xy[:, 0] >= x0 - slack) & (xy[:, 0] <= x1 + slack) & (xy[:, 1] >= y0 - slack) & (xy[:, 1] <= y1 + slack)
        )
    )


def _primitives(value: Any) -> tuple[str, ...]:
    if value is None:
        return DEFAULT_PRIMITIVES
    if not isinstance(value, list) or not value:
        raise TaskError("primitives", f"must be a non-empty list of {list(KINDS)}, got {brief(value)}")
    for k, p in enumerate(value):
        if p not in KINDS:
            raise TaskError(f"primitives[{k}]", f"must be one of {list(KINDS)}, got {brief(p)}")
    if len(set(value)) != len(value):
        raise TaskError("primitives", f"names a primitive twice: {value}")
    return tuple(value)


def _cost(data: Mapping[str, Any]) -> Cost:
    c = _section(data, "cost")
    return Cost(*(_num(c.get(k, 1.0), f"cost.{k}", lo=0.0) for k in ("primitive", "regrasp", "switch")))


def _budget(data: Mapping[str, Any]) -> Budget:
    b = _section(data, "budget")
    return Budget(
        _int(b.get("solves", Budget.solves), "budget.solves", 1, 10**9),
        _int(b.get("primitives", Budget.primitives), "budget.primitives", 1, MAX_PRIMITIVES),
        _int(b.get("placements", Budget.placements), "budget.placements", 10, 10**6),
    )


def _faces(value: Any, scenario: Scenario) -> tuple[int, ...] | None:
    if value is None:
        return None
    from solver.mechanics.faces import faces_of

    count = len(faces_of(scenario.body))
    if not isinstance(value, list) or not value:
        raise TaskError("allow_faces", f"must be a non-empty list of face indices, got {brief(value)}")
    for k, f in enumerate(value):
        if isinstance(f, bool) or not isinstance(f, int) or not 0 <= f < count:
            raise TaskError(f"allow_faces[{k}]", f"must be a face index 0 .. {count - 1}, got {brief(f)}")
    return tuple(sorted(set(value)))


def _load(source: str | os.PathLike[str] | Mapping[str, Any], base_dir: Any) -> tuple[dict[str, Any], Path | None]:
    if isinstance(source, Mapping):
        return copy.deepcopy(dict(source)), Path(base_dir) if base_dir is not None else None
    p = Path(source)
    try:
        data = parse_scenario_json(p.read_bytes())
    except OSError as exc:
        raise TaskError("file", f"cannot read {str(p)[:200]!r}: {exc.strerror or exc}") from None
    except ScenarioError as exc:
        raise TaskError("file", exc.reason) from None
    return data, Path(base_dir) if base_dir is not None else p.resolve().parent


def _tolerances(data: Mapping[str, Any], scenario: Scenario) -> tuple[float, float]:
    t = _section(data, "tolerance")
    pos = _num(t.get("position", 0.01 * scenario.body.extent), "tolerance.position", lo=0.0, lo_open=True)
    ang = _num(t.get("angle_deg", 1.0), "tolerance.angle_deg", lo=0.0, lo_open=True, hi=90.0)
    return pos, math.radians(ang)


def _start(data: Mapping[str, Any], scenario: Scenario, angle_tol: float) -> Pose:
    if "start" in data:
        start, _R = _pose(data["start"], "start", scenario, angle_tol)
    else:
        start, off = pose_of(scenario.body, scenario.rotation, (0.0, 0.0))
        if off > angle_tol:
            raise TaskError("start", "is required: the scenario's pose does not rest the object on a face")
    if not resting_faces(scenario.body)[start.face].stable:
        face = resting_faces(scenario.body)[start.face].face
        raise TaskError("start", f"the object does not rest stably on face {face}: its centre of mass is not over it")
    return start


def read_task(
    source: str | os.PathLike[str] | Mapping[str, Any],
    *,
    base_dir: str | os.PathLike[str] | None = None,
    tol: Tolerances = DEFAULT,
) -> Task:
    """Read and check a task (a path, or a parsed dict with ``base_dir`` for its scenario's path).

    Raises ``TaskError`` naming the key and the reason (see the module docstring).
    """
    data, bdir = _load(source, base_dir)
    if not isinstance(data, dict):
        raise TaskError("file", "the top level must be a JSON object")
    if data.get("format") != TASK_FORMAT:
        raise TaskError("format", f"must be {TASK_FORMAT!r}, got {brief(data.get('format'))}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise TaskError("name", f"must be text, got {brief(name)}")
    if "scenario" not in data:
        raise TaskError("scenario", "is required")
    scenario = _scenario(data["scenario"], bdir, tol)
    pos_tol, angle_tol = _tolerances(data, scenario)
    start = _start(data, scenario, angle_tol)
    if "goal" not in data:
        raise TaskError("goal", "is required")
    goal, goal_R = _pose(data["goal"], "goal", scenario, angle_tol)
    return _assemble(data, name, scenario, start, goal, goal_R, pos_tol, angle_tol)


def _assemble(
    data: dict[str, Any],
    name: str,
    scenario: Scenario,
    start: Pose,
    goal: Pose,
    goal_R: FloatArray,
    pos_tol: float,
    angle_tol: float,
) -> Task:
    sched = _section(data, "schedule")
    grasp = data.get("start_grasp", "free")
    if grasp not in ("free", "scenario"):
        raise TaskError("start_grasp", f"must be 'free' or 'scenario', got {brief(grasp)}")
    resolution = _section(data, "resolution")
    step = math.radians(_num(resolution.get("angle_deg", 10.0), "resolution.angle_deg", lo=0.0, lo_open=True, hi=90.0))
    margin = data.get("margin")
    margin = None if margin is None else _num(margin, "margin", lo=0.0)
    default_clearance = 0.02 * scenario.body.extent if margin is None else margin
    task = Task(
        name=name,
        scenario=scenario,
        start=start,
        goal=goal,
        goal_rotation=goal_R,
        position_tolerance=pos_tol,
        angle_tolerance=angle_tol,
        primitives=_primitives(data.get("primitives")),
        min_stability=_num(data.get("min_stability", 0.0), "min_stability", lo=0.0),
        min_fraction=_num(sched.get("min_fraction", 0.0), "schedule.min_fraction", lo=0.0, hi=1.0),
        cost=_cost(data),
        budget=_budget(data),
        step=step,
        area=_area(data.get("area")),
        start_grasp=grasp,
        allow_faces=_faces(data.get("allow_faces"), scenario),
        margin=margin,
        clearance=_num(data.get("clearance", default_clearance), "clearance", lo=0.0),
        seed=_int(data.get("seed", 0), "seed", 0, 2**32 - 1),
        data=data,
    )
    for key, pose in (("start", start), ("goal", goal)):
        if not inside_area(task, rotation_of(scenario.body, pose), pose.position):
            raise TaskError(f"{key}.position", "the object's footprint there leaves the working area (area)")
    return task


__all__ = ["TASK_FORMAT", "Budget", "Cost", "Task", "TaskError", "inside_area", "read_task"]
