"""The cap on values outside the mesh arrays of a scenario, and on the lists and objects of its text.

Unknown keys are allowed by the file format and carried into the plan file,
so their values are checked, copied and written with every solve.  The mesh
arrays of a vertex shape (``object.shape.vertices`` and ``object.shape.faces``)
are counted against limits of their own (``geometry.MAX_VERTICES``,
``MAX_FACES`` rows of three numbers); a ``faces`` beside a ``box`` is no mesh
array (the reader refuses it: ``shapes.shape_kind``).  Everything else together
may hold at most ``MAX_VALUES_OUTSIDE_MESH`` values (each number, string,
boolean, null, list and object counts one).  The paper's scenarios hold 60
to 120; ``MAX_CONTACTS`` explicit contacts take about 10 000.  Before
parsing, ``check_containers_before_parsing`` bounds the lists and objects of
the text (``MAX_CONTAINERS``).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from solver.errors import ScenarioError
from solver.mechanics.geometry import MAX_FACES, MAX_VERTICES

MAX_VALUES_OUTSIDE_MESH = 32_768
#: The arrays of ``object.shape`` that do not count (they have limits of their own).
MESH_ARRAYS = ("vertices", "faces")
#: Lists and objects a scenario can hold: a row per vertex and face, the rest, the two mesh arrays.
MAX_CONTAINERS = MAX_VERTICES + MAX_FACES + MAX_VALUES_OUTSIDE_MESH + 2
_END = object()


def check_containers_before_parsing(content: bytes | bytearray | str) -> None:
    """Refuse JSON text with more ``[`` and ``{`` than ``MAX_CONTAINERS``, before it is parsed.

    A cheap bound (brackets inside strings count too): parsing a file of
    nothing but empty lists takes time and memory far beyond its size, so such
    a file is refused before ``json.loads`` sees it.
    """
    if isinstance(content, str):
        n = content.count("[") + content.count("{")
    else:
        n = content.count(b"[") + content.count(b"{")
    if n > MAX_CONTAINERS:
        raise ScenarioError(
            "file",
            f"{n} '[' and '{{' in the text, more lists and objects than a scenario can "
            f"hold (MAX_CONTAINERS = {MAX_CONTAINERS})",
        )


def _count(value: Any, budget: int) -> int:
    """Values in ``value`` (itself included); counting stops once past ``budget`` (never a whole big list).

    A container inside itself is not descended into again (``check_json_data`` reports it).
    """
    n = 1
    stack: list[tuple[Iterator[Any], int]] = []
    active: set[int] = set()

    def enter(v: Any) -> None:
        if isinstance(v, (Mapping, list, tuple)) and id(v) not in active:
            active.add(id(v))
            stack.append((iter(v.values() if isinstance(v, Mapping) else v), id(v)))

    enter(value)
    while stack and n <= budget:
        items, key = stack[-1]
        v = next(items, _END)
        if v is _END:
            stack.pop()
            active.discard(key)
            continue
        n += 1
        enter(v)
    return n


def _mesh_arrays(shape: Mapping[str, Any]) -> tuple[str, ...]:
    """Return the mesh arrays of a vertex shape (``vertices`` and ``faces``); none for any other shape."""
    if "vertices" in shape and all(k in MESH_ARRAYS for k in shape):
        return MESH_ARRAYS
    return ()


def _parts(data: Mapping[str, Any]) -> tuple[list[tuple[str, Any]], list[tuple[str, Any]]]:
    """(key, value) of everything outside the mesh arrays, one level deep into ``object.shape``; the mesh arrays.

    Only a vertex shape has mesh arrays: a ``faces`` beside a ``box`` counts as any other value.
    """
    out: list[tuple[str, Any]] = []
    mesh: list[tuple[str, Any]] = []
    for key, value in data.items():
        if key == "object" and isinstance(value, Mapping):
            for k, v in value.items():
                if k == "shape" and isinstance(v, Mapping):
                    arrays = _mesh_arrays(v)
                    for sk, sv in v.items():
                        (mesh if sk in arrays else out).append((f"object.shape.{sk}", sv))
                else:
                    out.append((f"object.{k}", v))
        else:
            out.append((str(key), value))
    return out, mesh


#: Values a mesh array may hold: its own list, and a list of three numbers per row.
MESH_ARRAY_VALUES = {"object.shape.vertices": 1 + 4 * MAX_VERTICES, "object.shape.faces": 1 + 4 * MAX_FACES}


def check_values_outside_mesh(data: Mapping[str, Any], limit: int = MAX_VALUES_OUTSIDE_MESH) -> None:
    """Raise ``ScenarioError`` (naming the key where the count passed ``limit``) for too many values.

    Every array is counted: the mesh arrays of a vertex shape against their
    own bounds (a list of ``[x, y, z]`` or ``[i, j, k]`` rows, at most
    ``MAX_VERTICES`` and ``MAX_FACES`` of them), everything else together
    against ``limit``.
    """
    outside, mesh = _parts(data)
    used = 1
    for key, value in outside:
        used += _count(value, limit - used)
        if used > limit:
            raise ScenarioError(
                key,
                f"more than MAX_VALUES_OUTSIDE_MESH = {limit} values outside the mesh "
                "arrays in the scenario (a scenario needs a few hundred)",
            )
    for key, value in mesh:
        cap = MESH_ARRAY_VALUES[key]
        rows = MAX_VERTICES if key.endswith("vertices") else MAX_FACES
        if isinstance(value, list) and len(value) > rows:
            continue  # too many rows: the shape's reader refuses it by its length, naming its limit
        if _count(value, cap) > cap:
            raise ScenarioError(
                key, f"more than {cap} values: at most {rows} rows of three numbers each (a list, then the rows)"
            )
