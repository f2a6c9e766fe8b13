"""The cap on values outside the mesh arrays of a scenario (issue 15, item 10).

Unknown keys are allowed by the file format and carried into the plan file,
so their values are checked, copied and written with every solve.  The mesh
arrays (``object.shape.vertices`` and ``object.shape.faces``) have their own
limits (``geometry.MAX_VERTICES``, ``MAX_FACES``); everything else together
may hold at most ``MAX_VALUES_OUTSIDE_MESH`` values (each number, string,
boolean, null, list and object counts one).  The paper's scenarios hold 60
to 120; ``MAX_CONTACTS`` explicit contacts take about 10 000.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from solver.errors import ScenarioError

MAX_VALUES_OUTSIDE_MESH = 32_768
#: The arrays of ``object.shape`` that do not count (they have limits of their own).
MESH_ARRAYS = ("vertices", "faces")


def _count(value: Any, budget: int) -> int:
    """Values in ``value`` (itself included), counting stops once past ``budget``."""
    n = 0
    stack = [value]
    while stack and n <= budget:
        v = stack.pop()
        n += 1
        if isinstance(v, Mapping):
            stack.extend(v.values())
        elif isinstance(v, (list, tuple)):
            stack.extend(v)
    return n


def _parts(data: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """(key, value) of everything outside the mesh arrays, one level deep into ``object.shape``."""
    out: list[tuple[str, Any]] = []
    for key, value in data.items():
        if key == "object" and isinstance(value, Mapping):
            for k, v in value.items():
                if k == "shape" and isinstance(v, Mapping):
                    out.extend((f"object.shape.{sk}", sv) for sk, sv in v.items() if sk not in MESH_ARRAYS)
                else:
                    out.append((f"object.{k}", v))
        else:
            out.append((str(key), value))
    return out


def check_values_outside_mesh(data: Mapping[str, Any], limit: int = MAX_VALUES_OUTSIDE_MESH) -> None:
    """Raise ``ScenarioError`` (naming the key where the count passed ``limit``) for too many values."""
    used = 1
    for key, value in _parts(data):
        used += _count(value, limit - used)
        if used > limit:
            raise ScenarioError(key, f"more than MAX_VALUES_OUTSIDE_MESH = {limit} values outside the mesh "
                                     "arrays in the scenario (a scenario needs a few hundred)")
