"""Loading and planning one scenario dict for the planner: ``Solved``, the normal hints, copies.

The app never builds matrices: what it shows comes from the frozen
``Scenario`` and ``Plan`` that ``solver.load_scenario`` and ``solver.plan``
return.
"""

from __future__ import annotations

import copy
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import solver
from app.state.motion import FloorEdge
from app.state.pose import Pose, object_pose
from solver import Plan, Scenario, ScenarioError

_NORMAL_KEY = re.compile(r"fingers\[(\d+)\]\.normal")


@dataclass(frozen=True, eq=False)
class Solved:
    """A scenario dict that the solver accepted, with its plan and the object's pose."""

    data: dict[str, Any]
    scenario: Scenario
    plan: Plan
    pose: Pose
    seconds: float  # wall time of load + plan [s]
    base_dir: Path | None = None
    name: str = "scenario"
    uploaded_mesh: tuple[str, int] | None = None  # (file name, faces) of an uploaded mesh in use


def load_with_hints(
    data: dict[str, Any], base_dir: Path | None, hints: dict[int, list[float]] | None = None
) -> tuple[Scenario, dict[str, Any]]:
    """``solver.load_scenario`` of ``data``; a fingertip on an edge or vertex gets its hinted normal.

    Returns the scenario and the dict actually loaded (with any hinted
    normal written in).  Raises ``ScenarioError``.
    """
    d = copy_data(data)
    hints = hints or {}
    for _ in range(len(d.get("fingers", [])) + 1):
        try:
            return solver.load_scenario(d, base_dir=base_dir), d
        except ScenarioError as exc:
            m = _NORMAL_KEY.fullmatch(exc.key)
            k = int(m.group(1)) if m else -1
            fingers = d.get("fingers")
            if (
                m is None
                or k not in hints
                or not isinstance(fingers, list)
                or k >= len(fingers)
                or "normal" in fingers[k]
            ):
                raise
            fingers[k] = {**fingers[k], "normal": list(hints[k])}
    raise ScenarioError("fingers", "could not resolve the fingertip normals")


def tumble_allowed(
    data: dict[str, Any], base_dir: Path | None, hints: dict[int, list[float]], edge: FloorEdge, sense: int
) -> bool:
    """Whether the solver accepts a rotation about a floor edge, ``sense`` +1 or -1 along it.

    (The solver rejects motions that push into the environment.)
    """
    d = copy_data(data)
    d["motion"] = {
        "linear": [0.0, 0.0, 0.0],
        "angular": [float(v) * sense for v in edge.axis],
        "about": [float(v) for v in edge.midpoint],
    }
    try:
        scenario, _ = load_with_hints(d, base_dir, hints)
        solver.build_model(scenario)
    except ScenarioError as exc:
        return exc.key != "motion"
    return True


def solve_data(
    data: dict[str, Any],
    base_dir: Path | None,
    hints: dict[int, list[float]] | None = None,
    warm: solver.WarmStart | None = None,
    plan_options: dict[str, Any] | None = None,
) -> Solved:
    """Load and plan a scenario dict.  Raises ``GrasplessError`` (``ScenarioError`` for bad input).

    ``warm``: the browser's ``solver.WarmStart`` (one per session, used by one solve at a time).
    ``plan_options``: further keywords of ``solver.plan`` (the objective: ``app.state.analysis_state.Goal``).
    """
    t0 = time.perf_counter()
    scenario, used = load_with_hints(data, base_dir, hints)
    plan = solver.plan(scenario, warm=warm, **(plan_options or {}))
    _ = plan.nominal  # the page draws the nominal forces: computed here, in the solve, not while drawing
    return Solved(used, scenario, plan, object_pose(scenario), time.perf_counter() - t0, base_dir)


#: The keys whose contents the planner's edits change in place (on a copy): the rest is shared.
EDITED_KEYS = ("fingers", "environment")


def copy_data(d: dict[str, Any]) -> dict[str, Any]:
    """Copy a scenario dict to edit: ``EDITED_KEYS`` deep-copied, everything else shared.

    An edit replaces any other value (``pose``, ``motion``, ``object`` ...) by a
    new one and never changes it in place, so unknown keys (carried into the
    plan file) and ``object.shape`` (maybe a big mesh) are never copied.
    """
    return {k: (copy.deepcopy(v) if k in EDITED_KEYS else v) for k, v in d.items()}


def no_stable_reason(plan: Plan) -> str:
    """Why a plan has no stable mode, in words (from its combinations)."""
    combos = plan.combinations
    if not combos:
        return "there are no combinations to try"
    internal = sum(c.internal_force for c in combos)
    solved = [c for c in combos if c.stability is not None]
    if plan.status is solver.PlanStatus.TIME_LIMIT:
        return "an LP hit its time limit; the result may be incomplete"
    if internal == len(combos):
        return (
            f"all {len(combos)} combinations allow excessive internal force "
            "(two position-controlled fingers could squeeze the object)"
        )
    if not solved:
        extra = f" ({internal} of {len(combos)} combinations allow excessive internal force)" if internal else ""
        return (
            "problem (5) is infeasible for every admissible combination: the fingers cannot hold the "
            f"object in this motion within their friction cones and f_max{extra}"
        )
    zmax = max(c.stability for c in solved if c.stability is not None)
    return (
        f"the best admissible combination has stability z = {zmax + 0.0:.4g} <= 0: "
        "it cannot resist every disturbance direction"
    )
