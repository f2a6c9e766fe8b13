"""Reading ``graspless-scenario/1`` files into a checked, frozen ``Scenario``.

Every violation of the contract (``shared/spec/scenario-format.md``) raises
``ScenarioError`` naming the key and the reason.  Nothing is written.

Besides the contract, a scenario must stay within limits that keep the
numerics finite and a solve bounded; each error names its limit:

- sizes: ``MAX_FILE_BYTES`` (a scenario or mesh file), ``MAX_FINGERS``,
  ``MAX_CONTACTS`` (explicit environment contacts, and floor contacts too),
  ``MAX_CONE_EDGES``, ``MAX_DEPTH`` (nesting of the JSON), ``MAX_VALUES``
  (values in all), and ``geometry.MAX_VERTICES`` / ``geometry.MAX_FACES``;
- magnitudes: ``geometry.MAX_COORDINATE`` (any length or coordinate, m),
  ``geometry.MIN_EXTENT`` (the object's size, m), ``MAX_GRAVITY``,
  ``MAX_FORCE`` (f_max, the weight M g, each force of ``external_wrench``
  and each of its moments divided by the object's size),
  ``MAX_FORCE_RATIO`` (f_max against the weight or the external wrench,
  when they are not zero), ``MIN_MU`` and ``MAX_MU`` (a friction coefficient
  is 0 or between them), ``MAX_SPEED`` (each component of ``motion.linear``
  and ``motion.angular``);
- every value, known key or not, must be JSON data: objects with string
  keys, lists, strings, finite numbers, booleans, null (the plan file carries
  the scenario back, and a plan is strict JSON).

Mesh files (``object.shape.mesh``) are read only from inside the scenario's
folder (for a dict: ``base_dir``, else the working directory) or the assets
folder ``ASSETS_DIR`` (``assets/`` beside the package, or the folder named by
the environment variable ``GRASPLESS_ASSETS``, which is then readable by every
scenario): absolute paths, ``..`` escapes and symbolic links leading out are
refused.

A scenario may have no fingers at all: its only combination is the empty one,
and the plan says whether the environment alone holds the object (``stable``
only if problem (5) has a positive z without fingers, as for a box at rest
among enough contacts; a box sliding on the floor with nothing pushing it has
no stable mode).
"""

from __future__ import annotations

import copy
import json
import math
import os
import reprlib
import threading
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.value_count import check_containers_before_parsing, check_values_outside_mesh
from solver.mechanics.geometry import (
    MAX_COORDINATE,
    MAX_FACES,
    MAX_VERTICES,
    Body,
    body_from_mesh,
    box_mesh,
    closest_faces,
    pyramid_mesh,
    robust_norm,
)
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

FORMAT = "graspless-scenario/1"
#: Largest scenario or mesh file read, in bytes.
MAX_FILE_BYTES = 32 * 1024 * 1024
#: Most fingers a scenario may have (the search visits up to 2^n combinations).
MAX_FINGERS = 12
#: Most explicit environment contacts.
MAX_CONTACTS = 1000
#: Largest number of friction-cone edges.
MAX_CONE_EDGES = 128
#: Most force coefficients per sphere vertex in problem (5) (static contacts x s + sliding
#: contacts + fingers x s): bounds the LP size, so no scenario can tie the server up for long.
MAX_BLOCK_COLUMNS = 2048
#: Deepest nesting of objects and lists in a scenario.
MAX_DEPTH = 64
#: Most values (numbers, strings, lists, objects) in a scenario: a bound on the work of reading it.
MAX_VALUES = 16 * 1024 * 1024
#: Largest gravity [m/s^2].
MAX_GRAVITY = 1e6
#: Largest force [N]: the weight M g, each force of ``external_wrench``
#: (and each of its moments divided by the object's size).
MAX_FORCE = 1e12
#: Largest ratio of a finger's f_max to the known force (the weight M g, or the external wrench's
#: largest force or moment / size, when not zero): HiGHS failed on f_max = 1e12 N against a 1e-8 N weight.
MAX_FORCE_RATIO = 1e12
#: Largest friction coefficient.  Cone edges then lean within 0.6 degrees of the tangent plane;
#: wider cones made the LPs ill-posed (HiGHS ended in "unknown" or "not set", or called z
#: unbounded, for mu = 1e3 .. 1e6 on the paper's examples).
MAX_MU = 100.0
#: Smallest positive friction coefficient: a narrower cone has edges so nearly parallel that the
#: LPs lose their resolution (HiGHS ended in "unknown" for mu = 1e-6 on the tumbling example).
#: A frictionless contact is mu = 0.
MIN_MU = 1e-4
#: Largest component of ``motion.linear`` [m/s] and ``motion.angular`` [rad/s].
MAX_SPEED = 1e6
#: The mesh file types read (by extension): never archives, which trimesh would decompress whole.
MESH_FILE_TYPES = ("stl", "obj", "ply")
#: Environment variable naming the assets folder (scenarios/, meshes/) of an installed package.
ASSETS_ENV = "GRASPLESS_ASSETS"


def assets_dir() -> Path:
    """The assets folder: ``$GRASPLESS_ASSETS`` when set, else ``assets/`` beside the package.

    A non-editable install (``pip install .``) does not carry ``assets/``:
    there, set ``GRASPLESS_ASSETS`` to a copy of the checkout's ``assets/``.
    """
    env = os.environ.get(ASSETS_ENV, "").strip()
    if env:
        return Path(env).expanduser().resolve()
    return Path(__file__).resolve().parents[2] / "assets"


#: Where mesh files may live besides the scenario's own folder (read once, at import).
ASSETS_DIR = assets_dir()

_TOP_KEYS = {
    "format", "name", "object", "pose", "environment", "motion", "gravity",
    "external_wrench", "finger_defaults", "fingers", "model",
}


@dataclass(frozen=True, eq=False)
class Finger:
    """One fingertip contact.

    point : (3,) float, object frame [m]; normal : (3,) float, inward unit;
    mu : float; f_max : float [N].
    """

    point: FloatArray
    normal: FloatArray
    mu: float
    f_max: float


@dataclass(frozen=True, eq=False)
class EnvContactSpec:
    """An environment contact before its state is known (object frame)."""

    point: FloatArray
    normal: FloatArray
    mu: float


@dataclass(frozen=True)
class ModelOptions:
    """``model`` block: s, cone phase, sphere polytope, scaling R."""

    cone_edges: int = 6
    cone_phase_deg: float = 0.0
    sphere: str = "paper-76"
    scaling: str = "inertia"


@dataclass(frozen=True, eq=False)
class Scenario:
    """A checked scenario; ``to_dict()`` gives it back with defaults filled in.

    Attributes
    ----------
    body : Body
        The polyhedron with its mass properties.
    rotation : (3, 3) float
        Object frame relative to the world (x_world = rotation @ x_object).
    env : tuple of EnvContactSpec
        Environment contacts (floor contacts already found).
    linear, angular, about : (3,) float
        Desired twist, object frame [m/s], [rad/s], [m].
    gravity : float
        g [m/s^2].
    external_wrench : (6,) float
        Known extra wrench, object frame, moments about the COM [N, N m].
    fingers : tuple of Finger
    model : ModelOptions
    """

    name: str
    body: Body
    rotation: FloatArray
    env: tuple[EnvContactSpec, ...]
    linear: FloatArray
    angular: FloatArray
    about: FloatArray
    gravity: float
    external_wrench: FloatArray
    fingers: tuple[Finger, ...]
    model: ModelOptions
    data: Mapping[str, Any]
    base_dir: Path | None = None

    @property
    def n(self) -> int:
        """Number of fingers."""
        return len(self.fingers)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as read, defaults filled in (a fresh deep copy)."""
        return copy.deepcopy(dict(self.data))

    def with_finger(self, i: int, point: FloatArray, normal: FloatArray | None = None) -> Scenario:
        """A new scenario with finger ``i`` moved to ``point`` (normal from its face unless given)."""
        data = self.to_dict()
        finger = dict(data["fingers"][i])
        finger["point"] = [float(v) for v in point]
        if normal is None:
            finger.pop("normal", None)
        else:
            finger["normal"] = [float(v) for v in normal]
        data["fingers"][i] = finger
        return load_scenario(data, base_dir=self.base_dir)


# --------------------------------------------------------------------- checks

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlevel = 3


def _brief(value: Any) -> str:
    """A short repr of a value for an error message (never huge, never recursing deeply)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {value.bit_length()} bits"  # repr() of a huge int may itself fail
    return _REPR.repr(value)


def _clip(text: str, size: int = 160) -> str:
    """``text`` cut to ``size`` characters for an error message."""
    return text if len(text) <= size else text[: size - 3] + "..."


def _limit(name: str, value: float, unit: str = "") -> str:
    return f"the limit {name} = {value:g}{(' ' + unit) if unit else ''}"


def _number(
    value: Any, key: str, *, lo: float | None = None, lo_open: bool = False,
    hi: float | None = None, hi_name: str = "", unit: str = "",
) -> float:
    """A finite float from a JSON number; ``hi`` bounds its magnitude (named ``hi_name`` in the error)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, f"must be a number, got {type(value).__name__}")
    try:
        x = float(value)
    except OverflowError:
        raise ScenarioError(key, f"must be a finite number, got {_brief(value)}") from None
    if not math.isfinite(x):
        raise ScenarioError(key, f"must be a finite number, got {value!r}")
    if lo is not None:
        if lo_open and not x > lo:
            raise ScenarioError(key, f"must be > {lo:g}, got {x:g}")
        if not lo_open and not x >= lo:
            raise ScenarioError(key, f"must be >= {lo:g}, got {x:g}")
    if hi is not None and not abs(x) <= hi:
        raise ScenarioError(key, f"is {x:g}, more than {_limit(hi_name, hi, unit)} in magnitude")
    return x


def _mu(value: Any, key: str) -> float:
    """A friction coefficient: 0 (frictionless) or from ``MIN_MU`` to ``MAX_MU``."""
    mu = _number(value, key, lo=0.0, hi=MAX_MU, hi_name="MAX_MU")
    if 0.0 < mu < MIN_MU:
        raise ScenarioError(key, f"is {mu:g}, less than {_limit('MIN_MU', MIN_MU)}: give 0 for a frictionless contact")
    return mu


def _vector(
    value: Any, key: str, size: int = 3, *, hi: float | None = None, hi_name: str = "", unit: str = ""
) -> FloatArray:
    if not isinstance(value, (list, tuple)):
        raise ScenarioError(key, f"must be a list of {size} numbers, got {type(value).__name__}")
    if len(value) != size:
        raise ScenarioError(key, f"must have {size} numbers, got {len(value)}")
    return np.array(
        [_number(v, f"{key}[{i}]", hi=hi, hi_name=hi_name, unit=unit) for i, v in enumerate(value)], dtype=float
    )


def _point(value: Any, key: str) -> FloatArray:
    """A point or length triple [m], every coordinate within ``MAX_COORDINATE``."""
    return _vector(value, key, hi=MAX_COORDINATE, hi_name="MAX_COORDINATE", unit="m")


def _unit(value: Any, key: str, tol: Tolerances) -> FloatArray:
    v = _vector(value, key)
    norm = robust_norm(v)
    if not norm > 0.0:
        raise ScenarioError(key, "must be a non-zero vector")
    if abs(norm - 1.0) > tol.unit_normal:
        raise ScenarioError(key, f"must be a unit vector, has length {norm:.6g}")
    big = float(np.max(np.abs(v)))
    u = v / big
    return u / np.linalg.norm(u)


def _mapping(value: Any, key: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(key, f"must be an object, got {type(value).__name__}")
    return value


def check_json_data(value: Any, key: str = "") -> None:
    """Raise ``ScenarioError`` unless ``value`` is JSON data a plan file can carry back.

    Objects (string keys), lists (or tuples), strings, finite numbers,
    booleans and null; nested at most ``MAX_DEPTH`` deep, no object inside
    itself, at most ``MAX_VALUES`` values in all.  Unknown keys are allowed by
    the format, so this is the only check many values get.
    """
    count = [0]

    def walk(v: Any, k: str, depth: int, active: set[int]) -> None:
        count[0] += 1
        if count[0] > MAX_VALUES:
            raise ScenarioError(k or "file", f"more than {_limit('MAX_VALUES', MAX_VALUES)} values in the scenario")
        if v is None or isinstance(v, (bool, str)):
            return
        if isinstance(v, int):
            if v.bit_length() > 1023:
                raise ScenarioError(k or "file", f"must be a finite number, got {_brief(v)}")
            return
        if isinstance(v, float):
            if not math.isfinite(v):
                raise ScenarioError(k or "file", f"must be a finite number, got {v!r}")
            return
        if not (isinstance(v, (dict, list, tuple)) or (depth == 0 and isinstance(v, Mapping))):
            raise ScenarioError(k or "file", f"must be JSON data, got {type(v).__name__}")
        if depth >= MAX_DEPTH:
            raise ScenarioError(k or "file", f"nested deeper than {_limit('MAX_DEPTH', MAX_DEPTH)}")
        if id(v) in active:
            raise ScenarioError(k or "file", "contains itself")
        active.add(id(v))
        if isinstance(v, Mapping):
            for name, item in v.items():
                if not isinstance(name, str):
                    raise ScenarioError(k or "file", f"keys must be strings, got {_brief(name)}")
                walk(item, f"{k}.{name}" if k else name, depth + 1, active)
        else:
            for i, item in enumerate(v):
                walk(item, f"{k}[{i}]", depth + 1, active)
        active.discard(id(v))

    walk(value, key, 0, set())


def rotation_matrix(axis: FloatArray, angle_deg: float) -> FloatArray:
    """(3, 3) float: rotation by ``angle_deg`` about unit ``axis`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float) / float(np.max(np.abs(axis)))
    a = a / np.linalg.norm(a)
    t = math.radians(math.fmod(angle_deg, 360.0))
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K)


# --------------------------------------------------------------------- shapes


def _resolve_mesh_path(rel: Any, base_dir: Path | None) -> Path:
    """The mesh file named by ``object.shape.mesh``, confined to the scenario's folder and assets/.

    The path is resolved (symbolic links followed) before the check, so a
    link inside the folder that leads out is refused like a ``..`` escape.
    """
    key = "object.shape.mesh"
    if not isinstance(rel, str) or not rel:
        raise ScenarioError(key, "must be a non-empty relative path")
    if "\x00" in rel:
        raise ScenarioError(key, "must not contain a NUL character")
    if os.path.isabs(rel) or rel.startswith(("/", "\\")) or (len(rel) > 1 and rel[1] == ":"):
        raise ScenarioError(key, f"must be a path relative to the scenario file, got absolute {_clip(rel, 300)!r}")
    try:
        base = (base_dir or Path.cwd()).resolve()
        path = (base / rel).resolve()
        allowed = [base, ASSETS_DIR.resolve()]
        if not any(path == root or root in path.parents for root in allowed):
            raise ScenarioError(key, f"{_clip(rel, 300)!r} leaves the scenario's folder and assets/")
        if not path.exists():
            raise ScenarioError(key, f"mesh file {_clip(rel, 300)!r} not found")
        if not path.is_file():
            raise ScenarioError(key, f"mesh file {_clip(rel, 300)!r} is not a regular file")
        size = path.stat().st_size
    except (OSError, RuntimeError) as exc:  # name too long, permission, symlink loop (RuntimeError in 3.11)
        raise ScenarioError(key, f"cannot open mesh file {_clip(rel, 300)!r}: {_clip(str(exc))}") from None
    if size > MAX_FILE_BYTES:
        raise ScenarioError(
            key, f"mesh file {_clip(rel, 300)!r} is {size} bytes, more than {_limit('MAX_FILE_BYTES', MAX_FILE_BYTES)}"
        )
    return path


def _read_bounded(path: Path, key: str) -> bytes:
    """The bytes of ``path``, refusing more than ``MAX_FILE_BYTES`` (even if the file grew since stat)."""
    try:
        with path.open("rb") as f:
            content = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(key, f"cannot read {_clip(str(path), 300)!r}: {exc.strerror or exc}") from None
    if len(content) > MAX_FILE_BYTES:
        raise ScenarioError(key, f"more than {_limit('MAX_FILE_BYTES', MAX_FILE_BYTES)} bytes")
    return content


def load_mesh_bytes(content: bytes, file_type: str, key: str = "object.shape.mesh") -> trimesh.Trimesh:
    """Read a mesh (STL, OBJ, PLY, ...) from bytes into a single triangle mesh.

    Only ``content`` is read: a format that refers to other files (an OBJ's
    material library, a glTF's buffers) cannot reach them.
    """
    if len(content) > MAX_FILE_BYTES:
        raise ScenarioError(key, f"mesh is {len(content)} bytes, more than {_limit('MAX_FILE_BYTES', MAX_FILE_BYTES)}")
    if file_type not in MESH_FILE_TYPES:  # never an archive (.bz2, .zip, .tar.gz) trimesh would unpack whole
        raise ScenarioError(key, f"{_brief(file_type)} is not a mesh type the solver reads "
                                 f"({', '.join(MESH_FILE_TYPES)})")
    import io

    try:
        loaded = trimesh.load(io.BytesIO(content), file_type=file_type, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for broken files
        raise ScenarioError(key, f"cannot read the {_brief(file_type)} mesh: {_clip(str(exc))}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ScenarioError(key, f"the {_brief(file_type)} file holds no triangle mesh")
    return loaded


def _shape_mesh(shape: Mapping[str, Any], base_dir: Path | None) -> trimesh.Trimesh:
    key = "object.shape"
    kinds = [k for k in ("box", "pyramid", "vertices", "mesh") if k in shape]
    if len(kinds) != 1:
        raise ScenarioError(key, "must have exactly one of box, pyramid, vertices/faces, mesh")
    kind = kinds[0]
    if kind == "box":
        size = _point(shape["box"], f"{key}.box")
        if np.any(size <= 0.0):
            raise ScenarioError(f"{key}.box", "every edge must be > 0")
        return box_mesh(size)
    if kind == "pyramid":
        p = _mapping(shape["pyramid"], f"{key}.pyramid")
        if "base" not in p or "height" not in p:
            raise ScenarioError(f"{key}.pyramid", "needs base [a, b] and height h")
        base = _vector(p["base"], f"{key}.pyramid.base", 2, hi=MAX_COORDINATE, hi_name="MAX_COORDINATE", unit="m")
        if np.any(base <= 0.0):
            raise ScenarioError(f"{key}.pyramid.base", "every edge must be > 0")
        h = _number(p["height"], f"{key}.pyramid.height", lo=0.0, lo_open=True,
                    hi=MAX_COORDINATE, hi_name="MAX_COORDINATE", unit="m")
        return pyramid_mesh(base, h)
    if kind == "vertices":
        verts, faces = shape["vertices"], shape.get("faces")
        if not isinstance(verts, (list, tuple)) or not verts:
            raise ScenarioError(f"{key}.vertices", "must be a non-empty list of [x, y, z]")
        if len(verts) > MAX_VERTICES:
            raise ScenarioError(
                f"{key}.vertices", f"{len(verts)} vertices, more than {_limit('MAX_VERTICES', MAX_VERTICES)}"
            )
        if not isinstance(faces, (list, tuple)) or not faces:
            raise ScenarioError(f"{key}.faces", "must be a non-empty list of [i, j, k]")
        if len(faces) > MAX_FACES:
            raise ScenarioError(f"{key}.faces", f"{len(faces)} faces, more than {_limit('MAX_FACES', MAX_FACES)}")
        V = np.array([_point(v, f"{key}.vertices[{i}]") for i, v in enumerate(verts)])
        F = np.zeros((len(faces), 3), dtype=np.int64)
        for i, f in enumerate(faces):
            fk = f"{key}.faces[{i}]"
            if not isinstance(f, (list, tuple)) or len(f) != 3:
                raise ScenarioError(fk, "must be three vertex indices")
            for j, idx in enumerate(f):
                if isinstance(idx, bool) or not isinstance(idx, int) or not 0 <= idx < len(V):
                    raise ScenarioError(fk, f"index {_brief(idx)} is not a vertex index 0..{len(V) - 1}")
                F[i, j] = idx
        return trimesh.Trimesh(V, F, process=True)
    rel = shape["mesh"]
    path = _resolve_mesh_path(rel, base_dir)
    return load_mesh_bytes(_read_bounded(path, f"{key}.mesh"), Path(rel).suffix.lstrip(".").lower() or "stl")


# --------------------------------------------------------------------- loading


def read_scenario_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a scenario file's JSON (size-limited) without checking its content."""
    p = Path(path)
    try:
        if not p.is_file():
            raise ScenarioError("file", f"{_clip(str(p), 300)!r} not found")
        size = p.stat().st_size
    except OSError as exc:
        raise ScenarioError("file", f"cannot open {_clip(str(p), 300)!r}: {exc.strerror or exc}") from None
    if size > MAX_FILE_BYTES:
        raise ScenarioError("file", f"{size} bytes, more than {_limit('MAX_FILE_BYTES', MAX_FILE_BYTES)}")
    return parse_scenario_json(_read_bounded(p, "file"))


def parse_scenario_json(content: bytes | str) -> dict[str, Any]:
    """Parse scenario JSON text; NaN, Infinity and numbers beyond double range are refused.

    Raises ``ScenarioError`` with key ``file`` for anything that is not a
    JSON object of at most ``MAX_FILE_BYTES`` bytes.
    """
    if not isinstance(content, (bytes, bytearray, str)):
        raise ScenarioError("file", f"must be JSON text (bytes or str), got {type(content).__name__}")
    if len(content) > MAX_FILE_BYTES or (isinstance(content, str) and len(content.encode("utf-8", "surrogatepass"))
                                         > MAX_FILE_BYTES):
        raise ScenarioError("file", f"more than {_limit('MAX_FILE_BYTES', MAX_FILE_BYTES)} bytes")

    check_containers_before_parsing(content)  # issue 15 item 10: before json.loads

    def _no_constant(name: str) -> float:
        raise ScenarioError("file", f"{name} is not a number JSON allows")

    def _finite_float(text: str) -> float:
        x = float(text)
        if not math.isfinite(x):
            raise ScenarioError("file", f"the number {_brief(text)} is beyond the range of a double")
        return x

    try:
        data = json.loads(content, parse_constant=_no_constant, parse_float=_finite_float)
    except ScenarioError:
        raise
    except (ValueError, RecursionError, TypeError) as exc:  # JSONDecodeError, UnicodeDecodeError, int digit limit
        raise ScenarioError("file", f"not valid JSON: {_clip(str(exc))}") from None
    if not isinstance(data, dict):
        raise ScenarioError("file", "the top level must be a JSON object")
    return data


def load_scenario(
    source: str | os.PathLike[str] | Mapping[str, Any],
    *,
    base_dir: str | os.PathLike[str] | None = None,
    tol: Tolerances = DEFAULT,
) -> Scenario:
    """Read and check a scenario from a file path or an already parsed dict.

    Mesh paths are relative to the scenario file's folder (for a dict:
    ``base_dir``, else the working directory) and must stay inside it or
    ``ASSETS_DIR``.  Raises ``ScenarioError`` and nothing else for bad input,
    whatever its types (see the module docstring for the limits).

    ``fingers`` may be empty: the plan then has the single, empty combination,
    stable only when the environment alone holds the object.
    """
    if isinstance(source, Mapping):
        raw: Mapping[str, Any] = source
        base = Path(base_dir) if base_dir is not None else None
    elif isinstance(source, (str, os.PathLike)):
        raw = read_scenario_file(source)
        base = Path(base_dir) if base_dir is not None else Path(source).resolve().parent
    else:
        raise ScenarioError("file", f"must be a path or a dict, got {type(source).__name__}")
    return _build(raw, base, tol)


_BODY_CACHE: OrderedDict[str, Body] = OrderedDict()
_BODY_CACHE_LOCK = threading.Lock()
#: Bodies kept for reuse (a drag re-reads the same object many times a second).
BODY_CACHE_SIZE = 16


def _cached_body(
    shape: Mapping[str, Any], base: Path | None, mass: float, inertia: FloatArray | None, tol: Tolerances
) -> Body:
    """The checked body of a shape, reused while the shape, mass, inertia and mesh file are unchanged.

    Only the checked, frozen result is cached; a shape that fails is read again
    (and fails again) each time.  The key holds the shape's JSON, and for a mesh
    file its resolved path, size and modification time.
    """
    try:
        text = json.dumps(shape, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError):
        text = None  # not plain JSON data: no caching, let the checks speak
    if text is None or len(text) > 1_000_000:
        return body_from_mesh(_shape_mesh(shape, base), mass, "object.shape", inertia, tol)
    file_part = ""
    if "mesh" in shape:
        path = _resolve_mesh_path(shape["mesh"], base)
        st = path.stat()
        file_part = f"{path}|{st.st_size}|{st.st_mtime_ns}"
    key = "|".join([text, file_part, repr(mass), repr(None if inertia is None else inertia.tolist()), repr(tol)])
    with _BODY_CACHE_LOCK:
        body = _BODY_CACHE.get(key)
        if body is not None:
            _BODY_CACHE.move_to_end(key)
            return body
    body = body_from_mesh(_shape_mesh(shape, base), mass, "object.shape", inertia, tol)
    with _BODY_CACHE_LOCK:
        _BODY_CACHE[key] = body
        while len(_BODY_CACHE) > BODY_CACHE_SIZE:
            _BODY_CACHE.popitem(last=False)
    return body


def _build(raw: Mapping[str, Any], base: Path | None, tol: Tolerances) -> Scenario:
    raw = _mapping(raw, "file")
    check_values_outside_mesh(raw)  # issue 15 item 10: before the full walk
    check_json_data(raw)
    fmt = raw.get("format")
    if fmt != FORMAT:
        raise ScenarioError("format", f"must be {FORMAT!r}, got {_brief(fmt)}")
    data: dict[str, Any] = copy.deepcopy(dict(raw))
    name = data.get("name", "")
    if not isinstance(name, str):
        raise ScenarioError("name", "must be a string")

    # object
    if "object" not in data:
        raise ScenarioError("object", "is required")
    obj = dict(_mapping(data["object"], "object"))
    if "shape" not in obj:
        raise ScenarioError("object.shape", "is required")
    shape = _mapping(obj["shape"], "object.shape")
    mass = _number(obj.get("mass", 1.0), "object.mass", lo=0.0, lo_open=True)
    obj["mass"] = mass
    inertia = None
    if "inertia" in obj:
        rows = obj["inertia"]
        if not isinstance(rows, (list, tuple)) or len(rows) != 3:
            raise ScenarioError("object.inertia", "must be a 3x3 matrix")
        inertia = np.array([_vector(r, f"object.inertia[{i}]") for i, r in enumerate(rows)])
        scale = float(np.max(np.abs(inertia)))
        if not np.allclose(inertia, inertia.T, rtol=1e-6, atol=1e-12 * scale):
            raise ScenarioError("object.inertia", "must be symmetric")
    body = _cached_body(shape, base, mass, inertia, tol)
    eig = np.linalg.eigvalsh(body.inertia)
    if not eig[0] > 1e-9 * max(eig[-1], 0.0) or not eig[-1] > 0:
        raise ScenarioError("object.inertia", f"must be positive definite (eigenvalues {eig.round(12).tolist()})")
    data["object"] = obj

    # pose
    pose = dict(_mapping(data.get("pose", {}), "pose"))
    rot = dict(_mapping(pose.get("rotation", {"axis": [0, 0, 1], "angle_deg": 0}), "pose.rotation"))
    axis = _vector(rot.get("axis", [0, 0, 1]), "pose.rotation.axis")
    if not robust_norm(axis) > 0:
        raise ScenarioError("pose.rotation.axis", "must be a non-zero vector")
    angle = _number(rot.get("angle_deg", 0.0), "pose.rotation.angle_deg")
    rot["axis"], rot["angle_deg"] = axis.tolist(), angle
    pose["rotation"] = rot
    data["pose"] = pose
    rotation = rotation_matrix(axis, angle)

    # environment
    envd = dict(_mapping(data.get("environment", {}), "environment"))
    has_floor, has_contacts = "floor" in envd, "contacts" in envd
    if has_floor == has_contacts:
        raise ScenarioError("environment", "needs exactly one of floor or contacts")
    env: list[EnvContactSpec] = []
    if has_floor:
        floor = dict(_mapping(envd["floor"], "environment.floor"))
        if "mu" not in floor:
            raise ScenarioError("environment.floor.mu", "is required")
        mu = _mu(floor["mu"], "environment.floor.mu")
        floor["mu"] = mu
        envd["floor"] = floor
        up = rotation.T @ np.array([0.0, 0.0, 1.0])
        heights = body.hull_vertices @ up
        low = heights.min()
        on_floor = body.hull_vertices[heights <= low + tol.floor_height * body.extent]
        if len(on_floor) > MAX_CONTACTS:
            raise ScenarioError(
                "environment.floor",
                f"the object rests on {len(on_floor)} hull vertices, more than {_limit('MAX_CONTACTS', MAX_CONTACTS)}"
                " floor contacts",
            )
        env = [EnvContactSpec(p.copy(), up.copy(), mu) for p in on_floor]
    else:
        contacts = envd["contacts"]
        if not isinstance(contacts, (list, tuple)) or not contacts:
            raise ScenarioError("environment.contacts", "must be a non-empty list")
        if len(contacts) > MAX_CONTACTS:
            raise ScenarioError(
                "environment.contacts", f"{len(contacts)} contacts, more than {_limit('MAX_CONTACTS', MAX_CONTACTS)}"
            )
        for i, c in enumerate(contacts):
            ck = f"environment.contacts[{i}]"
            c = _mapping(c, ck)
            for req in ("point", "normal", "mu"):
                if req not in c:
                    raise ScenarioError(f"{ck}.{req}", "is required")
            env.append(
                EnvContactSpec(
                    _point(c["point"], f"{ck}.point"),
                    _unit(c["normal"], f"{ck}.normal", tol),
                    _mu(c["mu"], f"{ck}.mu"),
                )
            )
    data["environment"] = envd

    # motion
    motion = dict(_mapping(data.get("motion", {}), "motion"))
    linear = _vector(motion.get("linear", [0, 0, 0]), "motion.linear", hi=MAX_SPEED, hi_name="MAX_SPEED", unit="m/s")
    angular = _vector(motion.get("angular", [0, 0, 0]), "motion.angular", hi=MAX_SPEED, hi_name="MAX_SPEED",
                      unit="rad/s")
    about = _point(motion["about"], "motion.about") if "about" in motion else body.com.copy()
    motion["linear"], motion["angular"], motion["about"] = linear.tolist(), angular.tolist(), about.tolist()
    data["motion"] = motion

    gravity = _number(data.get("gravity", 9.8), "gravity", lo=0.0, hi=MAX_GRAVITY, hi_name="MAX_GRAVITY",
                      unit="m/s^2")
    data["gravity"] = gravity
    if not mass * gravity <= MAX_FORCE:
        raise ScenarioError(
            "object.mass", f"the weight M g = {mass * gravity:g} N is more than {_limit('MAX_FORCE', MAX_FORCE, 'N')}"
        )
    wrench = _vector(data.get("external_wrench", [0] * 6), "external_wrench", 6)
    for i in range(6):
        cap = MAX_FORCE if i < 3 else MAX_FORCE * body.extent
        if not abs(wrench[i]) <= cap:
            what = _limit("MAX_FORCE", MAX_FORCE, "N")
            if i >= 3:
                what += f" times the object's size {body.extent:g} m"
            raise ScenarioError(f"external_wrench[{i}]", f"is {wrench[i]:g}, more than {what} in magnitude")
    data["external_wrench"] = wrench.tolist()
    known = max(mass * gravity, float(np.max(np.abs(wrench[:3]))), float(np.max(np.abs(wrench[3:]))) / body.extent)

    # fingers
    fd = dict(_mapping(data.get("finger_defaults", {}), "finger_defaults"))
    mu_def = _mu(fd.get("mu", 0.5), "finger_defaults.mu")
    fmax_def = _number(fd.get("f_max", 10.0), "finger_defaults.f_max", lo=0.0, lo_open=True,
                       hi=MAX_FORCE, hi_name="MAX_FORCE", unit="N")
    fd["mu"], fd["f_max"] = mu_def, fmax_def
    data["finger_defaults"] = fd
    if "fingers" not in data:
        raise ScenarioError("fingers", "is required")
    fl = data["fingers"]
    if not isinstance(fl, (list, tuple)):
        raise ScenarioError("fingers", f"must be a list, got {type(fl).__name__}")
    if len(fl) > MAX_FINGERS:
        raise ScenarioError("fingers", f"{len(fl)} fingers, more than {_limit('MAX_FINGERS', MAX_FINGERS)}")
    fingers: list[Finger] = []
    out_fingers = []
    for i, f in enumerate(fl):
        fk = f"fingers[{i}]"
        f = dict(_mapping(f, fk))
        if "point" not in f:
            raise ScenarioError(f"{fk}.point", "is required")
        point = _point(f["point"], f"{fk}.point")
        mu = _mu(f.get("mu", mu_def), f"{fk}.mu")
        fmax = _number(f.get("f_max", fmax_def), f"{fk}.f_max", lo=0.0, lo_open=True,
                       hi=MAX_FORCE, hi_name="MAX_FORCE", unit="N")
        if known > 0.0 and fmax > MAX_FORCE_RATIO * known:
            raise ScenarioError(
                f"{fk}.f_max" if "f_max" in f else "finger_defaults.f_max",
                f"is {fmax:g} N, more than {_limit('MAX_FORCE_RATIO', MAX_FORCE_RATIO)} times the largest known "
                f"force {known:g} N (the weight M g or the external wrench)",
            )
        normal = _finger_normal(body, point, f.get("normal"), fk, tol)
        fingers.append(Finger(point, normal, mu, fmax))
        f["point"], f["mu"], f["f_max"] = point.tolist(), mu, fmax
        out_fingers.append(f)
    data["fingers"] = out_fingers

    # model
    md = dict(_mapping(data.get("model", {}), "model"))
    s = md.get("cone_edges", 6)
    if isinstance(s, bool) or not isinstance(s, int) or not 3 <= s <= MAX_CONE_EDGES:
        raise ScenarioError(
            "model.cone_edges",
            f"must be an integer from 3 to {MAX_CONE_EDGES} (the limit MAX_CONE_EDGES), got {_brief(s)}",
        )
    phase = _number(md.get("cone_phase_deg", 0.0), "model.cone_phase_deg")
    sphere = md.get("sphere", "paper-76")
    if sphere != "paper-76":
        raise ScenarioError("model.sphere", f"must be 'paper-76', got {_brief(sphere)}")
    scaling = md.get("scaling", "inertia")
    if not isinstance(scaling, str) or scaling not in ("inertia", "identity"):
        raise ScenarioError("model.scaling", f"must be 'inertia' or 'identity', got {_brief(scaling)}")
    md.update(cone_edges=s, cone_phase_deg=phase, sphere=sphere, scaling=scaling)
    data["model"] = md

    scenario = Scenario(
        name=name,
        body=body,
        rotation=rotation,
        env=tuple(env),
        linear=linear,
        angular=angular,
        about=about,
        gravity=gravity,
        external_wrench=wrench,
        fingers=tuple(fingers),
        model=ModelOptions(s, phase, sphere, scaling),
        data=data,
        base_dir=base,
    )
    from solver.mechanics.contacts import env_contacts

    contacts = env_contacts(scenario, tol)  # a motion into the environment is bad input
    columns = sum(c.edges.shape[1] for c in contacts) + len(fingers) * s
    if columns > MAX_BLOCK_COLUMNS:
        raise ScenarioError(
            "model.cone_edges",
            f"{len(contacts)} environment contacts and {len(fingers)} fingers with {s} cone edges give {columns} "
            f"force coefficients per sphere vertex, more than the limit MAX_BLOCK_COLUMNS = {MAX_BLOCK_COLUMNS}",
        )
    return scenario


#: A fingertip lies on one face unless another face is within this distance of it, relative to
#: the object's size.  It is the resolution of the closest-point computation (whose rounding is
#: ~1e-15), so that a point 1e-6 m from an edge of a millimetre object still lies on its face;
#: ``Tolerances.on_face`` can only make it tighter.
ON_FACE = 1e-9


def _finger_normal(body: Body, point: FloatArray, given: Any, key: str, tol: Tolerances) -> FloatArray:
    """Inward unit normal at a fingertip: the given one, or the face's.

    A point on an edge or a vertex (several faces within ``ON_FACE`` of it)
    must give its normal; a given normal must point into the object at one of
    the faces the point lies on.
    """
    d_min, d = closest_faces(body, point)
    if d_min > tol.on_surface * body.extent:
        raise ScenarioError(f"{key}.point", f"{d_min:.3g} m off the object's surface")
    near = body.face_normals[d <= d_min + min(tol.on_face, ON_FACE) * body.extent]
    if given is not None:
        n = _unit(given, f"{key}.normal", tol)
        inward = float(np.max(-(near @ n)))
        if not inward > 1e-9:
            raise ScenarioError(
                f"{key}.normal", f"must point into the object (its component along the face's inward normal is "
                f"{inward:.3g})",
            )
        return n
    distinct = [near[0]]
    for nrm in near[1:]:
        if all(float(nrm @ u) < 1.0 - 1e-9 for u in distinct):
            distinct.append(nrm)
    if len(distinct) > 1:
        raise ScenarioError(
            f"{key}.normal",
            f"the point lies on an edge or vertex ({len(distinct)} faces meet there); give the normal",
        )
    return -distinct[0]
