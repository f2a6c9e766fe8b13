"""Benchmark cases: the seven paper scenarios and generated ones with 2 to 8 fingers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PAPER = sorted((ROOT / "assets" / "scenarios").glob("ex*.json"))

# Fingertips on a 2 x 2 x 1 cuboid sliding in -x, taken in this order.
_POINTS = [
    [1, 0.5, 0],
    [0, 1, 0],
    [0, -1, 0],
    [1, -0.5, 0],
    [0.5, 0, 0.5],
    [-0.5, 0.4, 0.5],
    [-1, 0.3, 0.2],
    [0.3, -1, -0.2],
]


def generated(n: int) -> dict[str, Any]:
    return {
        "format": "graspless-scenario/1",
        "name": f"generated, {n} fingers",
        "object": {"shape": {"box": [2, 2, 1]}, "mass": 1.0},
        "environment": {"floor": {"mu": 0.2}},
        "motion": {"linear": [-1, 0, 0]},
        "finger_defaults": {"mu": 0.5, "f_max": 10.0},
        "fingers": [{"point": p} for p in _POINTS[:n]],
    }
