"""``object.shape``: a box, a pyramid, vertices and faces, or a mesh file, made a checked ``Body``.

Boxes and pyramids are built in closed form (``solver.mechanics.solids``);
vertex/face meshes and mesh files go through trimesh, imported only for them.
Checked bodies are cached by shape (a drag re-reads the same object many
times a second).
"""

from __future__ import annotations

import io
import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.fields import brief, clip, mapping, number, point, vector
from solver.io.limits import limit_text, limits
from solver.io.paths import MESH_TYPES as MESH_FILE_TYPES
from solver.io.paths import scenario_mesh_path
from solver.io.reading import read_bounded
from solver.kept import Kept
from solver.mechanics.geometry import Body, body_from_mesh
from solver.mechanics.solids import box_body, pyramid_body
from solver.tolerances import Tolerances

if TYPE_CHECKING:
    import trimesh

FloatArray = NDArray[np.float64]
KEY = "object.shape"
#: Bodies kept for reuse.
BODY_CACHE_SIZE = 16
_BODY_CACHE: Kept[str, Body] = Kept(BODY_CACHE_SIZE)
#: The keys each kind of shape uses (the first names the kind); any other key is refused.
SHAPE_KEYS: dict[str, tuple[str, ...]] = {
    "box": ("box",),
    "pyramid": ("pyramid",),
    "vertices": ("vertices", "faces"),
    "mesh": ("mesh",),
}
#: The keys of ``object.shape.pyramid``.
PYRAMID_KEYS = ("base", "height")
_PLAIN_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")


def load_mesh_bytes(content: bytes, file_type: str, key: str = "object.shape.mesh") -> trimesh.Trimesh:
    """Read a mesh (STL, OBJ, PLY, ...) from bytes into a single triangle mesh.

    Only ``content`` is read: a format that refers to other files (an OBJ's
    material library, a glTF's buffers) cannot reach them.
    """
    cap = limits().max_file_bytes
    if len(content) > cap:
        raise ScenarioError(key, f"mesh is {len(content)} bytes, more than {limit_text('MAX_FILE_BYTES', cap)}")
    if file_type not in MESH_FILE_TYPES:  # never an archive (.bz2, .zip, .tar.gz) trimesh would unpack whole
        raise ScenarioError(
            key, f"{brief(file_type)} is not a mesh type the solver reads ({', '.join(MESH_FILE_TYPES)})"
        )
    import trimesh

    try:
        loaded = trimesh.load(io.BytesIO(content), file_type=file_type, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for broken files
        raise ScenarioError(key, f"cannot read the {brief(file_type)} mesh: {clip(str(exc))}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ScenarioError(key, f"the {brief(file_type)} file holds no triangle mesh")
    return loaded


def _vertex_mesh(shape: Mapping[str, Any]) -> trimesh.Trimesh:
    """``vertices`` (V, 3) and ``faces`` (F, 3) of the shape, checked, as a trimesh mesh."""
    lim = limits()
    verts, faces = shape["vertices"], shape.get("faces")
    if not isinstance(verts, (list, tuple)) or not verts:
        raise ScenarioError(f"{KEY}.vertices", "must be a non-empty list of [x, y, z]")
    if len(verts) > lim.max_vertices:
        raise ScenarioError(
            f"{KEY}.vertices", f"{len(verts)} vertices, more than {limit_text('MAX_VERTICES', lim.max_vertices)}"
        )
    if not isinstance(faces, (list, tuple)) or not faces:
        raise ScenarioError(f"{KEY}.faces", "must be a non-empty list of [i, j, k]")
    if len(faces) > lim.max_faces:
        raise ScenarioError(f"{KEY}.faces", f"{len(faces)} faces, more than {limit_text('MAX_FACES', lim.max_faces)}")
    V = np.array([point(v, f"{KEY}.vertices[{i}]") for i, v in enumerate(verts)])
    F = np.zeros((len(faces), 3), dtype=np.int64)
    for i, f in enumerate(faces):
        fk = f"{KEY}.faces[{i}]"
        if not isinstance(f, (list, tuple)) or len(f) != 3:
            raise ScenarioError(fk, "must be three vertex indices")
        for j, idx in enumerate(f):
            if isinstance(idx, bool) or not isinstance(idx, int) or not 0 <= idx < len(V):
                raise ScenarioError(fk, f"index {brief(idx)} is not a vertex index 0..{len(V) - 1}")
            F[i, j] = idx
    import trimesh

    return trimesh.Trimesh(V, F, process=True)


def _box(shape: Mapping[str, Any], mass: float, inertia: FloatArray | None, tol: Tolerances) -> Body:
    size = point(shape["box"], f"{KEY}.box")
    if np.any(size <= 0.0):
        raise ScenarioError(f"{KEY}.box", "every edge must be > 0")
    return box_body(size, mass, inertia, KEY, tol)


def _pyramid(shape: Mapping[str, Any], mass: float, inertia: FloatArray | None, tol: Tolerances) -> Body:
    p = mapping(shape["pyramid"], f"{KEY}.pyramid")
    if "base" not in p or "height" not in p:
        raise ScenarioError(f"{KEY}.pyramid", "needs base [a, b] and height h")
    cap = limits().max_coordinate
    base = vector(p["base"], f"{KEY}.pyramid.base", 2, hi=cap, hi_name="MAX_COORDINATE", unit="m")
    if np.any(base <= 0.0):
        raise ScenarioError(f"{KEY}.pyramid.base", "every edge must be > 0")
    h = number(p["height"], f"{KEY}.pyramid.height", lo=0.0, lo_open=True, hi=cap, hi_name="MAX_COORDINATE", unit="m")
    return pyramid_body(base, h, mass, inertia, KEY, tol)


def shape_kind(shape: Mapping[str, Any]) -> str:
    """Return the kind of ``object.shape`` (``box``, ``pyramid``, ``vertices``, ``mesh``), refusing unused keys.

    A key the shape's kind does not use (``faces`` beside ``box``, ``apex`` in
    a pyramid) is refused, naming the key: it would otherwise be carried,
    uncounted and unchecked, into every plan.
    """
    kinds = [k for k in SHAPE_KEYS if k in shape]
    if len(kinds) != 1:
        raise ScenarioError(KEY, "must have exactly one of box, pyramid, vertices/faces, mesh")
    kind = kinds[0]
    used = SHAPE_KEYS[kind]
    _refuse_unused(shape, used, KEY, f"a {kind} shape")
    inner = shape[kind]
    if kind == "pyramid" and isinstance(inner, Mapping):
        _refuse_unused(inner, PYRAMID_KEYS, f"{KEY}.pyramid", "a pyramid")
    return kind


def _refuse_unused(entries: Mapping[str, Any], used: tuple[str, ...], key: str, what: str) -> None:
    """Raise ``ScenarioError`` naming the first key of ``entries`` not in ``used``."""
    for k in entries:
        if k not in used:
            takes = f"it takes only {' and '.join(used)}"
            if isinstance(k, str) and _PLAIN_KEY.fullmatch(k):
                raise ScenarioError(f"{key}.{k}", f"{what} does not use this key ({takes})")
            raise ScenarioError(key, f"{what} does not use the key {brief(k)} ({takes})")


def shape_body(
    shape: Mapping[str, Any], base_dir: Path | None, mass: float, inertia: FloatArray | None, tol: Tolerances
) -> Body:
    """Return the checked body of ``object.shape`` (uncached)."""
    kinds = [shape_kind(shape)]
    if kinds[0] == "box":
        return _box(shape, mass, inertia, tol)
    if kinds[0] == "pyramid":
        return _pyramid(shape, mass, inertia, tol)
    if kinds[0] == "vertices":
        return body_from_mesh(_vertex_mesh(shape), mass, KEY, inertia, tol)
    rel = shape["mesh"]
    path = scenario_mesh_path(rel, base_dir)
    mesh = load_mesh_bytes(read_bounded(path, f"{KEY}.mesh"), Path(rel).suffix.lstrip(".").lower() or "stl")
    return body_from_mesh(mesh, mass, KEY, inertia, tol)


def cached_body(
    shape: Mapping[str, Any], base: Path | None, mass: float, inertia: FloatArray | None, tol: Tolerances
) -> Body:
    """Return the checked body of a shape, reused while the shape, mass, inertia and mesh file are unchanged.

    Only the checked, frozen result is cached; a shape that fails is read again
    (and fails again) each time.  The key holds the shape's JSON, and for a mesh
    file its resolved path, size and modification time.
    """
    try:
        text = json.dumps(shape, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError):
        text = None  # not plain JSON data: no caching, let the checks speak
    if text is None or len(text) > limits().max_cached_shape_chars:
        return shape_body(shape, base, mass, inertia, tol)
    file_part = ""
    if "mesh" in shape:
        path = scenario_mesh_path(shape["mesh"], base)
        st = path.stat()
        file_part = f"{path}|{st.st_size}|{st.st_mtime_ns}"
    key = "|".join(
        [text, file_part, repr(mass), repr(None if inertia is None else inertia.tolist()), repr(tol), repr(limits())]
    )
    body = _BODY_CACHE.get(key)
    if body is not None:
        return body
    return _BODY_CACHE.put(key, shape_body(shape, base, mass, inertia, tol))
