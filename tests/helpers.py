"""Shared test helpers: scenario builders and the strict tolerances."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import solver

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "assets" / "scenarios"
STRICT = solver.DEFAULT.with_(strict=True)


def asset(name: str) -> dict[str, Any]:
    """The parsed JSON of assets/scenarios/NAME.json."""
    return json.loads((SCENARIOS / f"{name}.json").read_text())


def box_scenario(
    size: list[float],
    fingers: list[list[float]],
    *,
    linear: list[float] | None = None,
    mu_env: float = 0.2,
    mu: float = 0.5,
    f_max: float = 10.0,
    **extra: Any,
) -> dict[str, Any]:
    d: dict[str, Any] = {
        "format": "graspless-scenario/1",
        "object": {"shape": {"box": size}, "mass": 1.0},
        "environment": {"floor": {"mu": mu_env}},
        "motion": {"linear": linear if linear is not None else [-1, 0, 0]},
        "finger_defaults": {"mu": mu, "f_max": f_max},
        "fingers": [{"point": p} for p in fingers],
    }
    d.update(copy.deepcopy(extra))
    return d


def plan_of(data: dict[str, Any], **kw: Any) -> solver.Plan:
    return solver.plan(solver.load_scenario(data), tol=STRICT, **kw)
