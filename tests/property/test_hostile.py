"""Hostile scenarios: whatever comes in ends in ``ScenarioError`` naming the key, or in a valid plan.

Hypothesis feeds a few thousand malformed scenarios (in all) to
``solver.load_scenario`` and, when one loads, to ``solver.plan``: wrong types
everywhere, missing keys, NaN and infinities as Python floats, huge integers,
extreme numbers (1e300, 1e-300, 0, subnormals), Python objects that are not
JSON, degenerate / open / inside-out / self-intersecting meshes, zero-area
faces, fingers off the surface, on edges and vertices, with odd normals,
absurd mu and f_max, near-singular inertia, and garbage bytes to
``parse_scenario_json``.  Each must end in

- ``ScenarioError`` whose ``key`` is a plausible path (``fingers[3].point``,
  ``object.shape``, ``file``) related to what was broken, or
- a plan whose ``to_json()`` is strict JSON,

and never in another exception.  The size limits are tested one by one at
the end: each error names its limit.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import solver
from solver import ScenarioError
from solver.io import limits
from solver.io import scenario as scn
from solver.io.scenario import parse_scenario_json
from solver.mechanics import geometry as geo
from tests.helpers import LONG_TESTS, SCENARIOS, asset, box_scenario

#: A fast profile: cheap inputs, a few hundred examples per test (about 2000 in all), the same ones on
#: every run (derandomized: a red CI comes from a change, not from the draw).  A long random hunt:
#: GRASPLESS_LONG_TESTS=1 (3000 per test), or GRASPLESS_HOSTILE_EXAMPLES=5000 pytest tests/property/test_hostile.py
_HUNT = os.environ.get("GRASPLESS_HOSTILE_EXAMPLES") or ("3000" if LONG_TESTS else None)
FAST = settings(
    max_examples=int(_HUNT or "300"),
    deadline=None,
    derandomize=_HUNT is None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
)

#: ``file``, or dotted names with list indices: ``fingers[3].point[1]``, ``object.shape.faces[7]``.
KEY = re.compile(r"file|[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*)*")

PRESETS = ["ex1-pinch", "ex1-push", "ex1-drag", "ex2-pinch", "ex2-top-side", "ex3-pinch-x", "ex3-pinch-y", "mesh-wedge"]
BASES = {name: asset(name) for name in PRESETS}


def _strict_json(text: str) -> Any:
    def bad(name: str) -> None:
        raise AssertionError(f"plan JSON holds {name}")

    return json.loads(text, parse_constant=bad)


def outcome(data: Any, *, base_dir: Path | None = SCENARIOS, plan: bool = True) -> ScenarioError | solver.Plan | None:
    """Load (and plan) ``data``: a checked ``ScenarioError``, a checked plan, or None (loaded, not planned)."""
    try:
        sc = solver.load_scenario(data, base_dir=base_dir)
        if not plan:
            return None
        p = solver.plan(sc)
    except ScenarioError as exc:
        assert KEY.fullmatch(exc.key), f"implausible key {exc.key!r} ({exc})"
        assert exc.reason, exc.key
        assert str(exc) == f"{exc.key}: {exc.reason}"
        assert len(str(exc)) < 2000, str(exc)[:300]
        return exc
    d = _strict_json(p.to_json())
    assert d["format"] == "graspless-plan/1"
    assert d["status"] in ("stable", "no-stable-mode", "time-limit")
    assert len(d["best"]["modes"]) == sc.n
    if d["status"] == "stable":  # z > 0, or problem (5) unbounded (z = inf, written as null and flagged)
        assert (d["best"]["stability"] or 0) > 0 or d["best"].get("stability_unbounded") is True, d["best"]
    return p


# ------------------------------------------------------------------ values


NAMES = st.from_regex(r"[a-z_]{1,8}", fullmatch=True)
EXTREME = st.sampled_from(
    [
        0,
        -0.0,
        1,
        -1,
        1e300,
        -1e300,
        1e-300,
        -1e-300,
        5e-324,
        1.7976931348623157e308,
        1e20,
        1e12,
        1e6,
        1e-12,
        math.nan,
        math.inf,
        -math.inf,
        10**400,
        -(10**400),
        2**63,
        0.5,
        3,
        128,
        129,
        2,
        12,
        13,
    ]
)
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(),
    EXTREME,
    st.text(max_size=6),
    st.sampled_from(["", "0.5", "nan", "box", "paper-76", "inertia", "../x.stl"]),
)
JSONISH = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(NAMES, inner, max_size=3),
    max_leaves=8,
)
#: Python values that are not JSON at all.
NOT_JSON = st.sampled_from(
    [
        {1, 2},
        b"bytes",
        object(),
        np.array([0.0, 1.0, 0.0]),
        np.int64(6),
        (1 + 2j),
        {1: "int key"},
        frozenset(),
        {("tuple", "key"): 1},
        range(3),
    ]
)
GARBAGE = st.one_of(JSONISH, NOT_JSON, st.lists(EXTREME, min_size=1, max_size=7))


def paths(d: Any, prefix: str = "") -> list[tuple[str, tuple[Any, ...]]]:
    """Every (key string, access path) in a JSON value, containers and leaves alike."""
    out: list[tuple[str, tuple[Any, ...]]] = []

    def walk(v: Any, k: str, p: tuple[Any, ...]) -> None:
        if p:
            out.append((k, p))
        if isinstance(v, dict):
            for name, item in v.items():
                walk(item, f"{k}.{name}" if k else name, (*p, name))
        elif isinstance(v, list):
            for i, item in enumerate(v):
                walk(item, f"{k}[{i}]", (*p, i))

    walk(d, prefix, ())
    return out


def _segments(key: str) -> list[str]:
    return re.findall(r"[^.\[\]]+|\[\d+\]", key)


def _prefix(a: str, b: str) -> bool:
    sa, sb = _segments(a), _segments(b)
    return sb[: len(sa)] == sa


#: f_max is compared with the weight and the external wrench (MAX_FORCE_RATIO).
_F_MAX = r"finger_defaults\.f_max|fingers\[\d+\]\.f_max"
#: Errors that a change in a section may cause elsewhere (a new shape moves the surface away from the fingers).
CONSEQUENCES = {
    "object": re.compile(
        r"object(\..*)?|fingers\[\d+\]\.(point|normal)|motion|environment\.floor|external_wrench\[\d\]|" + _F_MAX
    ),
    "pose": re.compile(r"motion|environment\.floor"),
    "environment": re.compile(r"motion|environment(\..*)?"),
    "motion": re.compile(r"motion"),
    "gravity": re.compile(r"object\.mass|" + _F_MAX),
    "external_wrench": re.compile(_F_MAX),
    "fingers": re.compile(r"fingers(\[\d+\].*)?"),
    "finger_defaults": re.compile(r"fingers\[\d+\]\.(mu|f_max)"),
}


def related(err: str, changed: list[str]) -> bool:
    """The error names a changed key, a key inside it or around it, or a known consequence of it."""
    for key in changed:
        if _prefix(key, err) or _prefix(err, key):
            return True
        pattern = CONSEQUENCES.get(_segments(key)[0])
        if pattern is not None and pattern.fullmatch(err):
            return True
    return False


def _set(d: Any, path: tuple[Any, ...], value: Any) -> None:
    for p in path[:-1]:
        d = d[p]
    d[path[-1]] = value


def _delete(d: Any, path: tuple[Any, ...]) -> None:
    for p in path[:-1]:
        d = d[p]
    del d[path[-1]]


def check(data: Any, changed: list[str], **kw: Any) -> ScenarioError | solver.Plan | None:
    res = outcome(data, **kw)
    if isinstance(res, ScenarioError):
        assert related(res.key, changed), f"{res} does not name any of {changed}"
    return res


# ------------------------------------------------------------------ mutations of good scenarios


@FAST
@given(st.sampled_from(PRESETS), st.data())
def test_garbage_anywhere(name: str, data: st.DataObject) -> None:
    """One key of a paper scenario replaced by garbage, deleted, or a new key added."""
    d = copy.deepcopy(BASES[name])
    key, path = data.draw(st.sampled_from(paths(d)), label="path")
    op = data.draw(st.sampled_from(["replace", "replace", "delete", "add"]), label="op")
    if op == "replace":
        _set(d, path, data.draw(GARBAGE, label="value"))
    elif op == "delete":
        _delete(d, path)
    else:
        parent, pkey = path[:-1], key.rsplit(".", 1)[0] if "." in key else ""
        target = d
        for p in parent:
            target = target[p]
        if not isinstance(target, dict):
            target, pkey = d, ""
        new = data.draw(NAMES, label="new key")
        target[new] = data.draw(GARBAGE, label="value")
        key = f"{pkey}.{new}" if pkey else new
    check(d, [key])


def numeric_paths(d: Any) -> list[tuple[str, tuple[Any, ...]]]:
    return [(k, p) for k, p in paths(d) if _get(d, p).__class__ in (int, float)]


def _get(d: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        d = d[p]
    return d


@FAST
@given(st.sampled_from(PRESETS), st.data())
def test_extreme_numbers(name: str, data: st.DataObject) -> None:
    """One to four numbers of a paper scenario replaced by extremes (and strings, None, bools)."""
    d = copy.deepcopy(BASES[name])
    spots = numeric_paths(d)
    chosen = data.draw(st.lists(st.sampled_from(spots), min_size=1, max_size=4, unique_by=lambda kp: kp[0]))
    value: st.SearchStrategy[Any] = st.one_of(
        EXTREME, EXTREME, st.floats(), st.sampled_from(["1", None, True, False, [1.0], {}])
    )
    for _, p in chosen:
        _set(d, p, data.draw(value, label="value"))
    check(d, [k for k, _ in chosen])


MU = st.sampled_from(
    [
        0,
        0.0,
        1e-300,
        5e-324,
        1e-9,
        1e-6,
        1e-4,
        0.2,
        1.0,
        10.0,
        100.0,
        100.00000000000003,
        1e3,
        1e6,
        1e300,
        -0.1,
        math.nan,
        math.inf,
        "0.5",
        None,
        True,
    ]
)
FMAX = st.sampled_from(
    [0, 1e-300, 1e-12, 1e-3, 10.0, 1e6, 1e12, 1.0000001e12, 1e300, -1.0, math.nan, math.inf, "10", None, False]
)


@FAST
@given(st.sampled_from(PRESETS), MU, MU, MU, FMAX, FMAX, st.booleans())
def test_absurd_friction_and_force_limits(
    name: str, mu_floor: Any, mu_def: Any, mu_0: Any, fmax_def: Any, fmax_1: Any, per_finger: bool
) -> None:
    d = copy.deepcopy(BASES[name])
    d["environment"]["floor"]["mu"] = mu_floor
    d["finger_defaults"] = {"mu": mu_def, "f_max": fmax_def}
    changed = ["environment.floor.mu", "finger_defaults.mu", "finger_defaults.f_max"]
    if per_finger:
        d["fingers"][0]["mu"] = mu_0
        d["fingers"][1]["f_max"] = fmax_1
        changed += ["fingers[0].mu", "fingers[1].f_max"]
    check(d, changed)


# ------------------------------------------------------------------ meshes


def _closed_mesh(kind: str, points: list[list[float]]) -> trimesh.Trimesh:
    if kind == "box":
        return trimesh.creation.box(extents=[2.0, 1.0, 0.5])
    if kind == "tetra":
        return trimesh.Trimesh(
            [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
        )
    if kind == "wedge":
        mesh = trimesh.load(SCENARIOS.parent / "meshes" / "wedge.stl", force="mesh")
        assert isinstance(mesh, trimesh.Trimesh)
        return mesh
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=1)
    return trimesh.convex.convex_hull(np.asarray(points, dtype=float))


CORRUPTIONS = [
    "none",
    "drop-face",
    "flip-face",
    "duplicate-face",
    "zero-area-face",
    "collapse-vertex",
    "inside-out",
    "self-intersect",
    "two-overlapping",
    "nested-inverted",
    "tiny",
    "huge",
    "far",
    "flat",
    "bad-index",
    "repeated-index",
    "nan-vertex",
    "open-sheet",
    "non-manifold",
]


def corrupt(mesh: trimesh.Trimesh, how: str, k: int) -> tuple[list[Any], list[Any]]:
    V = np.asarray(mesh.vertices, dtype=float).copy()
    F = np.asarray(mesh.faces, dtype=np.int64).copy()
    k_f, k_v = k % len(F), k % len(V)
    c = V.mean(axis=0)
    if how == "drop-face":
        F = np.delete(F, k_f, axis=0)
    elif how == "flip-face":
        F[k_f] = F[k_f][::-1]
    elif how == "duplicate-face":
        F = np.vstack([F, F[k_f]])
    elif how == "zero-area-face":
        F = np.vstack([F, [F[k_f][0], F[k_f][0], F[k_f][1]]])
    elif how == "collapse-vertex":
        a, b = F[k_f][0], F[k_f][1]
        V[a] = V[b]
    elif how == "inside-out":
        F = F[:, ::-1]
    elif how == "self-intersect":
        V[k_v] = c - 2.5 * (V[k_v] - c)
    elif how == "two-overlapping":
        F = np.vstack([F, F + len(V)])
        V = np.vstack([V, V + 0.3 * (V.max(axis=0) - V.min(axis=0))])
    elif how == "nested-inverted":
        F = np.vstack([F, F[:, ::-1] + len(V)])
        V = np.vstack([V, c + 0.5 * (V - c)])
    elif how == "tiny":
        V = V * 1e-7
    elif how == "huge":
        V = V * 1e7
    elif how == "far":
        V = V + 5e5
    elif how == "flat":
        V[:, 2] = 0.0
    elif how == "bad-index":
        F[k_f, 0] = len(V) + k
    elif how == "repeated-index":
        F[k_f] = [F[k_f][0]] * 3
    elif how == "nan-vertex":
        return [[math.nan, 0.0, 0.0], *V[1:].tolist()], F.tolist()
    elif how == "open-sheet":
        F = F[: max(1, len(F) // 2)]
    elif how == "non-manifold":
        F = np.vstack([F, F + len(V)])
        V = np.vstack([V, V + (V[F[0][0]] - V[F[0][0]])])  # a coincident copy: every edge shared by four faces
    return V.tolist(), F.tolist()


FINGER_SPOTS = ["centroid", "edge-mid", "vertex", "off", "inside", "near-edge"]


def finger_point(V: np.ndarray, F: np.ndarray, where: str, k: int) -> list[float]:
    if len(F) == 0 or len(V) == 0:
        return [0.0, 0.0, 0.0]
    f = F[k % len(F)]
    if np.any(f >= len(V)) or np.any(f < 0):
        return V[0].tolist()
    tri = V[f]
    if where == "centroid":
        p = tri.mean(axis=0)
    elif where == "edge-mid":
        p = 0.5 * (tri[0] + tri[1])
    elif where == "vertex":
        p = tri[0]
    elif where == "off":
        p = tri.mean(axis=0) + 0.1 * (np.ptp(V, axis=0).max() + 1.0)
    elif where == "inside":
        p = V.mean(axis=0)
    else:
        p = 0.5 * (tri[0] + tri[1]) + 1e-6 * (tri[2] - 0.5 * (tri[0] + tri[1]))
    return [float(x) for x in p]


@FAST
@given(
    st.sampled_from(["box", "tetra", "wedge", "sphere", "hull"]),
    st.lists(st.lists(st.floats(-1, 1), min_size=3, max_size=3), min_size=4, max_size=9),
    st.sampled_from(CORRUPTIONS),
    st.integers(0, 1000),
    st.lists(st.tuples(st.sampled_from(FINGER_SPOTS), st.integers(0, 1000), st.booleans()), max_size=3),
    st.sampled_from([[-1, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 1]]),
)
@example(  # found by hypothesis: coincident fingertips with different normals; HiGHS ends in "unknown"
    # on problem (5) whatever its options, and a Farkas certificate shows there is no equilibrium
    kind="wedge",
    points=[[0.0, 0.0, 0.0]] * 4,
    how="zero-area-face",
    k=0,
    fingers=[("edge-mid", 1, True), ("near-edge", 205, False), ("near-edge", 205, True)],
    linear=[-1, 0, 0],
)
def test_hostile_meshes(
    kind: str, points: list[list[float]], how: str, k: int, fingers: list[tuple[str, int, bool]], linear: list[float]
) -> None:
    """Vertex/face meshes: degenerate, open, inside-out, self-intersecting, with fingers anywhere on them."""
    try:
        mesh = _closed_mesh(kind, points)
    except Exception:  # qhull on coplanar random points: not a mesh to test
        assume(False)
        raise
    assume(len(mesh.faces) >= 4)
    V, F = corrupt(mesh, how, k)
    Va, Fa = np.asarray(V, dtype=float), np.asarray(F, dtype=np.int64)
    fl: list[dict[str, Any]] = []
    for where, j, give_normal in fingers:
        f: dict[str, Any] = {"point": finger_point(Va, Fa, where, j)}
        if give_normal:
            f["normal"] = [0.0, 0.0, -1.0]
        fl.append(f)
    d = {
        "format": "graspless-scenario/1",
        "object": {"shape": {"vertices": V, "faces": F}, "mass": 1.0},
        "environment": {"floor": {"mu": 0.3}},
        "motion": {"linear": linear},
        "fingers": fl,
    }
    check(d, ["object.shape", "fingers", "motion"])


def test_coincident_fingertips_on_a_vertex() -> None:
    """Found by hypothesis (a long hunt): a closed five-vertex mesh (the wedge with one vertex collapsed),
    three fingertips with the same given normal, two of them at one point 2e-6 m from the third, which
    sits on a vertex.  Valid input; HiGHS's dual simplex and interior point end in "unknown" on its
    problem (5); the last fallbacks of solver/highs.py (primal simplex, interior point without
    crossover) settle it: a plan, no stable mode."""
    V = [[1.0, -1.0, 0.0], [-1.0, -1.0, 1.0], [-1.0, -1.0, 0.0], [-1.0, -1.0, 1.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]]
    F = [[0, 1, 2], [3, 4, 5], [4, 0, 2], [5, 4, 2], [3, 5, 2], [1, 3, 2], [3, 1, 0], [4, 3, 0]]
    down = [0.0, 0.0, -1.0]
    d: dict[str, Any] = {
        "format": "graspless-scenario/1",
        "object": {"shape": {"vertices": V, "faces": F}, "mass": 1.0},
        "environment": {"floor": {"mu": 0.3}},
        "motion": {"linear": [0, 1, 0]},
        "fingers": [
            {"point": [-1.0, -1.0, 1.0], "normal": down},
            {"point": [-0.999998, -1.0, 0.999999], "normal": down},
            {"point": [-0.999998, -1.0, 0.999999], "normal": down},
        ],
    }
    for pair in ([0, 1], [1, 2], [0, 2]):
        e = copy.deepcopy(d)
        e["fingers"] = [d["fingers"][i] for i in pair]
        assert isinstance(outcome(e), solver.Plan)
    p = outcome(d)
    assert isinstance(p, solver.Plan) and p.status is solver.PlanStatus.NO_STABLE_MODE


def test_self_intersecting_mesh_is_refused_for_its_zero_volume() -> None:
    """A bow-tie: a box with its top face mirrored through itself.  Self-intersection is not detected
    as such, but the two halves' signed volumes cancel: the mesh is refused as of zero volume."""
    box = trimesh.creation.box(extents=[2.0, 2.0, 1.0])
    V = np.asarray(box.vertices).copy()
    top = V[:, 2] > 0
    V[top, :2] = V[top, :2] @ np.array([[-1.0, 0.0], [0.0, 1.0]])  # mirror the top in x: the sides cross
    d = box_scenario([2, 2, 1], [[0, 1, 0], [0, -1, 0]])
    d["object"]["shape"] = {"vertices": V.tolist(), "faces": np.asarray(box.faces).tolist()}
    err = outcome(d)
    assert isinstance(err, ScenarioError)
    assert err.key == "object.shape" and err.reason.startswith("zero-volume mesh"), str(err)


# ------------------------------------------------------------------ fingers


@FAST
@given(
    st.sampled_from(["ex1-pinch", "ex3-pinch-y", "mesh-wedge"]),
    st.integers(0, 15),
    st.data(),
)
def test_hostile_fingers(name: str, n: int, data: st.DataObject) -> None:
    """0 to 15 fingers: on faces, edges, vertices, off the surface, inside, with odd normals."""
    d = copy.deepcopy(BASES[name])
    sc = solver.load_scenario(d, base_dir=SCENARIOS)
    V, F = sc.body.vertices, sc.body.faces
    point = st.one_of(
        st.tuples(st.sampled_from(FINGER_SPOTS), st.integers(0, 100)).map(lambda t: finger_point(V, F, *t)),
        st.lists(EXTREME, min_size=3, max_size=3),
        GARBAGE,
    )
    normal = st.one_of(
        st.none(),
        st.just("face"),
        st.sampled_from([[0, 0, 0], [0, 0, 1e-300], [0, 0, 2], [0, 0, 1], [0, 0, -1], [1, 0, 0], [math.nan, 0, 1]]),
        GARBAGE,
    )
    fingers = []
    for _ in range(n):
        f: dict[str, Any] = {"point": data.draw(point, label="point")}
        nrm = data.draw(normal, label="normal")
        if isinstance(nrm, str) and nrm == "face":  # the inward normal of the closest face, given
            p = _as_point(f["point"])
            if p is not None:
                _, dist = geo.closest_faces(sc.body, p)
                nrm = (-sc.body.face_normals[int(np.argmin(dist))]).tolist()
            else:
                nrm = None
        if nrm is not None:
            f["normal"] = nrm
        if data.draw(st.booleans(), label="extras"):
            f["mu"] = data.draw(MU, label="mu")
            f["f_max"] = data.draw(FMAX, label="f_max")
        fingers.append(f)
    d["fingers"] = fingers
    res = check(d, ["fingers"], plan=n <= 4)
    if n > scn.MAX_FINGERS:  # refused: for their number, or for a value that is not JSON data (checked first)
        assert isinstance(res, ScenarioError) and res.key.startswith("fingers"), res
        assert res.key != "fingers" or "MAX_FINGERS" in res.reason


def _as_point(v: Any) -> np.ndarray | None:
    try:
        p = np.asarray(v, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return None
    return p if p.shape == (3,) and bool(np.all(np.isfinite(p))) and float(np.max(np.abs(p))) < 1e6 else None


# ------------------------------------------------------------------ inertia


@FAST
@given(
    st.sampled_from(["ex1-pinch", "ex2-pinch", "ex3-pinch-x"]),
    st.sampled_from(["diag", "near-singular", "random", "asymmetric", "negative", "scaled", "garbage"]),
    st.floats(-12, 12),
    st.lists(st.floats(-1, 1), min_size=9, max_size=9),
    st.sampled_from([1.0, 1e-300, 1e-9, 1e6, 1e11, 1e12, 5e-324]),
    st.data(),
)
def test_hostile_inertia(
    name: str, kind: str, log_eps: float, r: list[float], mass: float, data: st.DataObject
) -> None:
    """Given inertia tensors: near-singular, indefinite, asymmetric, tiny and huge, with extreme masses."""
    d = copy.deepcopy(BASES[name])
    eps = 10.0**log_eps
    A = np.asarray(r).reshape(3, 3)
    if kind == "diag":
        J: Any = np.diag([1.0, 1.0, eps]).tolist()
    elif kind == "near-singular":
        u = A[0] / (np.linalg.norm(A[0]) or 1.0)
        J = (np.eye(3) - (1.0 - eps) * np.outer(u, u)).tolist()
    elif kind == "random":
        J = (A @ A.T + eps * np.eye(3)).tolist()
    elif kind == "asymmetric":
        J = (np.eye(3) + eps * A).tolist()
    elif kind == "negative":
        J = np.diag([1.0, -eps, 1.0]).tolist()
    elif kind == "scaled":
        J = (eps * np.eye(3)).tolist()
    else:
        J = data.draw(GARBAGE, label="inertia")
    d["object"]["inertia"] = J
    d["object"]["mass"] = mass
    check(d, ["object.inertia", "object.mass"])


# ------------------------------------------------------------------ bytes


@FAST
@given(
    st.one_of(
        st.binary(max_size=64),
        JSONISH.map(lambda v: json.dumps(v, allow_nan=True).encode() if _dumpable(v) else b"{"),
        st.sampled_from(PRESETS)
        .flatmap(lambda n: st.tuples(st.just(n), st.integers(0, 2000), st.binary(max_size=3)))
        .map(lambda t: _splice((SCENARIOS / f"{t[0]}.json").read_bytes(), t[1], t[2])),
        st.sampled_from(
            [
                b"NaN",
                b'{"a": Infinity}',
                b'{"gravity": -Infinity}',
                b'{"a": 1e999}',
                b"[" * 5000,
                b'{"a": ' + b"9" * 5000 + b"}",
                b"\xef\xbb\xbf{}",
                b"\xff\xfe{\x00}\x00",
                b"\x00" * 10,
                '{"name": "\ud800"}'.encode("utf-8", "surrogatepass"),
                b'{"format": "graspless-scenario/1"}',
            ]
        ),
    )
)
def test_garbage_bytes(content: bytes) -> None:
    """Bytes to ``parse_scenario_json``: key ``file`` for anything that is not a JSON object; what parses goes on."""
    try:
        data = parse_scenario_json(content)
    except ScenarioError as exc:
        assert exc.key == "file", str(exc)
        return
    assert isinstance(data, dict)
    outcome(data)


def _dumpable(v: Any) -> bool:
    try:
        json.dumps(v)
    except (TypeError, ValueError):
        return False
    return True


def _splice(content: bytes, at: int, junk: bytes) -> bytes:
    at %= len(content)
    return content[:at] + junk + content[at + len(junk) // 2 + 1 :]


def test_parse_refuses_non_text() -> None:
    for thing in (None, 12, ["{}"], memoryview(b"{}")):
        with pytest.raises(ScenarioError) as info:
            parse_scenario_json(thing)  # type: ignore[arg-type]
        assert info.value.key == "file"


# ------------------------------------------------------------------ specific cases found or asked for


def pinch() -> dict[str, Any]:
    return copy.deepcopy(BASES["ex1-pinch"])


@pytest.mark.parametrize(
    "where,value,key",
    [
        (("extra",), math.nan, "extra"),
        (("fingers", 0, "note"), math.inf, "fingers[0].note"),
        (("model", "notes"), [1, {"x": -math.inf}], "model.notes[1].x"),
        (("extra",), {1, 2}, "extra"),
        (("extra",), {3: "int key"}, "extra"),
        (("object", "mass"), 10**400, "object.mass"),
        (("fingers", 1, "point"), [0, -(10**400), 0], "fingers[1].point[1]"),
        (("fingers", 1, "point"), np.array([0.0, -1.0, 0.0]), "fingers[1].point"),
        (("model", "cone_edges"), np.int64(6), "model.cone_edges"),
    ],
)
def test_values_a_plan_could_not_carry(where: tuple[Any, ...], value: Any, key: str) -> None:
    """Found: unknown keys were copied into the plan unchecked, so ``to_json`` failed on NaN or a set;
    a huge integer raised OverflowError."""
    d = pinch()
    _set(d, where, value)
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key == key, res


def test_self_containing_and_deep_scenarios() -> None:
    d = pinch()
    d["extra"] = d
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key == "extra" and "itself" in res.reason
    deep: list[Any] = []
    node = deep
    for _ in range(scn.MAX_DEPTH + 5):
        node.append([])
        node = node[0]
    d = pinch()
    d["extra"] = deep
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key.startswith("extra[0]") and "MAX_DEPTH" in res.reason


@pytest.mark.parametrize(
    "where,value,key,words",
    [
        (("object", "mass"), 1e300, "object.mass", "MAX_FORCE"),
        (("gravity",), 1e300, "gravity", "MAX_GRAVITY"),
        (("external_wrench",), [1e300, 0, 0, 0, 0, 0], "external_wrench[0]", "MAX_FORCE"),
        (("external_wrench",), [0, 0, 0, 0, 0, 1e300], "external_wrench[5]", "MAX_FORCE"),
        (("object", "shape", "box"), [1e300, 2, 1], "object.shape.box[0]", "MAX_COORDINATE"),
        (("object", "shape", "box"), [1e-300, 2, 1], "object.shape", "zero-volume"),
        (("object", "shape", "box"), [1e-7, 1e-7, 1e-7], "object.shape", "MIN_EXTENT"),
        (("finger_defaults", "f_max"), 1e300, "finger_defaults.f_max", "MAX_FORCE"),
        (("finger_defaults", "mu"), 1e300, "finger_defaults.mu", "MAX_MU"),
        (("fingers", 0, "mu"), 1e3, "fingers[0].mu", "MAX_MU"),
        (("environment", "floor", "mu"), 1e300, "environment.floor.mu", "MAX_MU"),
        (("environment", "floor", "mu"), 1e-6, "environment.floor.mu", "MIN_MU"),
        (("finger_defaults", "mu"), 1e-300, "finger_defaults.mu", "MIN_MU"),
        (("fingers", 1, "mu"), 5e-324, "fingers[1].mu", "MIN_MU"),
        (("motion", "linear"), [-1e300, 0, 0], "motion.linear[0]", "MAX_SPEED"),
        (("motion", "angular"), [0, 1e300, 0], "motion.angular[1]", "MAX_SPEED"),
        (("motion", "about"), [1e300, 0, 0], "motion.about[0]", "MAX_COORDINATE"),
        (("fingers", 0, "normal"), [0, 1, 0], "fingers[0].normal", "into the object"),
        (("object", "mass"), 1e-300, "finger_defaults.f_max", "MAX_FORCE_RATIO"),
        (("object", "inertia"), [[1, 1, 0], [0, 1, 0], [0, 0, 1]], "object.inertia", "symmetric"),
    ],
)
def test_absurd_magnitudes_are_refused(where: tuple[Any, ...], value: Any, key: str, words: str) -> None:
    """Found: these overflowed (OverflowError in trimesh), made HiGHS reject its LP (SolverError), or
    were taken silently (an asymmetric inertia, a normal pointing out of the object)."""
    d = pinch()
    _set(d, where, value)
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key == key and words in res.reason, res


@pytest.mark.parametrize(
    "where,value",
    [
        (("finger_defaults", "mu"), 1e-4),
        (("finger_defaults", "mu"), 100),
        (("environment", "floor", "mu"), 0.0),
        (("environment", "floor", "mu"), 100.0),
        (("finger_defaults", "f_max"), 1e-300),
        (("finger_defaults", "f_max"), 1e12),
        (("object", "mass"), 1e-9),
        (("gravity",), 0.0),
        (("motion", "linear"), [-1e-300, 0, 0]),
        (("model", "cone_phase_deg"), 1e300),
        (("pose", "rotation"), {"axis": [1e-300, 0, 0], "angle_deg": 1e300}),
        (("pose", "rotation"), {"axis": [0, 1e300, 0], "angle_deg": 0}),
    ],
)
def test_extreme_but_allowed_values_give_a_plan(where: tuple[Any, ...], value: Any) -> None:
    d = pinch()
    _set(d, where, value)
    res = outcome(d)
    assert isinstance(res, solver.Plan), res


def test_tiny_friction_is_refused_and_min_mu_plans() -> None:
    """Found by hypothesis: on the tumbling example a floor mu of 1e-6 (cone edges 1e-6 apart) with
    f_max = 1e6 N against a 1 g object made HiGHS end in "unknown" (SolverError).  Below MIN_MU is now
    refused; at MIN_MU the same extreme forces plan."""
    d = copy.deepcopy(BASES["ex2-top-side"])
    d["environment"]["floor"]["mu"] = 1e-6
    d["finger_defaults"] = {"mu": 0.5, "f_max": 1e6}
    d["object"]["mass"] = 1e-3
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key == "environment.floor.mu" and "MIN_MU" in res.reason
    for mu_floor, mu_fingers in ((scn.MIN_MU, 0.0), (scn.MIN_MU, scn.MIN_MU), (0.0, 0.5)):
        d["environment"]["floor"]["mu"] = mu_floor
        d["finger_defaults"]["mu"] = mu_fingers
        for f_max, mass in ((1e6, 1e-3), (1e9, 1e-3), (1e-6, 1e-6)):
            d["finger_defaults"]["f_max"] = f_max
            d["object"]["mass"] = mass
            assert isinstance(outcome(d), solver.Plan), (mu_floor, mu_fingers, f_max, mass)


@pytest.mark.parametrize(
    "name,mu_floor,mu_fingers,f_max",
    [
        ("ex2-pinch", 1e6, 1.0, 1e-300),  # problem (8): HiGHS "unknown"
        ("ex3-pinch-x", 1e4, 100.0, 1e12),  # problem (5): HiGHS "not set"
        ("ex3-pinch-x", 1e3, 1e3, 1e12),  # problem (5) "unbounded": z = inf from nearly flat cones
    ],
)
def test_wide_friction_cones_are_refused(name: str, mu_floor: float, mu_fingers: float, f_max: float) -> None:
    """Found by hypothesis and a sweep: friction coefficients of 1e3 .. 1e6 made the LPs ill-posed.
    Above MAX_MU is now refused; at MAX_MU the same forces give a finite plan."""
    d = copy.deepcopy(BASES[name])
    d["environment"]["floor"]["mu"] = mu_floor
    d["finger_defaults"] = {"mu": mu_fingers, "f_max": f_max}
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key.endswith(".mu") and "MAX_MU" in res.reason, res
    d["environment"]["floor"]["mu"] = min(mu_floor, scn.MAX_MU)
    d["finger_defaults"]["mu"] = min(mu_fingers, scn.MAX_MU)
    p = outcome(d)
    assert isinstance(p, solver.Plan) and p.best.stability != math.inf


def test_f_max_far_above_the_weight_is_refused() -> None:
    """Found by a sweep: f_max = 1e12 N against a 1 microgram object (weight 1e-8 N, a ratio of 1e20)
    made HiGHS end in "unknown" on problem (5).  The ratio is now at most MAX_FORCE_RATIO."""
    d = copy.deepcopy(BASES["ex1-push"])
    d["object"]["mass"] = 1e-9
    d["finger_defaults"] = {"mu": 10.0, "f_max": 1e12}
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key == "finger_defaults.f_max" and "MAX_FORCE_RATIO" in res.reason
    d["fingers"][1]["f_max"] = 1e12
    d["finger_defaults"]["f_max"] = 10.0
    res = outcome(d)
    assert isinstance(res, ScenarioError) and res.key == "fingers[1].f_max", res
    d["fingers"][1]["f_max"] = 9.8e-9 * scn.MAX_FORCE_RATIO * 0.99
    assert isinstance(outcome(d), solver.Plan)
    d["gravity"] = 0.0  # no known force: nothing to compare with, any f_max up to MAX_FORCE
    d["fingers"][1]["f_max"] = 1e12
    assert isinstance(outcome(d), solver.Plan)


def test_huge_axis_is_the_same_rotation() -> None:
    """Found: |axis| overflowed to inf and the rotation silently became the identity."""
    a = pinch()
    a["pose"]["rotation"] = {"axis": [0, 1, 0], "angle_deg": 10}
    b = pinch()
    b["pose"]["rotation"] = {"axis": [0, 1e300, 0], "angle_deg": 10}
    c = pinch()
    c["pose"]["rotation"] = {"axis": [0, 1e-300, 0], "angle_deg": 10 + 360 * 10**6}
    ra, rb, rc = (solver.load_scenario(x).rotation for x in (a, b, c))
    np.testing.assert_allclose(rb, ra, atol=1e-15)
    np.testing.assert_allclose(rc, ra, atol=1e-9)


def test_tiny_motion_still_slides() -> None:
    """Found: |v| underflowed to 0 for a 1e-300 m/s motion, and sliding contacts became static."""
    d = pinch()
    d["motion"] = {"linear": [-1e-300, 0, 0]}
    states = {c.state.value for c in solver.build_model(solver.load_scenario(d)).env}
    assert states == {"sliding"}


def test_huge_friction_cone_is_finite() -> None:
    """Found: normalise(n + mu t) overflowed for mu = 1e300 and the cone edges became 0/inf."""
    from solver.mechanics.contacts import cone_edges, sliding_edge

    n = np.array([0.0, 0.0, 1.0])
    for mu in (0.0, 1e-300, 0.5, 1e6, 1e300):
        C = cone_edges(n, mu, 6, 0.0)
        assert np.all(np.isfinite(C)) and np.allclose(np.linalg.norm(C, axis=0), 1.0)
        assert np.all(C.T @ n > 0) or mu >= 1e300  # the normal component is 1/sqrt(1 + mu^2)
        e = sliding_edge(n, mu, np.array([1.0, 0.0, 0.0]))
        assert np.all(np.isfinite(e)) and np.isclose(np.linalg.norm(e), 1.0)
    np.testing.assert_allclose(cone_edges(n, 0.5, 6, 0.0 + 360.0 * 10**12), cone_edges(n, 0.5, 6, 0.0), atol=1e-12)


def test_zero_fingers_plan_has_one_combination() -> None:
    """Decided: no fingers is allowed; the one (empty) combination says whether the environment alone holds
    the object.  A box at rest on the floor is stable; a sliding one is not."""
    d = pinch()
    d["fingers"] = []
    p = outcome(d)
    assert isinstance(p, solver.Plan) and len(p.combinations) == 1 and p.status is solver.PlanStatus.NO_STABLE_MODE
    d["motion"] = {}
    p = outcome(d)
    assert isinstance(p, solver.Plan) and len(p.combinations) == 1
    assert p.best.modes == () and p.to_dict()["best"]["f_com"] == []


def test_no_force_columns_at_all() -> None:
    """No fingers, and the motion lifts the object off every contact: no force at all can act.  The plan
    says no-stable-mode (one combination; problems (8) and (5) have no force columns and are infeasible)."""
    d = box_scenario([2, 2, 1], [], linear=[0, 0, 1])
    p = outcome(d)
    assert isinstance(p, solver.Plan) and p.status is solver.PlanStatus.NO_STABLE_MODE


def test_zero_area_faces_are_dropped() -> None:
    """A closed box with an extra zero-area triangle on one of its edges still loads and plans."""
    box = trimesh.creation.box(extents=[2.0, 2.0, 1.0])
    F = np.asarray(box.faces).tolist()
    a, b = F[0][0], F[0][1]
    F.append([a, b, a])
    d = box_scenario([2, 2, 1], [[0, 1, 0], [0, -1, 0]])
    d["object"]["shape"] = {"vertices": np.asarray(box.vertices).tolist(), "faces": F}
    p = outcome(d)
    assert isinstance(p, solver.Plan) and p.stable
    assert len(solver.load_scenario(d).body.faces) == 12


# ------------------------------------------------------------------ size limits, one by one


def _expect(data: Any, key: str, limit: str, **kw: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(data, **kw)
    assert info.value.key == key, str(info.value)
    assert limit in info.value.reason, str(info.value)
    return info.value


def test_limit_fingers() -> None:
    d = pinch()
    d["fingers"] = [{"point": [0, 1, 0]}] * scn.MAX_FINGERS
    assert solver.load_scenario(d).n == scn.MAX_FINGERS
    d["fingers"] = [{"point": [0, 1, 0]}] * (scn.MAX_FINGERS + 1)
    _expect(d, "fingers", f"MAX_FINGERS = {scn.MAX_FINGERS}")
    d["fingers"] = [{"point": [0, 1, 0]}] * 100
    _expect(d, "fingers", "MAX_FINGERS")


def test_limit_contacts() -> None:
    d = pinch()
    c = {"point": [0, 0, -0.5], "normal": [0, 0, 1], "mu": 0.2}
    d["environment"] = {"contacts": [c] * scn.MAX_CONTACTS}
    assert len(solver.load_scenario(d).env) == scn.MAX_CONTACTS
    d["environment"] = {"contacts": [c] * (scn.MAX_CONTACTS + 1)}
    _expect(d, "environment.contacts", f"MAX_CONTACTS = {scn.MAX_CONTACTS}")


def test_limit_floor_contacts() -> None:
    """A prism over a polygon with more corners than MAX_CONTACTS rests on too many hull vertices."""
    n = scn.MAX_CONTACTS + 1
    prism = trimesh.creation.cylinder(radius=1.0, height=0.5, sections=n)
    d = box_scenario([2, 2, 1], [])
    d["object"]["shape"] = {"vertices": np.asarray(prism.vertices).tolist(), "faces": np.asarray(prism.faces).tolist()}
    _expect(d, "environment.floor", "MAX_CONTACTS")


def test_limit_cone_edges() -> None:
    d = pinch()
    d["model"]["cone_edges"] = scn.MAX_CONE_EDGES + 1
    _expect(d, "model.cone_edges", "MAX_CONE_EDGES")


def test_limit_vertices_and_faces_inline() -> None:
    d = pinch()
    d["object"]["shape"] = {"vertices": [[0, 0, 0]] * (geo.MAX_VERTICES + 1), "faces": [[0, 1, 2]]}
    _expect(d, "object.shape.vertices", f"MAX_VERTICES = {geo.MAX_VERTICES}")
    d["object"]["shape"] = {"vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2]] * (geo.MAX_FACES + 1)}
    _expect(d, "object.shape.faces", f"MAX_FACES = {geo.MAX_FACES}")


def test_limit_vertices_and_faces_of_a_mesh(monkeypatch: pytest.MonkeyPatch) -> None:
    """The mesh limits (solver.io.limits) hold for a mesh however it came (a file); lowered here to keep it cheap."""
    sphere = trimesh.creation.icosphere(subdivisions=2)  # 162 vertices, 320 faces
    monkeypatch.setattr(limits, "LIMITS", dataclasses.replace(limits.LIMITS, max_vertices=100))
    with pytest.raises(ScenarioError) as info:
        geo.body_from_mesh(sphere, 1.0)
    assert info.value.key == "object.shape" and "MAX_VERTICES = 100" in info.value.reason
    monkeypatch.setattr(limits, "LIMITS", dataclasses.replace(limits.LIMITS, max_vertices=1000, max_faces=300))
    with pytest.raises(ScenarioError) as info:
        geo.body_from_mesh(sphere, 1.0)
    assert info.value.key == "object.shape" and "MAX_FACES = 300" in info.value.reason


def test_limit_coordinates_and_extent() -> None:
    d = pinch()
    tet = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    d["fingers"] = []
    d["object"]["shape"] = {"vertices": [[x * 2e6 for x in v] for v in tet], "faces": faces}
    _expect(d, "object.shape.vertices[1][0]", "MAX_COORDINATE")
    d["object"]["shape"] = {"vertices": [[x * 1e-7 for x in v] for v in tet], "faces": faces}
    _expect(d, "object.shape", "MIN_EXTENT")


def test_limit_values(monkeypatch: pytest.MonkeyPatch) -> None:
    """At most MAX_VALUES values in all (lowered here: the real one is 16 Mi)."""
    monkeypatch.setattr(limits, "LIMITS", dataclasses.replace(limits.LIMITS, max_values=1000))
    d = pinch()
    d["extra"] = list(range(2000))
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(d)
    assert info.value.key.startswith("extra[") and "MAX_VALUES = 1000" in info.value.reason


def test_limit_file_bytes(tmp_path: Path) -> None:
    big = scn.MAX_FILE_BYTES + 1
    with pytest.raises(ScenarioError) as info:
        parse_scenario_json(b" " * big)
    assert info.value.key == "file" and "MAX_FILE_BYTES" in info.value.reason
    with pytest.raises(ScenarioError) as info:
        parse_scenario_json("ü" * (big // 2 + 1))  # fewer characters than the limit, more bytes
    assert info.value.key == "file" and "MAX_FILE_BYTES" in info.value.reason
    f = tmp_path / "big.json"
    with f.open("wb") as out:
        out.truncate(big)  # sparse: costs no disk
    _expect(f, "file", "MAX_FILE_BYTES")
    mesh = tmp_path / "big.stl"
    with mesh.open("wb") as out:
        out.truncate(big)
    d = pinch()
    d["object"]["shape"] = {"mesh": "big.stl"}
    err = _expect(d, "object.shape.mesh", "MAX_FILE_BYTES", base_dir=tmp_path)
    assert "big.stl" in err.reason
    with pytest.raises(ScenarioError) as info:
        scn.load_mesh_bytes(b"\0" * big, "stl")
    assert info.value.key == "object.shape.mesh" and "MAX_FILE_BYTES" in info.value.reason


def test_every_limit_is_named_in_the_module_docstring() -> None:
    doc = scn.__doc__ or ""
    for name in (
        "MAX_FILE_BYTES",
        "MAX_FINGERS",
        "MAX_CONTACTS",
        "MAX_CONE_EDGES",
        "MAX_DEPTH",
        "MAX_VALUES",
        "MAX_VERTICES",
        "MAX_FACES",
        "MAX_COORDINATE",
        "MIN_EXTENT",
        "MAX_GRAVITY",
        "MAX_FORCE",
        "MAX_FORCE_RATIO",
        "MIN_MU",
        "MAX_MU",
        "MAX_SPEED",
    ):
        assert name in doc, name
