"""The outcome of a physics check, and its file ``graspless-simulation/1``.

``Simulation.to_dict()`` is the file (documented in docs/guide/file-formats.md,
schema docs/schemas/simulation.schema.json): the engine and its settings,
then one entry per run, ``runs[0]`` the combination executed as asked (its
rollout and, when asked, its disturbance study), the others the rest of the
combinations executed with the calibration offset.  Numbers are strict JSON
(no NaN: null).
"""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.modes import Mode
from solver.sim.measures import RunMeasures

FloatArray = NDArray[np.float64]

SIMULATION_FORMAT = "graspless-simulation/1"


class SimStatus(enum.StrEnum):
    """``complete``, or ``cancelled`` when the caller's cancel check stopped it (the runs done so far kept)."""

    COMPLETE = "complete"
    CANCELLED = "cancelled"


def _num(x: float | None, digits: int = 9) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return round(float(x), digits) + 0.0


def _vec(v: FloatArray | None, digits: int = 9) -> list[float | None] | None:
    return None if v is None else [_num(float(x), digits) for x in v]


@dataclass(frozen=True)
class Engine:
    """MuJoCo and the settings of its models (``notes``: the choices in words)."""

    version: str
    timestep: float
    cone: str
    integrator: str
    solref: tuple[float, float]
    solimp: tuple[float, ...]
    impratio: float
    geometry: str
    notes: str

    def to_dict(self) -> dict[str, Any]:
        """Write the engine as the result file's ``engine`` key."""
        return {
            "name": "mujoco",
            "version": self.version,
            "timestep": self.timestep,
            "cone": self.cone,
            "integrator": self.integrator,
            "solref": list(self.solref),
            "solimp": list(self.solimp),
            "impratio": self.impratio,
            "geometry": self.geometry,
            "notes": self.notes,
        }


@dataclass(frozen=True, eq=False)
class Disturbances:
    """The disturbance study of one run (N directions).

    directions : (N, 6) float
        The unit-norm disturbances R^(-1/2) e (object frame, moments about the centre of mass).
    thresholds : (N,) float
        The largest magnitude of each that the plan still executes [N, norm of eq. (6)].
    capped : (N,) bool
        Held up to ``cap`` (the threshold is at least that).
    model : (N,) float
        The quasi-static model's threshold in each direction at the run's commands (NaN: unknown).
    limiting : (6,) float or None
        The plan's limiting disturbance as a unit-norm disturbance (the one eq. (9)'s z binds at).
    limiting_threshold, limiting_model : float or None
        The simulated threshold in that direction (studied beside the N others) and the model's there.
    """

    directions: FloatArray
    thresholds: FloatArray
    capped: tuple[bool, ...]
    model: FloatArray
    cap: float
    seed: int
    trials: int
    limiting: FloatArray | None
    limiting_threshold: float | None = None
    limiting_model: float | None = None

    @property
    def min_index(self) -> int:
        """Index of the weakest direction (the least threshold)."""
        return int(np.argmin(self.thresholds))

    @property
    def minimum(self) -> float:
        """The least threshold over the directions [N]."""
        return float(self.thresholds.min())

    @property
    def median(self) -> float:
        """The median threshold over the directions [N]."""
        return float(np.median(self.thresholds))

    def angle_to_limiting_deg(self, R_half: FloatArray) -> float | None:
        """Measure the angle between the weakest direction and the plan's limiting disturbance (norm of eq. (6))."""
        if self.limiting is None:
            return None
        a, b = R_half @ self.directions[self.min_index], R_half @ self.limiting
        c = float(a @ b) / float(np.linalg.norm(a) * np.linalg.norm(b))
        return math.degrees(math.acos(min(1.0, max(-1.0, c))))

    def to_dict(self, R_half: FloatArray) -> dict[str, Any]:
        """Write the study as a run's ``disturbance`` key (``R_half``: R^(1/2) of eq. (6))."""
        return {
            "directions": len(self.thresholds),
            "seed": self.seed,
            "thresholds": [_num(float(x), 6) for x in self.thresholds],
            "min": _num(self.minimum, 6),
            "median": _num(self.median, 6),
            "min_direction": _vec(self.directions[self.min_index]),
            "limiting_direction": _vec(self.limiting),
            "angle_to_limiting_deg": _num(self.angle_to_limiting_deg(R_half), 3),
            "limiting_threshold": _num(self.limiting_threshold, 6),
            "limiting_model_threshold": _num(self.limiting_model, 6),
            "capped": list(self.capped),
            "cap": _num(self.cap, 6),
            "model_thresholds": [_num(float(x), 6) for x in self.model],
            "wrenches": [_vec(d) for d in self.directions],
            "runs": self.trials,
        }


@dataclass(frozen=True, eq=False)
class SimRun:
    """One executed combination.

    ``f_com``: the commands executed (None for position fingers); ``f_com_source``: ``plan`` (the plan's
    or problem (5)'s), or ``half f_max`` where problem (5) gave none.  ``stability``: z at those commands
    (None where problem (5) has no solution); ``bracket``: the certified bracket on the true stability
    (runs[0] only); ``internal_force``: problem (8)'s answer; ``offset`` [m]: the position fingers'
    calibration offset; ``success``: the rule (``measures.RULE``) applied.
    """

    modes: tuple[Mode, ...]
    f_com: tuple[float | None, ...]
    f_com_source: str
    stability: float | None
    bracket: tuple[float, float] | None
    internal_force: bool | None
    offset: float
    measures: RunMeasures
    success: bool
    disturbance: Disturbances | None = None
    limiting: FloatArray | None = None

    def to_dict(self, rule: str, R_half: FloatArray, rollout: bool) -> dict[str, Any]:
        """Write the run as an entry of ``runs`` (with its ``rollout`` when asked)."""
        m = self.measures
        d: dict[str, Any] = {
            "modes": [x.value for x in self.modes],
            "f_com": [_num(f, 6) for f in self.f_com],
            "f_com_source": self.f_com_source,
            "stability": _num(self.stability, 6),
            "stability_bracket": None if self.bracket is None else [_num(b, 6) for b in self.bracket],
            "internal_force": self.internal_force,
            "calibration_offset": self.offset,
            "success": self.success,
            "followed": m.followed,
            "rule": rule,
            "failure": None if m.failure is None else {"time": _num(m.failure.time, 4), "reason": m.failure.reason},
            "pose_error": {
                "position_max": _num(m.position_max, 7),
                "angle_max_deg": _num(m.angle_max_deg, 5),
                "displacement_max": _num(m.displacement_max, 7),
            },
            "peak_finger_force": [_num(f, 5) for f in m.peak_finger_force],
            "peak_internal_force": _num(m.peak_internal_force, 5),
            "slip_max": [_num(s, 7) for s in m.slip_max],
            "lost_contact": list(m.lost_contact),
            "environment": [s.to_dict() for s in m.supports],
            "ended_at": _num(m.ended_at, 4),
            "limiting_disturbance": _vec(self.limiting),
            "disturbance": None if self.disturbance is None else self.disturbance.to_dict(R_half),
        }
        if rollout and m.rollout is not None:
            d["rollout"] = m.rollout.to_dict()
        return d


@dataclass(frozen=True, eq=False)
class Simulation:
    """The outcome of ``simulate``: the engine, the runs (``runs[0]`` the one asked for), the plan's status.

    ``tolerance``: the rule's numbers, (displacement [m], gap [m], lost time [s]).
    """

    status: SimStatus
    scenario: str
    scenario_data: dict[str, Any]
    plan_status: str
    engine: Engine
    runs: tuple[SimRun, ...]
    rule: str
    tolerance: tuple[float, float, float]
    R_half: FloatArray
    speed: float
    seconds: float
    wall_seconds: float

    @property
    def executed(self) -> SimRun | None:
        """The run of the combination asked for (None when cancelled before it)."""
        return self.runs[0] if self.runs else None

    def to_dict(self) -> dict[str, Any]:
        """Write the ``graspless-simulation/1`` file as JSON data."""
        return {
            "format": SIMULATION_FORMAT,
            "scenario": self.scenario,
            "status": self.status.value,
            "plan_status": self.plan_status,
            "engine": self.engine.to_dict(),
            "motion": {"speed": _num(self.speed, 9), "seconds": self.seconds},
            "tolerance": dict(zip(("displacement", "gap", "lost_time"), self.tolerance, strict=True)),
            "runs": [r.to_dict(self.rule, self.R_half, rollout=(i == 0)) for i, r in enumerate(self.runs)],
            "scenario_data": self.scenario_data,
            "wall_seconds": _num(self.wall_seconds, 3),
        }

    def to_json(self, indent: int | None = 1) -> str:
        """Write the file as strict JSON text."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)
