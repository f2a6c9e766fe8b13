"""The panel's typed numbers as the user sees them: each field's label and limits, checked in words.

A number typed into the panel is applied exactly as typed or refused: the
browser's number boxes get no limits of their own (they would clamp a value,
drop its minus sign or cut its digits without a word) and show
``TYPED_DIGITS`` decimals, so what reaches the server is what was typed;
``Field.check`` then refuses a value outside the field's limits with the
field's label and the limit in words (``Finger μ: at most 100``).  The limits
are the solver's (``solver.io.limits``), read when a value is checked.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from app.state.scenario_edits import MAX_FINGERS
from app.web.inputs import MAX_INPUT
from solver import ScenarioError
from solver.io.limits import ScenarioLimits, limits

#: Decimals a number box keeps of what is typed (the browser's box cuts the rest as it is typed).
TYPED_DIGITS = 12

Bound = float | Callable[[ScenarioLimits], float] | None


def _value(bound: Bound) -> float | None:
    return bound(limits()) if callable(bound) else bound


@dataclass(frozen=True)
class Field:
    """One typed number of the panel: its label and limits.

    ``lo`` / ``hi``: the least and largest value (a number or a function of the
    solver's limits); ``above``: ``lo`` itself is refused; ``tiny``: a positive
    value below it is refused (friction: 0 or at least ``MIN_MU``); ``whole``:
    a whole number.
    """

    label: str
    lo: Bound = None
    hi: Bound = None
    above: bool = False
    tiny: Bound = None
    whole: bool = False

    def limits_text(self) -> str:
        """Return the field's limits in words ("from 0 to 100")."""
        lo, hi = _value(self.lo), _value(self.hi)
        parts = []
        if lo is not None:
            parts.append(f"more than {lo:g}" if self.above else f"at least {lo:g}")
        if hi is not None:
            parts.append(f"at most {hi:g}")
        kind = "a whole number" if self.whole else "a number"
        return f"{kind} " + " and ".join(parts) if parts else kind

    def check(self, value: Any) -> float:
        """Return ``value`` as typed if it is within the limits, else ``ScenarioError`` naming the label."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(self.label, f"must be {self.limits_text()}, got {str(value)[:40]!r}")
        x = float(value)
        if not math.isfinite(x):
            raise ScenarioError(self.label, f"must be {self.limits_text()}, got {x:g}")
        lo, hi, tiny = _value(self.lo), _value(self.hi), _value(self.tiny)
        if lo is not None and (x <= lo if self.above else x < lo):
            raise ScenarioError(
                self.label, (f"more than {lo:g}" if self.above else f"at least {lo:g}") + f" (typed {x:g})"
            )
        if hi is not None and x > hi:
            raise ScenarioError(self.label, f"at most {hi:g} (typed {x:g})")
        if tiny is not None and 0.0 < x < tiny:
            raise ScenarioError(self.label, f"0 (frictionless) or at least {tiny:g} (typed {x:g})")
        if abs(x) > MAX_INPUT:
            raise ScenarioError(self.label, f"at most {MAX_INPUT:g} in magnitude (typed {x:g})")
        if self.whole and x != int(x):
            raise ScenarioError(self.label, f"a whole number (typed {x:g})")
        return x

    def check_all(self, values: Any, n: int) -> tuple[float, ...]:
        """Return the ``n`` values of a vector field, each checked (the error names the label)."""
        vals = tuple(values) if isinstance(values, (tuple, list)) else (values,)
        if len(vals) != n:
            raise ScenarioError(self.label, f"must be {n} numbers, got {len(vals)}")
        return tuple(self.check(v) for v in vals)


MU = "\N{GREEK SMALL LETTER MU}"
FINGER_MU = Field(f"Finger {MU}", lo=0.0, hi=lambda lim: lim.max_mu, tiny=lambda lim: lim.min_mu)
ENV_MU = Field(f"Environment {MU}", lo=0.0, hi=lambda lim: lim.max_mu, tiny=lambda lim: lim.min_mu)
F_MAX = Field("Finger f_max [N]", lo=0.0, above=True, hi=lambda lim: lim.max_force)
MASS = Field("Mass [kg]", lo=0.0, above=True, hi=lambda lim: lim.max_force)
GRAVITY = Field("Gravity g [m/s²]", lo=0.0, hi=lambda lim: lim.max_gravity)
CONE_EDGES = Field("Cone edges s", lo=3, hi=lambda lim: float(lim.max_cone_edges), whole=True)
BOX = Field("Box a, b, c [m]", lo=0.0, above=True, hi=lambda lim: lim.max_coordinate)
BASE = Field("Base a, b [m]", lo=0.0, above=True, hi=lambda lim: lim.max_coordinate)
HEIGHT = Field("Height h [m]", lo=0.0, above=True, hi=lambda lim: lim.max_coordinate)
TILT_AXIS = Field("Tilt axis", lo=lambda lim: -lim.max_coordinate, hi=lambda lim: lim.max_coordinate)
POINT = Field("Point [m] (object frame)", lo=lambda lim: -lim.max_coordinate, hi=lambda lim: lim.max_coordinate)
SWEEP_FINGER = Field("Finger", lo=0, hi=MAX_FINGERS - 1, whole=True)
PAGE = Field("Page", lo=1, whole=True)


def keep_typed(*handles: Any) -> None:
    """Let the browser's number boxes of ``handles`` keep what is typed (``TYPED_DIGITS`` decimals)."""
    for h in handles:
        h.precision = TYPED_DIGITS


__all__ = [
    "BASE",
    "BOX",
    "CONE_EDGES",
    "ENV_MU",
    "FINGER_MU",
    "F_MAX",
    "GRAVITY",
    "HEIGHT",
    "MASS",
    "PAGE",
    "POINT",
    "SWEEP_FINGER",
    "TILT_AXIS",
    "TYPED_DIGITS",
    "Field",
    "keep_typed",
]
