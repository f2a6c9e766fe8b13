"""Reading ``graspless-scenario/1`` files into a checked, frozen ``Scenario``.

Every violation of the contract (the scenario format, ``docs/guide/file-formats.md``)
raises ``ScenarioError`` naming the key and the reason.  Nothing is written.
The work is split by responsibility: ``solver.io.reading`` (size-limited
files, strict JSON), ``solver.io.fields`` (numbers, vectors, JSON data),
``solver.io.shapes`` (the object's body), ``solver.io.paths`` (where a mesh
file may be read from); this module assembles the sections.

Besides the contract, a scenario must stay within limits that keep the
numerics finite and a solve bounded (``solver.io.limits.ScenarioLimits``, each
documented there); each error names its limit:

- sizes: ``MAX_FILE_BYTES`` (a scenario or mesh file), ``MAX_FINGERS``,
  ``MAX_CONTACTS`` (explicit environment contacts, and floor contacts too),
  ``MAX_CONE_EDGES``, ``MAX_BLOCK_COLUMNS``, ``MAX_DEPTH`` (nesting of the
  JSON), ``MAX_VALUES`` (values in all), ``MAX_VERTICES`` / ``MAX_FACES``;
- magnitudes: ``MAX_COORDINATE`` (any length or coordinate, m),
  ``MIN_EXTENT`` (the object's size, m), ``MAX_GRAVITY``,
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
folder ``ASSETS_DIR`` (see ``solver.io.paths``): absolute paths, ``..``
escapes and symbolic links leading out are refused.

A scenario may have no fingers at all: its only combination is the empty one,
and the plan says whether the environment alone holds the object (``stable``
only if problem (5) has a positive z without fingers, as for a box at rest
among enough contacts; a box sliding on the floor with nothing pushing it has
no stable mode).
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.fields import brief, check_json_data, friction, mapping, number, point, unit, vector
from solver.io.known_keys import unknown_keys
from solver.io.limits import (
    MAX_BLOCK_COLUMNS,
    MAX_CONE_EDGES,
    MAX_CONTACTS,
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_FINGERS,
    MAX_FORCE,
    MAX_FORCE_RATIO,
    MAX_GRAVITY,
    MAX_MU,
    MAX_SPEED,
    MAX_VALUES,
    MIN_MU,
    ON_FACE,
    limit_text,
    limits,
)
from solver.io.paths import ASSETS_DIR, ASSETS_ENV, assets_dir
from solver.io.reading import parse_scenario_json, read_scenario_file
from solver.io.shapes import BODY_CACHE_SIZE, cached_body, load_mesh_bytes, shape_kind
from solver.io.value_count import check_values_outside_mesh
from solver.mechanics.geometry import Body, closest_faces, robust_norm
from solver.mechanics.rotation import about_axis
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

FORMAT = "graspless-scenario/1"
"""The ``format`` key of a scenario file."""

__all__ = [
    "ASSETS_DIR",
    "ASSETS_ENV",
    "BODY_CACHE_SIZE",
    "FORMAT",
    "MAX_BLOCK_COLUMNS",
    "MAX_CONE_EDGES",
    "MAX_CONTACTS",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_FINGERS",
    "MAX_FORCE",
    "MAX_FORCE_RATIO",
    "MAX_GRAVITY",
    "MAX_MU",
    "MAX_SPEED",
    "MAX_VALUES",
    "MIN_MU",
    "ON_FACE",
    "EnvContactSpec",
    "Finger",
    "ModelOptions",
    "Scenario",
    "assets_dir",
    "check_json_data",
    "load_mesh_bytes",
    "load_scenario",
    "load_varied",
    "parse_scenario_json",
    "read_scenario_file",
    "rotation_matrix",
]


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

    @property
    def unknown_keys(self) -> tuple[str, ...]:
        """Paths of the file's keys this version does not know, skipped but kept (``("pose.axis",)``)."""
        return unknown_keys(self.data)

    def to_dict(self) -> dict[str, Any]:
        """Return the scenario as read, defaults filled in (a fresh deep copy)."""
        return copy.deepcopy(dict(self.data))

    def with_finger(self, i: int, point: FloatArray, normal: FloatArray | None = None) -> Scenario:
        """Return a new scenario with finger ``i`` moved to ``point`` (normal from its face unless given)."""
        data = self.to_dict()
        finger = dict(data["fingers"][i])
        finger["point"] = [float(v) for v in point]
        if normal is None:
            finger.pop("normal", None)
        else:
            finger["normal"] = [float(v) for v in normal]
        data["fingers"][i] = finger
        return load_scenario(data, base_dir=self.base_dir)


def rotation_matrix(axis: FloatArray, angle_deg: float) -> FloatArray:
    """(3, 3) float: rotation by ``angle_deg`` about unit ``axis`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float) / float(np.max(np.abs(axis)))
    a = a / np.linalg.norm(a)
    return about_axis(a, math.radians(math.fmod(angle_deg, 360.0)))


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


def load_varied(
    raw: Mapping[str, Any], *, base_dir: str | os.PathLike[str] | None, tol: Tolerances = DEFAULT
) -> Scenario:
    """``load_scenario`` of a dict shaped exactly as one it read already, finite numbers changed (a sweep's sample).

    The caller vouches that ``raw`` has the same keys, lists and objects (of the same lengths) as a dict that
    ``load_scenario`` accepted, with finite numbers where that one had numbers: the walks over every value
    (JSON data, depth, the value counts), whose outcome depends only on that shape, are skipped; every
    section is read and checked as ``load_scenario`` does, so the ``Scenario`` is the one it returns.
    """
    return _build(raw, Path(base_dir) if base_dir is not None else None, tol, walked=True)


# --------------------------------------------------------------------- sections
# Each reads one section of ``data`` (a deep copy of the file), writes it back
# with its defaults filled in, and returns what the Scenario needs of it.


def _inertia(obj: Mapping[str, Any]) -> FloatArray | None:
    """Return the given ``object.inertia`` (3, 3) [kg m^2], checked symmetric; None when not given."""
    if "inertia" not in obj:
        return None
    rows = obj["inertia"]
    if not isinstance(rows, (list, tuple)) or len(rows) != 3:
        raise ScenarioError("object.inertia", "must be a 3x3 matrix")
    inertia = np.array([vector(r, f"object.inertia[{i}]") for i, r in enumerate(rows)])
    lim = limits()
    scale = float(np.max(np.abs(inertia)))
    if not np.allclose(inertia, inertia.T, rtol=lim.inertia_symmetry_rtol, atol=lim.inertia_symmetry_atol * scale):
        raise ScenarioError("object.inertia", "must be symmetric")
    return inertia


def _object(data: dict[str, Any], base: Path | None, tol: Tolerances) -> Body:
    if "object" not in data:
        raise ScenarioError("object", "is required")
    obj = dict(mapping(data["object"], "object"))
    if "shape" not in obj:
        raise ScenarioError("object.shape", "is required")
    shape = mapping(obj["shape"], "object.shape")
    mass = number(obj.get("mass", 1.0), "object.mass", lo=0.0, lo_open=True)
    obj["mass"] = mass
    body = cached_body(shape, base, mass, _inertia(obj), tol)
    eig = np.linalg.eigvalsh(body.inertia)
    if not eig[0] > limits().inertia_definiteness * max(eig[-1], 0.0) or not eig[-1] > 0:
        raise ScenarioError("object.inertia", f"must be positive definite (eigenvalues {eig.round(12).tolist()})")
    data["object"] = obj
    return body


def _pose(data: dict[str, Any]) -> FloatArray:
    """(3, 3) rotation of the object frame relative to the world."""
    pose = dict(mapping(data.get("pose", {}), "pose"))
    rot = dict(mapping(pose.get("rotation", {"axis": [0, 0, 1], "angle_deg": 0}), "pose.rotation"))
    axis = vector(rot.get("axis", [0, 0, 1]), "pose.rotation.axis")
    if not robust_norm(axis) > 0:
        raise ScenarioError("pose.rotation.axis", "must be a non-zero vector")
    angle = number(rot.get("angle_deg", 0.0), "pose.rotation.angle_deg")
    rot["axis"], rot["angle_deg"] = axis.tolist(), angle
    pose["rotation"] = rot
    data["pose"] = pose
    return rotation_matrix(axis, angle)


def _floor(
    floor_raw: Any, body: Body, rotation: FloatArray, tol: Tolerances
) -> tuple[dict[str, Any], list[EnvContactSpec]]:
    """Return the floor's contacts: the hull vertices lowest along the world's up, within ``tol.floor_height``."""
    floor = dict(mapping(floor_raw, "environment.floor"))
    if "mu" not in floor:
        raise ScenarioError("environment.floor.mu", "is required")
    mu = friction(floor["mu"], "environment.floor.mu")
    floor["mu"] = mu
    up = rotation.T @ np.array([0.0, 0.0, 1.0])
    heights = body.hull_vertices @ up
    on_floor = body.hull_vertices[heights <= heights.min() + tol.floor_height * body.extent]
    cap = limits().max_contacts
    if len(on_floor) > cap:
        raise ScenarioError(
            "environment.floor",
            f"the object rests on {len(on_floor)} hull vertices, more than {limit_text('MAX_CONTACTS', cap)}"
            " floor contacts",
        )
    return floor, [EnvContactSpec(p.copy(), up.copy(), mu) for p in on_floor]


def _contact_list(contacts: Any, tol: Tolerances) -> list[EnvContactSpec]:
    if not isinstance(contacts, (list, tuple)) or not contacts:
        raise ScenarioError("environment.contacts", "must be a non-empty list")
    cap = limits().max_contacts
    if len(contacts) > cap:
        raise ScenarioError(
            "environment.contacts", f"{len(contacts)} contacts, more than {limit_text('MAX_CONTACTS', cap)}"
        )
    env = []
    for i, c in enumerate(contacts):
        ck = f"environment.contacts[{i}]"
        c = mapping(c, ck)
        for req in ("point", "normal", "mu"):
            if req not in c:
                raise ScenarioError(f"{ck}.{req}", "is required")
        env.append(
            EnvContactSpec(
                point(c["point"], f"{ck}.point"), unit(c["normal"], f"{ck}.normal", tol), friction(c["mu"], f"{ck}.mu")
            )
        )
    return env


def _environment(data: dict[str, Any], body: Body, rotation: FloatArray, tol: Tolerances) -> list[EnvContactSpec]:
    envd = dict(mapping(data.get("environment", {}), "environment"))
    if ("floor" in envd) == ("contacts" in envd):
        raise ScenarioError("environment", "needs exactly one of floor or contacts")
    if "floor" in envd:
        envd["floor"], env = _floor(envd["floor"], body, rotation, tol)
    else:
        env = _contact_list(envd["contacts"], tol)
    data["environment"] = envd
    return env


def _motion(data: dict[str, Any], body: Body) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(linear [m/s], angular [rad/s], about [m]) of the desired motion, object frame."""
    motion = dict(mapping(data.get("motion", {}), "motion"))
    cap = limits().max_speed
    linear = vector(motion.get("linear", [0, 0, 0]), "motion.linear", hi=cap, hi_name="MAX_SPEED", unit="m/s")
    angular = vector(motion.get("angular", [0, 0, 0]), "motion.angular", hi=cap, hi_name="MAX_SPEED", unit="rad/s")
    about = point(motion["about"], "motion.about") if "about" in motion else body.com.copy()
    motion["linear"], motion["angular"], motion["about"] = linear.tolist(), angular.tolist(), about.tolist()
    data["motion"] = motion
    return linear, angular, about


def _loads(data: dict[str, Any], body: Body) -> tuple[float, FloatArray, float]:
    """(g [m/s^2], external wrench (6,) [N, N m], the largest known force [N]) within ``MAX_FORCE``."""
    lim = limits()
    mass = body.mass
    gravity = number(
        data.get("gravity", 9.8), "gravity", lo=0.0, hi=lim.max_gravity, hi_name="MAX_GRAVITY", unit="m/s^2"
    )
    data["gravity"] = gravity
    if not mass * gravity <= lim.max_force:
        raise ScenarioError(
            "object.mass",
            f"the weight M g = {mass * gravity:g} N is more than {limit_text('MAX_FORCE', lim.max_force, 'N')}",
        )
    wrench = vector(data.get("external_wrench", [0] * 6), "external_wrench", 6)
    for i in range(6):
        cap = lim.max_force if i < 3 else lim.max_force * body.extent
        if not abs(wrench[i]) <= cap:
            what = limit_text("MAX_FORCE", lim.max_force, "N")
            if i >= 3:
                what += f" times the object's size {body.extent:g} m"
            raise ScenarioError(f"external_wrench[{i}]", f"is {wrench[i]:g}, more than {what} in magnitude")
    data["external_wrench"] = wrench.tolist()
    known = max(mass * gravity, float(np.max(np.abs(wrench[:3]))), float(np.max(np.abs(wrench[3:]))) / body.extent)
    return gravity, wrench, known


def _finger(
    f_raw: Any, i: int, defaults: tuple[float, float], body: Body, known: float, tol: Tolerances
) -> tuple[Finger, dict[str, Any]]:
    """Finger ``i`` and its entry with defaults filled in; f_max within ``MAX_FORCE_RATIO`` of ``known``."""
    lim = limits()
    fk = f"fingers[{i}]"
    f = dict(mapping(f_raw, fk))
    if "point" not in f:
        raise ScenarioError(f"{fk}.point", "is required")
    p = point(f["point"], f"{fk}.point")
    mu = friction(f.get("mu", defaults[0]), f"{fk}.mu")
    fmax = number(
        f.get("f_max", defaults[1]),
        f"{fk}.f_max",
        lo=0.0,
        lo_open=True,
        hi=lim.max_force,
        hi_name="MAX_FORCE",
        unit="N",
    )
    if known > 0.0 and fmax > lim.max_force_ratio * known:
        raise ScenarioError(
            f"{fk}.f_max" if "f_max" in f else "finger_defaults.f_max",
            f"is {fmax:g} N, more than {limit_text('MAX_FORCE_RATIO', lim.max_force_ratio)} times the largest known "
            f"force {known:g} N (the weight M g or the external wrench)",
        )
    normal = _finger_normal(body, p, f.get("normal"), fk, tol)
    f["point"], f["mu"], f["f_max"] = p.tolist(), mu, fmax
    return Finger(p, normal, mu, fmax), f


def _fingers(data: dict[str, Any], body: Body, known: float, tol: Tolerances) -> list[Finger]:
    lim = limits()
    fd = dict(mapping(data.get("finger_defaults", {}), "finger_defaults"))
    mu_def = friction(fd.get("mu", 0.5), "finger_defaults.mu")
    fmax_def = number(
        fd.get("f_max", 10.0),
        "finger_defaults.f_max",
        lo=0.0,
        lo_open=True,
        hi=lim.max_force,
        hi_name="MAX_FORCE",
        unit="N",
    )
    fd["mu"], fd["f_max"] = mu_def, fmax_def
    data["finger_defaults"] = fd
    if "fingers" not in data:
        raise ScenarioError("fingers", "is required")
    fl = data["fingers"]
    if not isinstance(fl, (list, tuple)):
        raise ScenarioError("fingers", f"must be a list, got {type(fl).__name__}")
    if len(fl) > lim.max_fingers:
        raise ScenarioError("fingers", f"{len(fl)} fingers, more than {limit_text('MAX_FINGERS', lim.max_fingers)}")
    read = [_finger(f, i, (mu_def, fmax_def), body, known, tol) for i, f in enumerate(fl)]
    data["fingers"] = [entry for _, entry in read]
    return [finger for finger, _ in read]


def _model(data: dict[str, Any]) -> ModelOptions:
    md = dict(mapping(data.get("model", {}), "model"))
    cap = limits().max_cone_edges
    s = md.get("cone_edges", 6)
    if isinstance(s, bool) or not isinstance(s, int) or not 3 <= s <= cap:
        raise ScenarioError(
            "model.cone_edges",
            f"must be an integer from 3 to {cap} (the limit MAX_CONE_EDGES), got {brief(s)}",
        )
    phase = number(md.get("cone_phase_deg", 0.0), "model.cone_phase_deg")
    sphere = md.get("sphere", "paper-76")
    if sphere != "paper-76":
        raise ScenarioError("model.sphere", f"must be 'paper-76', got {brief(sphere)}")
    scaling = md.get("scaling", "inertia")
    if not isinstance(scaling, str) or scaling not in ("inertia", "identity"):
        raise ScenarioError("model.scaling", f"must be 'inertia' or 'identity', got {brief(scaling)}")
    md.update(cone_edges=s, cone_phase_deg=phase, sphere=sphere, scaling=scaling)
    data["model"] = md
    return ModelOptions(s, phase, sphere, scaling)


def _check_lp_size(scenario: Scenario, tol: Tolerances) -> None:
    """Refuse a motion into the environment, and an LP (5) wider than ``MAX_BLOCK_COLUMNS`` per sphere vertex."""
    from solver.mechanics.contacts import env_contacts

    contacts = env_contacts(scenario, tol)
    s, n = scenario.model.cone_edges, scenario.n
    columns = sum(c.edges.shape[1] for c in contacts) + n * s
    cap = limits().max_block_columns
    if columns > cap:
        raise ScenarioError(
            "model.cone_edges",
            f"{len(contacts)} environment contacts and {n} fingers with {s} cone edges give {columns} "
            f"force coefficients per sphere vertex, more than the limit MAX_BLOCK_COLUMNS = {cap}",
        )


def _build(raw: Mapping[str, Any], base: Path | None, tol: Tolerances, walked: bool = False) -> Scenario:
    """Read and check ``raw``; ``walked``: its shape passed the value walks already (``load_varied``)."""
    raw = mapping(raw, "file")
    obj = raw.get("object")
    if isinstance(obj, Mapping) and isinstance(obj.get("shape"), Mapping):
        shape_kind(obj["shape"])  # a key the shape does not use is refused before it is counted or copied
    if not walked:
        check_values_outside_mesh(raw)  # before the full walk, which would copy and check every value
        check_json_data(raw)
    fmt = raw.get("format")
    if fmt != FORMAT:
        raise ScenarioError("format", f"must be {FORMAT!r}, got {brief(fmt)}")
    data: dict[str, Any] = copy.deepcopy(dict(raw))
    name = data.get("name", "")
    if not isinstance(name, str):
        raise ScenarioError("name", "must be a string")
    body = _object(data, base, tol)
    rotation = _pose(data)
    env = _environment(data, body, rotation, tol)
    linear, angular, about = _motion(data, body)
    gravity, wrench, known = _loads(data, body)
    fingers = _fingers(data, body, known, tol)
    model = _model(data)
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
        model=model,
        data=data,
        base_dir=base,
    )
    _check_lp_size(scenario, tol)
    return scenario


def _finger_normal(body: Body, p: FloatArray, given: Any, key: str, tol: Tolerances) -> FloatArray:
    """Inward unit normal at a fingertip: the given one, or the face's.

    A point on an edge or a vertex (several faces within ``ON_FACE`` of it)
    must give its normal; a given normal must point into the object at one of
    the faces the point lies on.
    """
    lim = limits()
    d_min, d = closest_faces(body, p)
    if d_min > tol.on_surface * body.extent:
        raise ScenarioError(f"{key}.point", f"{d_min:.3g} m off the object's surface")
    near = body.face_normals[d <= d_min + min(tol.on_face, lim.on_face) * body.extent]
    if given is not None:
        n = unit(given, f"{key}.normal", tol)
        inward = float(np.max(-(near @ n)))
        if not inward > lim.inward_normal:
            raise ScenarioError(
                f"{key}.normal",
                f"must point into the object (its component along the face's inward normal is {inward:.3g})",
            )
        return n
    distinct = [near[0]]
    for nrm in near[1:]:
        if all(float(nrm @ u) < 1.0 - lim.distinct_normals for u in distinct):
            distinct.append(nrm)
    if len(distinct) > 1:
        raise ScenarioError(
            f"{key}.normal",
            f"the point lies on an edge or vertex ({len(distinct)} faces meet there); give the normal",
        )
    return -distinct[0]
