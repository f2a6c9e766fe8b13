"""Reading ``graspless-scenario/1`` files into a checked, frozen ``Scenario``.

Every violation of the contract (``shared/spec/scenario-format.md``) raises
``ScenarioError`` naming the key and the reason.  Nothing is written.
"""

from __future__ import annotations

import copy
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from .errors import ScenarioError
from .geometry import Body, body_from_mesh, box_mesh, closest_faces, pyramid_mesh
from .tolerances import DEFAULT, Tolerances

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
#: Where mesh files may live besides the scenario's own folder.
ASSETS_DIR = Path(__file__).resolve().parent.parent / "assets"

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


def _number(value: Any, key: str, *, lo: float | None = None, lo_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, f"must be a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(key, f"must be a finite number, got {value!r}")
    if lo is not None:
        if lo_open and not x > lo:
            raise ScenarioError(key, f"must be > {lo:g}, got {x:g}")
        if not lo_open and not x >= lo:
            raise ScenarioError(key, f"must be >= {lo:g}, got {x:g}")
    return x


def _vector(value: Any, key: str, size: int = 3) -> FloatArray:
    if not isinstance(value, (list, tuple)):
        raise ScenarioError(key, f"must be a list of {size} numbers, got {type(value).__name__}")
    if len(value) != size:
        raise ScenarioError(key, f"must have {size} numbers, got {len(value)}")
    return np.array([_number(v, f"{key}[{i}]") for i, v in enumerate(value)], dtype=float)


def _unit(value: Any, key: str, tol: Tolerances) -> FloatArray:
    v = _vector(value, key)
    norm = float(np.linalg.norm(v))
    if not norm > 0.0:
        raise ScenarioError(key, "must be a non-zero vector")
    if abs(norm - 1.0) > tol.unit_normal:
        raise ScenarioError(key, f"must be a unit vector, has length {norm:.6g}")
    return v / norm


def _mapping(value: Any, key: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(key, f"must be an object, got {type(value).__name__}")
    return value


def _only(d: Mapping[str, Any], allowed: set[str], key: str) -> None:
    # Unknown keys are allowed (the format is extensible); only types of known keys are checked.
    del d, allowed, key


def rotation_matrix(axis: FloatArray, angle_deg: float) -> FloatArray:
    """(3, 3) float: rotation by ``angle_deg`` about unit ``axis`` (Rodrigues)."""
    a = axis / np.linalg.norm(axis)
    t = math.radians(angle_deg)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K)


# --------------------------------------------------------------------- shapes


def _resolve_mesh_path(rel: Any, base_dir: Path | None) -> Path:
    key = "object.shape.mesh"
    if not isinstance(rel, str) or not rel:
        raise ScenarioError(key, "must be a non-empty relative path")
    if os.path.isabs(rel) or rel.startswith(("/", "\\")) or (len(rel) > 1 and rel[1] == ":"):
        raise ScenarioError(key, f"must be a path relative to the scenario file, got absolute {rel!r}")
    base = (base_dir or Path.cwd()).resolve()
    path = (base / rel).resolve()
    allowed = [base, ASSETS_DIR.resolve()]
    if not any(path == root or root in path.parents for root in allowed):
        raise ScenarioError(key, f"{rel!r} leaves the scenario's folder and assets/")
    if not path.is_file():
        raise ScenarioError(key, f"mesh file {rel!r} not found")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ScenarioError(key, f"mesh file is {size} bytes, more than the limit {MAX_FILE_BYTES}")
    return path


def load_mesh_bytes(content: bytes, file_type: str, key: str = "object.shape.mesh") -> trimesh.Trimesh:
    """Read a mesh (STL, OBJ, PLY, ...) from bytes into a single triangle mesh."""
    if len(content) > MAX_FILE_BYTES:
        raise ScenarioError(key, f"mesh is {len(content)} bytes, more than the limit {MAX_FILE_BYTES}")
    import io

    try:
        loaded = trimesh.load(io.BytesIO(content), file_type=file_type, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for broken files
        raise ScenarioError(key, f"cannot read the {file_type} mesh: {exc}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ScenarioError(key, f"the {file_type} file holds no triangle mesh")
    return loaded


def _shape_mesh(shape: Mapping[str, Any], base_dir: Path | None) -> trimesh.Trimesh:
    key = "object.shape"
    kinds = [k for k in ("box", "pyramid", "vertices", "mesh") if k in shape]
    if len(kinds) != 1:
        raise ScenarioError(key, "must have exactly one of box, pyramid, vertices/faces, mesh")
    kind = kinds[0]
    if kind == "box":
        size = _vector(shape["box"], f"{key}.box")
        if np.any(size <= 0.0):
            raise ScenarioError(f"{key}.box", "every edge must be > 0")
        return box_mesh(size)
    if kind == "pyramid":
        p = _mapping(shape["pyramid"], f"{key}.pyramid")
        if "base" not in p or "height" not in p:
            raise ScenarioError(f"{key}.pyramid", "needs base [a, b] and height h")
        base = _vector(p["base"], f"{key}.pyramid.base", 2)
        if np.any(base <= 0.0):
            raise ScenarioError(f"{key}.pyramid.base", "every edge must be > 0")
        h = _number(p["height"], f"{key}.pyramid.height", lo=0.0, lo_open=True)
        return pyramid_mesh(base, h)
    if kind == "vertices":
        from .geometry import MAX_FACES, MAX_VERTICES

        verts, faces = shape["vertices"], shape.get("faces")
        if not isinstance(verts, list) or not verts:
            raise ScenarioError(f"{key}.vertices", "must be a non-empty list of [x, y, z]")
        if len(verts) > MAX_VERTICES:
            raise ScenarioError(f"{key}.vertices", f"{len(verts)} vertices, more than the limit {MAX_VERTICES}")
        if not isinstance(faces, list) or not faces:
            raise ScenarioError(f"{key}.faces", "must be a non-empty list of [i, j, k]")
        if len(faces) > MAX_FACES:
            raise ScenarioError(f"{key}.faces", f"{len(faces)} faces, more than the limit {MAX_FACES}")
        V = np.array([_vector(v, f"{key}.vertices[{i}]") for i, v in enumerate(verts)])
        F = np.zeros((len(faces), 3), dtype=np.int64)
        for i, f in enumerate(faces):
            fk = f"{key}.faces[{i}]"
            if not isinstance(f, list) or len(f) != 3:
                raise ScenarioError(fk, "must be three vertex indices")
            for j, idx in enumerate(f):
                if isinstance(idx, bool) or not isinstance(idx, int) or not 0 <= idx < len(V):
                    raise ScenarioError(fk, f"index {idx!r} is not a vertex index 0..{len(V) - 1}")
                F[i, j] = idx
        return trimesh.Trimesh(V, F, process=True)
    path = _resolve_mesh_path(shape["mesh"], base_dir)
    return load_mesh_bytes(path.read_bytes(), path.suffix.lstrip(".").lower() or "stl")


# --------------------------------------------------------------------- loading


def read_scenario_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a scenario file's JSON (size-limited) without checking its content."""
    p = Path(path)
    if not p.is_file():
        raise ScenarioError("file", f"{str(p)!r} not found")
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise ScenarioError("file", f"{size} bytes, more than the limit {MAX_FILE_BYTES}")
    return parse_scenario_json(p.read_bytes())


def parse_scenario_json(content: bytes | str) -> dict[str, Any]:
    """Parse scenario JSON text; NaN and Infinity are refused."""
    if len(content) > MAX_FILE_BYTES:
        raise ScenarioError("file", f"{len(content)} bytes, more than the limit {MAX_FILE_BYTES}")

    def _no_constant(name: str) -> float:
        raise ScenarioError("file", f"{name} is not a number JSON allows")

    try:
        data = json.loads(content, parse_constant=_no_constant)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ScenarioError("file", f"not valid JSON: {exc}") from None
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
    ``base_dir``, else the working directory).  Raises ``ScenarioError``.
    """
    if isinstance(source, Mapping):
        raw: Mapping[str, Any] = source
        base = Path(base_dir) if base_dir is not None else None
    else:
        raw = read_scenario_file(source)
        base = Path(base_dir) if base_dir is not None else Path(source).resolve().parent
    return _build(raw, base, tol)


def _build(raw: Mapping[str, Any], base: Path | None, tol: Tolerances) -> Scenario:
    raw = _mapping(raw, "file")
    fmt = raw.get("format")
    if fmt != FORMAT:
        raise ScenarioError("format", f"must be {FORMAT!r}, got {fmt!r}")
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
        if not isinstance(rows, list) or len(rows) != 3:
            raise ScenarioError("object.inertia", "must be a 3x3 matrix")
        inertia = np.array([_vector(r, f"object.inertia[{i}]") for i, r in enumerate(rows)])
    mesh = _shape_mesh(shape, base)
    body = body_from_mesh(mesh, mass, "object.shape", inertia, tol)
    if not np.allclose(body.inertia, body.inertia.T, rtol=1e-6, atol=1e-12 * mass * body.extent**2):
        raise ScenarioError("object.inertia", "must be symmetric")
    eig = np.linalg.eigvalsh(body.inertia)
    if not eig[0] > 1e-9 * max(eig[-1], 0.0) or not eig[-1] > 0:
        raise ScenarioError("object.inertia", f"must be positive definite (eigenvalues {eig.round(12).tolist()})")
    data["object"] = obj

    # pose
    pose = dict(_mapping(data.get("pose", {}), "pose"))
    rot = dict(_mapping(pose.get("rotation", {"axis": [0, 0, 1], "angle_deg": 0}), "pose.rotation"))
    axis = _vector(rot.get("axis", [0, 0, 1]), "pose.rotation.axis")
    if not np.linalg.norm(axis) > 0:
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
        mu = _number(floor["mu"], "environment.floor.mu", lo=0.0)
        floor["mu"] = mu
        envd["floor"] = floor
        up = rotation.T @ np.array([0.0, 0.0, 1.0])
        heights = body.hull_vertices @ up
        low = heights.min()
        on_floor = body.hull_vertices[heights <= low + tol.floor_height * body.extent]
        env = [EnvContactSpec(p.copy(), up.copy(), mu) for p in on_floor]
    else:
        contacts = envd["contacts"]
        if not isinstance(contacts, list) or not contacts:
            raise ScenarioError("environment.contacts", "must be a non-empty list")
        if len(contacts) > MAX_CONTACTS:
            raise ScenarioError("environment.contacts", f"{len(contacts)} contacts, more than the limit {MAX_CONTACTS}")
        for i, c in enumerate(contacts):
            ck = f"environment.contacts[{i}]"
            c = _mapping(c, ck)
            for req in ("point", "normal", "mu"):
                if req not in c:
                    raise ScenarioError(f"{ck}.{req}", "is required")
            env.append(
                EnvContactSpec(
                    _vector(c["point"], f"{ck}.point"),
                    _unit(c["normal"], f"{ck}.normal", tol),
                    _number(c["mu"], f"{ck}.mu", lo=0.0),
                )
            )
    data["environment"] = envd

    # motion
    motion = dict(_mapping(data.get("motion", {}), "motion"))
    linear = _vector(motion.get("linear", [0, 0, 0]), "motion.linear")
    angular = _vector(motion.get("angular", [0, 0, 0]), "motion.angular")
    about = _vector(motion["about"], "motion.about") if "about" in motion else body.com.copy()
    motion["linear"], motion["angular"], motion["about"] = linear.tolist(), angular.tolist(), about.tolist()
    data["motion"] = motion

    gravity = _number(data.get("gravity", 9.8), "gravity", lo=0.0)
    data["gravity"] = gravity
    wrench = _vector(data.get("external_wrench", [0] * 6), "external_wrench", 6)
    data["external_wrench"] = wrench.tolist()

    # fingers
    fd = dict(_mapping(data.get("finger_defaults", {}), "finger_defaults"))
    mu_def = _number(fd.get("mu", 0.5), "finger_defaults.mu", lo=0.0)
    fmax_def = _number(fd.get("f_max", 10.0), "finger_defaults.f_max", lo=0.0, lo_open=True)
    fd["mu"], fd["f_max"] = mu_def, fmax_def
    data["finger_defaults"] = fd
    if "fingers" not in data:
        raise ScenarioError("fingers", "is required")
    fl = data["fingers"]
    if not isinstance(fl, list):
        raise ScenarioError("fingers", f"must be a list, got {type(fl).__name__}")
    if len(fl) > MAX_FINGERS:
        raise ScenarioError("fingers", f"{len(fl)} fingers, more than the limit {MAX_FINGERS}")
    fingers: list[Finger] = []
    out_fingers = []
    for i, f in enumerate(fl):
        fk = f"fingers[{i}]"
        f = dict(_mapping(f, fk))
        if "point" not in f:
            raise ScenarioError(f"{fk}.point", "is required")
        point = _vector(f["point"], f"{fk}.point")
        mu = _number(f.get("mu", mu_def), f"{fk}.mu", lo=0.0)
        fmax = _number(f.get("f_max", fmax_def), f"{fk}.f_max", lo=0.0, lo_open=True)
        normal = _finger_normal(body, point, f.get("normal"), fk, tol)
        fingers.append(Finger(point, normal, mu, fmax))
        f["point"], f["mu"], f["f_max"] = point.tolist(), mu, fmax
        out_fingers.append(f)
    data["fingers"] = out_fingers

    # model
    md = dict(_mapping(data.get("model", {}), "model"))
    s = md.get("cone_edges", 6)
    if isinstance(s, bool) or not isinstance(s, int) or not 3 <= s <= MAX_CONE_EDGES:
        raise ScenarioError("model.cone_edges", f"must be an integer from 3 to {MAX_CONE_EDGES}, got {s!r}")
    phase = _number(md.get("cone_phase_deg", 0.0), "model.cone_phase_deg")
    sphere = md.get("sphere", "paper-76")
    if sphere != "paper-76":
        raise ScenarioError("model.sphere", f"must be 'paper-76', got {sphere!r}")
    scaling = md.get("scaling", "inertia")
    if scaling not in ("inertia", "identity"):
        raise ScenarioError("model.scaling", f"must be 'inertia' or 'identity', got {scaling!r}")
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
    from .contacts import env_contacts

    env_contacts(scenario, tol)  # a motion into the environment is bad input
    return scenario


def _finger_normal(body: Body, point: FloatArray, given: Any, key: str, tol: Tolerances) -> FloatArray:
    """Inward unit normal at a fingertip: the given one, or the face's."""
    d_min, d = closest_faces(body, point)
    if d_min > tol.on_surface * body.extent:
        raise ScenarioError(f"{key}.point", f"{d_min:.3g} m off the object's surface")
    if given is not None:
        return _unit(given, f"{key}.normal", tol)
    near = body.face_normals[d <= d_min + tol.on_face * body.extent]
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
