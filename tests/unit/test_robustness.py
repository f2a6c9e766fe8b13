"""Numerical robustness: length scale, frictionless contacts, fingertips near and on edges."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

import solver
from solver import ScenarioError
from tests.helpers import SCENARIOS, STRICT, asset, box_scenario

#: Scale factors taking the paper's objects (2 m) to 1 mm ... 2 m.
SCALES = [5e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0]


def scaled(data: dict[str, Any], s: float) -> dict[str, Any]:
    """Every length of a box or pyramid scenario multiplied by s (forces and angles unchanged)."""
    d = copy.deepcopy(data)
    shape = d["object"]["shape"]
    if "box" in shape:
        shape["box"] = [x * s for x in shape["box"]]
    else:
        shape["pyramid"] = {"base": [x * s for x in shape["pyramid"]["base"]], "height": shape["pyramid"]["height"] * s}
    for f in d["fingers"]:
        f["point"] = [x * s for x in f["point"]]
    if "about" in d.get("motion", {}):
        d["motion"]["about"] = [x * s for x in d["motion"]["about"]]
    return d


@pytest.mark.parametrize("name", ["ex1-pinch", "ex1-push", "ex2-pinch", "ex3-pinch-x", "ex3-pinch-y"])
def test_length_scale_invariance_mm_to_m(name: str) -> None:
    """Under eq. (7), R = diag(I3, M J^-1), z does not depend on the unit of length: the same z
    (1e-6 relative) for every combination from a 1 mm to a 2 m object."""
    base = solver.plan(solver.load_scenario(asset(name)), tol=STRICT, exhaustive=True)
    assert base.stable
    for s in SCALES:
        p = solver.plan(solver.load_scenario(scaled(asset(name), s)), tol=STRICT, exhaustive=True)
        assert p.status == base.status and p.best.modes == base.best.modes, s
        for c0, c1 in zip(base.combinations, p.combinations):
            assert c0.modes == c1.modes and c0.internal_force == c1.internal_force, s
            assert (c0.stability is None) == (c1.stability is None), (s, c0.modes)
            if c0.stability is not None and c1.stability is not None:
                assert c1.stability == pytest.approx(c0.stability, rel=1e-6, abs=1e-9), (s, c0.modes)
        assert p.best.stability == pytest.approx(base.best.stability, rel=1e-6), s


FRICTIONLESS = [("fingers", 0.0, 0.2), ("floor", 0.5, 0.0), ("both", 0.0, 0.0)]


@pytest.mark.parametrize("name", ["ex1-pinch", "ex1-push", "ex1-drag", "ex2-pinch", "ex3-pinch-x", "mesh-wedge"])
@pytest.mark.parametrize("which,mu_fingers,mu_floor", FRICTIONLESS)
def test_frictionless_gives_a_definite_plan(name: str, which: str, mu_fingers: float, mu_floor: float) -> None:
    """mu = 0 at the fingers and/or the floor: a definite plan (stable or no-stable-mode, never a time
    limit or an error), the same pruned and exhaustive, with every LP solution checked (strict)."""
    d = asset(name)
    d["finger_defaults"]["mu"] = mu_fingers
    d["environment"]["floor"]["mu"] = mu_floor
    sc = solver.load_scenario(d, base_dir=SCENARIOS)
    p = solver.plan(sc, tol=STRICT)
    full = solver.plan(sc, tol=STRICT, exhaustive=True)
    assert p.status in (solver.PlanStatus.STABLE, solver.PlanStatus.NO_STABLE_MODE)
    assert full.status == p.status and full.best.modes == p.best.modes
    if p.stable:
        assert full.best.stability == pytest.approx(p.best.stability, rel=1e-6)
    p.to_json()


def test_frictionless_pinch_cannot_drag() -> None:
    """Pinched along y by frictionless fingers, nothing can push the sliding box along x: no stable mode.
    On a frictionless floor with frictional fingers the pinch is stable."""
    d = asset("ex1-pinch")
    d["finger_defaults"]["mu"] = 0.0
    assert solver.plan(solver.load_scenario(d), tol=STRICT).status is solver.PlanStatus.NO_STABLE_MODE
    d = asset("ex1-pinch")
    d["environment"]["floor"]["mu"] = 0.0
    assert solver.plan(solver.load_scenario(d), tol=STRICT).stable


# ------------------------------------------------------------------ fingertips near and on edges


def _near_edge(a: np.ndarray, b: np.ndarray, c: np.ndarray, delta: float, along: float = 0.5) -> np.ndarray:
    """A point of triangle (a, b, c), ``delta`` from its edge ab, in the triangle's plane."""
    m = a + along * (b - a)
    e = (b - a) / np.linalg.norm(b - a)
    u = (c - m) - float((c - m) @ e) * e
    return m + delta * u / np.linalg.norm(u)


BOX = (2.0, 2.0, 1.0)


@pytest.mark.parametrize("s", [5e-4, 1.0])
@pytest.mark.parametrize(
    "edge_point,offset,normal",
    [
        ((1, 1, 0.1), (-1, 0, 0), (0, -1, 0)),  # +y face, 1e-6 m from the edge x = 1
        ((1, 1, 0.1), (0, -1, 0), (-1, 0, 0)),  # +x face, 1e-6 m from the same edge
        ((0.3, 1, 0.5), (0, 0, -1), (0, -1, 0)),  # +y face, 1e-6 m from the top edge
        ((0.3, 1, 0.5), (0, -1, 0), (0, 0, -1)),  # top face, 1e-6 m from the +y edge
        ((1, 1, 0.5), (-1, 0, -1), (0, -1, 0)),  # +y face, 1e-6 m from two edges (near a corner)
        ((-1, -1, -0.5), (0, 1, 1), (1, 0, 0)),  # -x face near the bottom corner
    ],
)
def test_box_finger_near_an_edge_gets_the_face_normal(
    s: float, edge_point: tuple[float, ...], offset: tuple[float, ...], normal: tuple[float, ...]
) -> None:
    """1e-6 m from an edge, on the paper's box (2 m) and on a 1 mm box."""
    size = [x * s for x in BOX]
    p = [s * e + 1e-6 * o for e, o in zip(edge_point, offset)]
    d = box_scenario(size, [p, [0, -size[1] / 2, 0]])
    sc = solver.load_scenario(d)
    np.testing.assert_allclose(sc.fingers[0].normal, normal, atol=1e-12)


def _faces(sc: solver.Scenario) -> list[tuple[np.ndarray, np.ndarray]]:
    """(triangle corners (3, 3), outward normal) of every face."""
    return [(sc.body.triangles[i], sc.body.face_normals[i]) for i in range(len(sc.body.faces))]


@pytest.mark.parametrize("name,s", [("ex3-pinch-y", 5e-4), ("ex3-pinch-y", 1.0), ("mesh-wedge", 1.0)])
def test_mesh_finger_near_every_edge_gets_the_face_normal(name: str, s: float) -> None:
    """On the pyramid (scaled to 1 mm and at 2 m) and the wedge mesh: for every face and each of its
    edges, a point 1e-6 m inside the face from that edge takes the face's inward normal."""
    d = asset(name)
    if name == "ex3-pinch-y":
        d = scaled(d, s)
    base = solver.load_scenario(d, base_dir=SCENARIOS)
    for tri, n_out in _faces(base):
        for k in range(3):
            a, b, c = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
            if float(np.linalg.norm(b - a)) < 1e-5:
                continue
            p = _near_edge(a, b, c, 1e-6)
            # a diagonal of a split quad is no edge: either way the normal is that face's
            sc = base.with_finger(0, p)
            np.testing.assert_allclose(sc.fingers[0].normal, -n_out, atol=1e-9)


EDGE_POINTS = [
    ("ex1-pinch", [1, 1, 0]),  # box edge
    ("ex1-pinch", [0, 1, 0.5]),  # box top edge
    ("ex1-pinch", [1, 1, 0.5]),  # box corner
    ("ex3-pinch-y", [0.5, 0.5, 0.5]),  # pyramid: edge between two side faces
    ("ex3-pinch-y", [0, 1, -0.5]),  # pyramid: base edge
    ("ex3-pinch-y", [0, 0, 1.5]),  # pyramid: apex
    ("mesh-wedge", [1, 0, 0]),  # wedge: slope meets bottom
    ("mesh-wedge", [-1, 0.2, 1]),  # wedge: slope meets back
]


@pytest.mark.parametrize("name,point", EDGE_POINTS)
@pytest.mark.parametrize("i", [0, 1])
def test_finger_exactly_on_an_edge_needs_a_normal(name: str, point: list[float], i: int) -> None:
    d = asset(name)
    d["fingers"][i] = {"point": point}
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(d, base_dir=SCENARIOS)
    assert info.value.key == f"fingers[{i}].normal", str(info.value)
    assert "edge or vertex" in info.value.reason
    # with a normal pointing into the object it loads; one pointing out is refused
    sc0 = solver.load_scenario(asset(name), base_dir=SCENARIOS)
    inward = -np.mean(sc0.body.face_normals[_faces_at(sc0, np.asarray(point, float))], axis=0)
    inward /= np.linalg.norm(inward)
    d["fingers"][i]["normal"] = inward.tolist()
    sc = solver.load_scenario(d, base_dir=SCENARIOS)
    np.testing.assert_allclose(sc.fingers[i].normal, inward, atol=1e-12)
    d["fingers"][i]["normal"] = (-inward).tolist()
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(d, base_dir=SCENARIOS)
    assert info.value.key == f"fingers[{i}].normal" and "into the object" in info.value.reason


def _faces_at(sc: solver.Scenario, p: np.ndarray) -> np.ndarray:
    from solver.mechanics.geometry import closest_faces

    _, dist = closest_faces(sc.body, p)
    return np.flatnonzero(dist <= 1e-12)
