"""Boxes and pyramids in closed form (solver/mechanics/solids.py) equal what trimesh computes for the same
triangles, and the numpy closest-point test equals trimesh's: the lazy import of trimesh changes no answer."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from solver import ScenarioError
from solver.mechanics import geometry, solids
from solver.mechanics.geometry import Body

LENGTH = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False)
MASS = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False)


def same_outcome(closed: Callable[[], Body], meshed: Callable[[], Body]) -> None:
    """Both refuse the solid (as too flat), or both give the same body."""
    try:
        want = meshed()
    except ScenarioError:
        with pytest.raises(ScenarioError):
            closed()
        return
    assert_same_body(closed(), want)


def assert_same_body(closed: Body, meshed: Body) -> None:
    scale_J = meshed.mass * meshed.extent**2
    np.testing.assert_array_equal(closed.faces, meshed.faces)
    np.testing.assert_allclose(closed.vertices, meshed.vertices, rtol=0, atol=1e-12 * meshed.extent)
    np.testing.assert_allclose(closed.hull_vertices, meshed.hull_vertices, rtol=0, atol=1e-12 * meshed.extent)
    np.testing.assert_allclose(closed.face_normals, meshed.face_normals, rtol=0, atol=1e-12)
    np.testing.assert_allclose(closed.com, meshed.com, rtol=0, atol=1e-12 * meshed.extent)
    np.testing.assert_allclose(closed.inertia, meshed.inertia, rtol=0, atol=1e-11 * scale_J)
    assert closed.volume == pytest.approx(meshed.volume, rel=1e-12)
    assert closed.extent == meshed.extent and closed.mass == meshed.mass


@settings(max_examples=40, deadline=None)
@given(a=LENGTH, b=LENGTH, c=LENGTH, mass=MASS)
def test_box_in_closed_form_is_trimesh_box(a: float, b: float, c: float, mass: float) -> None:
    size = np.array([a, b, c])
    same_outcome(lambda: solids.box_body(size, mass), lambda: geometry.body_from_mesh(geometry.box_mesh(size), mass))


@settings(max_examples=40, deadline=None)
@given(a=LENGTH, b=LENGTH, h=LENGTH, mass=MASS)
def test_pyramid_in_closed_form_is_its_mesh(a: float, b: float, h: float, mass: float) -> None:
    base = np.array([a, b])
    same_outcome(
        lambda: solids.pyramid_body(base, h, mass),
        lambda: geometry.body_from_mesh(geometry.pyramid_mesh(base, h), mass),
    )


def test_known_mass_properties() -> None:
    """The textbook values: a 2 x 2 x 1 box of 1 kg, the paper's unit pyramid of 1 kg."""
    box = solids.box_body(np.array([2.0, 2.0, 1.0]), 1.0)
    np.testing.assert_allclose(np.diag(box.inertia), [5 / 12, 5 / 12, 8 / 12])
    assert box.volume == 4.0 and box.extent == 2.0
    pyr = solids.pyramid_body(np.array([1.0, 1.0]), 1.0, 1.0)
    np.testing.assert_allclose(np.diag(pyr.inertia), [1 / 20 + 3 / 80, 1 / 20 + 3 / 80, 2 / 20])
    assert pyr.volume == pytest.approx(1 / 3) and np.all(pyr.com == 0.0)


def test_flat_or_tiny_solids_are_refused() -> None:
    with pytest.raises(ScenarioError, match="zero-volume"):
        solids.box_body(np.array([1.0, 1.0, 1e-12]), 1.0)
    with pytest.raises(ScenarioError, match="too flat"):
        solids.box_body(np.array([175.0, 0.0078125, 0.0078125]), 1.0)  # found by hypothesis
    with pytest.raises(ScenarioError, match="MIN_EXTENT"):
        solids.pyramid_body(np.array([1e-7, 1e-7]), 1e-7, 1.0)


@settings(max_examples=60, deadline=None)
@given(
    point=st.lists(st.floats(min_value=-3.0, max_value=3.0, allow_nan=False), min_size=3, max_size=3),
    kind=st.sampled_from(["box", "pyramid", "sphere"]),
)
def test_closest_points_equal_trimesh(point: list[float], kind: str) -> None:
    """Every region of Ericson's test (corners, edges, inside) against trimesh.triangles.closest_point."""
    if kind == "box":
        mesh = geometry.box_mesh(np.array([2.0, 1.0, 0.5]))
    elif kind == "pyramid":
        mesh = geometry.pyramid_mesh(np.array([1.0, 2.0]), 1.5)
    else:
        mesh = trimesh.creation.icosphere(subdivisions=1)
    tri = np.asarray(mesh.triangles, dtype=float)
    p = np.array(point)
    ours = geometry.closest_points_on_triangles(tri, p)
    theirs = trimesh.triangles.closest_point(tri, np.repeat(p[None, :], len(tri), axis=0))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
