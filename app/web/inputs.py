"""Values that come from a browser (panel inputs, drag pointers), checked before the app does arithmetic.

The solver checks the ranges of everything it is given; these keep NaN,
infinities, overflow and absurd sizes out of the app's own arithmetic, and
name the scenario key in the error.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from solver import ScenarioError

#: Largest magnitude of a number typed into the panel (beyond every limit of the solver).
MAX_INPUT = 1e15
#: Drag pointer and camera coordinates beyond this [m] are ignored (as are NaN and infinities).
MAX_POINTER = 1e9


def finite_point(p: Any) -> np.ndarray | None:
    """``p`` as a (3,) float array if it is three finite coordinates within ``MAX_POINTER``, else None."""
    try:
        a = np.asarray(p, dtype=float).reshape(3)
    except (TypeError, ValueError):
        return None
    if not (np.all(np.isfinite(a)) and float(np.max(np.abs(a))) <= MAX_POINTER):
        return None
    return a


def numbers(value: Any, key: str, n: int) -> tuple[float, ...]:
    """``n`` finite numbers of magnitude at most ``MAX_INPUT`` from a panel input, else ``ScenarioError``."""
    try:
        vals = tuple(float(v) for v in (value if isinstance(value, (tuple, list)) else (value,)))
    except (TypeError, ValueError, OverflowError):
        raise ScenarioError(key, "must be numbers") from None
    if len(vals) != n:
        raise ScenarioError(key, f"must be {n} numbers, got {len(vals)}")
    if not all(math.isfinite(v) and abs(v) <= MAX_INPUT for v in vals):
        shown = ", ".join(f"{v:g}" for v in vals)
        raise ScenarioError(key, f"must be finite numbers of magnitude at most {MAX_INPUT:g}, got {shown}")
    return vals


def number(value: Any, key: str) -> float:
    """Return one finite number of magnitude at most ``MAX_INPUT`` from a panel input."""
    return numbers(value, key, 1)[0]


def whole(value: Any, key: str) -> int:
    """Return an integer panel input (huge ones are left to the solver's limits, as long as they are integers)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    if isinstance(value, float) and math.isfinite(value) and value == int(value):
        return int(value)
    raise ScenarioError(key, f"must be a whole number, got {value!r}"[:200])
