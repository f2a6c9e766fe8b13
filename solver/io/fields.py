"""Field parsing of scenario files: numbers, vectors, unit normals, objects, and JSON data as such.

Every function takes the value and the key it was found at (``fingers[1].mu``)
and raises ``ScenarioError`` naming that key and the reason, whatever the
value's type.  Limits come from ``solver.io.limits``.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.limits import limit_text, limits
from solver.mechanics.geometry import robust_norm
from solver.tolerances import Tolerances

FloatArray = NDArray[np.float64]

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlevel = 3


def brief(value: Any) -> str:
    """Return a short repr of a value for an error message (never huge, never recursing deeply)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {value.bit_length()} bits"  # repr() of a huge int may itself fail
    return _REPR.repr(value)


def clip(text: str, size: int = 160) -> str:
    """``text`` cut to ``size`` characters for an error message."""
    return text if len(text) <= size else text[: size - 3] + "..."


def number(
    value: Any,
    key: str,
    *,
    lo: float | None = None,
    lo_open: bool = False,
    hi: float | None = None,
    hi_name: str = "",
    unit: str = "",
) -> float:
    """Return a finite float from a JSON number; ``hi`` bounds its magnitude (named ``hi_name`` in the error)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, f"must be a number, got {type(value).__name__}")
    try:
        x = float(value)
    except OverflowError:
        raise ScenarioError(key, f"must be a finite number, got {brief(value)}") from None
    if not math.isfinite(x):
        raise ScenarioError(key, f"must be a finite number, got {value!r}")
    if lo is not None:
        if lo_open and not x > lo:
            raise ScenarioError(key, f"must be > {lo:g}, got {x:g}")
        if not lo_open and not x >= lo:
            raise ScenarioError(key, f"must be >= {lo:g}, got {x:g}")
    if hi is not None and not abs(x) <= hi:
        raise ScenarioError(key, f"is {x:g}, more than {limit_text(hi_name, hi, unit)} in magnitude")
    return x


def friction(value: Any, key: str) -> float:
    """Return a friction coefficient: 0 (frictionless) or from ``MIN_MU`` to ``MAX_MU``."""
    lim = limits()
    mu = number(value, key, lo=0.0, hi=lim.max_mu, hi_name="MAX_MU")
    if 0.0 < mu < lim.min_mu:
        raise ScenarioError(
            key, f"is {mu:g}, less than {limit_text('MIN_MU', lim.min_mu)}: give 0 for a frictionless contact"
        )
    return mu


def vector(
    value: Any, key: str, size: int = 3, *, hi: float | None = None, hi_name: str = "", unit: str = ""
) -> FloatArray:
    """(size,) float from a list of ``size`` JSON numbers."""
    if not isinstance(value, (list, tuple)):
        raise ScenarioError(key, f"must be a list of {size} numbers, got {type(value).__name__}")
    if len(value) != size:
        raise ScenarioError(key, f"must have {size} numbers, got {len(value)}")
    return np.array(
        [number(v, f"{key}[{i}]", hi=hi, hi_name=hi_name, unit=unit) for i, v in enumerate(value)], dtype=float
    )


def point(value: Any, key: str) -> FloatArray:
    """Return a point or length triple [m], every coordinate within ``MAX_COORDINATE``."""
    return vector(value, key, hi=limits().max_coordinate, hi_name="MAX_COORDINATE", unit="m")


def unit(value: Any, key: str, tol: Tolerances) -> FloatArray:
    """Return a unit (3,) vector, its length 1 within ``tol.unit_normal``; returned normalised."""
    v = vector(value, key)
    norm = robust_norm(v)
    if not norm > 0.0:
        raise ScenarioError(key, "must be a non-zero vector")
    if abs(norm - 1.0) > tol.unit_normal:
        raise ScenarioError(key, f"must be a unit vector, has length {norm:.6g}")
    return normalised(v)


def normalised(v: FloatArray) -> FloatArray:
    """Return a non-zero (3,) vector made unit, scaled by its largest component first (no overflow or underflow).

    How the scenario reader makes every given normal unit.
    """
    u = v / float(np.max(np.abs(v)))
    return np.asarray(u / np.linalg.norm(u))


def mapping(value: Any, key: str) -> Mapping[str, Any]:
    """``value`` if it is a JSON object."""
    if not isinstance(value, Mapping):
        raise ScenarioError(key, f"must be an object, got {type(value).__name__}")
    return value


def _text(v: str, k: str, what: str) -> None:
    """Refuse a string that is not Unicode text: a lone surrogate (U+D800 to U+DFFF) has no UTF-8 form."""
    if v.isascii():
        return
    try:
        v.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ScenarioError(
            k or "file",
            f"{what} holds a lone surrogate ({v[exc.start]!r} at character {exc.start}), which is not a Unicode "
            "character and cannot be written as UTF-8",
        ) from None


def _scalar(v: Any, k: str) -> bool:
    """Tell whether ``v`` is a JSON scalar (null, a boolean, a string, a finite number); raise for another number."""
    if isinstance(v, str):
        _text(v, k, "the string")
        return True
    if v is None or isinstance(v, bool):
        return True
    if isinstance(v, int):
        if v.bit_length() > 1023:  # beyond a double's range
            raise ScenarioError(k or "file", f"must be a finite number, got {brief(v)}")
        return True
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ScenarioError(k or "file", f"must be a finite number, got {v!r}")
        return True
    return False


def _children(v: Any, k: str) -> Iterator[tuple[str, Any]]:
    """Yield the keys and items of an object (its keys checked to be strings as they come) or a list."""
    if isinstance(v, Mapping):
        for name, item in v.items():
            if not isinstance(name, str):
                raise ScenarioError(k or "file", f"keys must be strings, got {brief(name)}")
            _text(name, k, "a key")
            yield (f"{k}.{name}" if k else name), item
    else:
        for i, item in enumerate(v):
            yield f"{k}[{i}]", item


def _walk_json(v: Any, k: str, depth: int, active: set[int], count: list[int]) -> None:
    lim = limits()
    count[0] += 1
    if count[0] > lim.max_values:
        raise ScenarioError(k or "file", f"more than {limit_text('MAX_VALUES', lim.max_values)} values in the scenario")
    if _scalar(v, k):
        return
    if not (isinstance(v, (dict, list, tuple)) or (depth == 0 and isinstance(v, Mapping))):
        raise ScenarioError(k or "file", f"must be JSON data, got {type(v).__name__}")
    if depth >= lim.max_depth:
        raise ScenarioError(k or "file", f"nested deeper than {limit_text('MAX_DEPTH', lim.max_depth)}")
    if id(v) in active:
        raise ScenarioError(k or "file", "contains itself")
    active.add(id(v))
    for name, item in _children(v, k):
        _walk_json(item, name, depth + 1, active, count)
    active.discard(id(v))


def check_json_data(value: Any, key: str = "") -> None:
    """Raise ``ScenarioError`` unless ``value`` is JSON data a plan file can carry back.

    Objects (string keys), lists (or tuples), strings, finite numbers,
    booleans and null; keys and strings Unicode text (no lone surrogate, which
    UTF-8 cannot write); nested at most ``MAX_DEPTH`` deep, no object inside
    itself, at most ``MAX_VALUES`` values in all.  Unknown keys are allowed by
    the format, so this is the only check many values get.
    """
    _walk_json(value, key, 0, set(), [0])
