"""The planner's edits of a scenario dict, each on a copy made to be edited (``copy_data``).

Pure functions of the ``graspless-scenario/1`` dict: each changes the copy it
is given in place and returns nothing.  ``PlannerState`` applies them to the
desired dict (``PlannerState.edit``); the solver checks the result when it is
solved.  The planner's limits on the number of fingers are here too.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.state.fingertips import round_point
from solver import ScenarioError

FloatArray = NDArray[np.float64]

MIN_FINGERS = 2
#: Most fingers in the planner (added with the button, or in an uploaded scenario); plans of more than 10
#: list the decided combinations only (``solver.formulation.search.LIST_ALL_UP_TO``).
MAX_FINGERS = 16


def tilt(d: dict[str, Any], axis: tuple[float, float, float], angle_deg: float) -> None:
    """Turn the object relative to the world: ``pose.rotation``."""
    d["pose"] = {**d.get("pose", {}), "rotation": {"axis": [float(v) for v in axis], "angle_deg": float(angle_deg)}}


def motion(d: dict[str, Any], linear: FloatArray, angular: FloatArray, about: FloatArray | None) -> None:
    """Set the desired twist (object frame); not rounded: a rounded direction can push into the floor by a hair."""
    m: dict[str, Any] = {
        "linear": [float(v) + 0.0 for v in linear],
        "angular": [float(v) + 0.0 for v in angular],
    }
    if about is not None:
        m["about"] = [float(v) + 0.0 for v in about]
    d["motion"] = m


def environment_mu(d: dict[str, Any], mu: float) -> None:
    """Give the floor and every explicit environment contact the friction coefficient ``mu``."""
    env = d["environment"]
    if "floor" in env:
        env["floor"] = {**env["floor"], "mu": float(mu)}
    for c in env.get("contacts", []) or []:
        c["mu"] = float(mu)


def finger_defaults(d: dict[str, Any], *, mu: float | None = None, f_max: float | None = None) -> None:
    """Set every finger's friction coefficient / force limit (per-finger values are dropped)."""
    fd = dict(d.get("finger_defaults", {}))
    for key, val in (("mu", mu), ("f_max", f_max)):
        if val is not None:
            fd[key] = float(val)
            for f in d["fingers"]:
                f.pop(key, None)
    d["finger_defaults"] = fd


def model(d: dict[str, Any], changes: dict[str, Any]) -> None:
    """Change entries of the ``model`` section (``cone_edges``, ...)."""
    d["model"] = {**d.get("model", {}), **changes}


def gravity(d: dict[str, Any], g: float) -> None:
    """Set the gravitational acceleration [m/s^2]."""
    d["gravity"] = float(g)


def mass(d: dict[str, Any], m: float) -> None:
    """Set the object's mass [kg] (its inertia, if given, is dropped: it follows from the shape)."""
    d["object"] = {**d["object"], "mass": float(m)}
    d["object"].pop("inertia", None)


def finger_point(d: dict[str, Any], i: int, point: FloatArray) -> None:
    """Put finger ``i`` at ``point`` (object frame); its normal is dropped (it follows from the face)."""
    f = {k: v for k, v in d["fingers"][i].items() if k != "normal"}
    f["point"] = round_point(np.asarray(point, dtype=float))
    d["fingers"][i] = f


def remove_finger(d: dict[str, Any], i: int) -> None:
    """Remove finger ``i``."""
    del d["fingers"][i]


def check_finger(d: dict[str, Any], i: int) -> int:
    """Return the number of fingers; ``ScenarioError`` unless finger ``i`` exists."""
    n = len(d["fingers"])
    if not 0 <= i < n:
        raise ScenarioError(f"fingers[{i}]", f"no finger {i} (there are {n})")
    return n


def check_can_add(n: int) -> None:
    """Refuse a finger beyond ``MAX_FINGERS`` (``ScenarioError``)."""
    if n >= MAX_FINGERS:
        raise ScenarioError("fingers", f"at most MAX_FINGERS = {MAX_FINGERS} fingers in the planner")


def check_can_remove(n: int) -> None:
    """Refuse to go below ``MIN_FINGERS`` (``ScenarioError``)."""
    if n <= MIN_FINGERS:
        raise ScenarioError("fingers", f"the planner keeps at least MIN_FINGERS = {MIN_FINGERS} fingers")


__all__ = [
    "MAX_FINGERS",
    "MIN_FINGERS",
    "check_can_add",
    "check_can_remove",
    "check_finger",
    "environment_mu",
    "finger_defaults",
    "finger_point",
    "gravity",
    "mass",
    "model",
    "motion",
    "remove_finger",
    "tilt",
]
