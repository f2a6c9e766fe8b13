"""solver.raycast: the vectorised Moller-Trumbore ray cast used to keep fingertips on the surface."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
from app.state.raycast import RayHit, ray_triangles, raycast, to_object_frame
from solver.io.scenario import rotation_matrix
from solver.mechanics.geometry import closest_faces


@pytest.fixture(scope="module")
def box() -> solver.Scenario:
    return solver.load_scenario("assets/scenarios/ex1-pinch.json")


def cast(sc: solver.Scenario, origin, direction) -> RayHit:
    b = sc.body
    return raycast(np.asarray(origin, float), np.asarray(direction, float), b.vertices, b.faces, b.face_normals)


def test_hits_the_nearest_face_with_its_inward_normal(box):
    hit = cast(box, [5.0, 0.5, 0.0], [-1.0, 0.0, 0.0])
    assert hit.hit
    np.testing.assert_allclose(hit.point, [1.0, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(hit.normal, [-1.0, 0.0, 0.0], atol=1e-12)
    assert hit.distance == pytest.approx(4.0)
    assert np.allclose(box.body.face_normals[hit.face], [1.0, 0.0, 0.0])


def test_direction_length_does_not_matter(box):
    a = cast(box, [0.3, -4.0, 0.2], [0.0, 1.0, 0.0])
    b = cast(box, [0.3, -4.0, 0.2], [0.0, 7.0, 0.0])
    np.testing.assert_allclose(a.point, b.point)
    np.testing.assert_allclose(a.point, [0.3, -1.0, 0.2], atol=1e-12)


def test_miss_parallel_and_behind(box):
    assert not cast(box, [5.0, 5.0, 0.0], [1.0, 0.0, 0.0]).hit  # pointing away
    assert not cast(box, [5.0, 5.0, 0.0], [0.0, 0.0, 1.0]).hit  # passes beside
    miss = cast(box, [0.0, 0.0, 5.0], [0.0, 0.0, 0.0])  # zero direction
    assert not miss.hit and miss.face == -1 and np.all(np.isnan(miss.point))


def test_from_inside_hits_the_wall(box):
    hit = cast(box, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    assert hit.hit
    np.testing.assert_allclose(hit.point, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(hit.normal, [0.0, -1.0, 0.0], atol=1e-12)


def test_ray_through_a_shared_edge_hits_a_face(box):
    # (0, 0, 0.5) -> the diagonal of the top face's two triangles passes through the origin's projection
    hit = cast(box, [0.25, 0.25, 3.0], [0.0, 0.0, -1.0])
    assert hit.hit
    np.testing.assert_allclose(hit.point, [0.25, 0.25, 0.5], atol=1e-12)


def test_ray_triangles_shape_and_inf():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 5], [1, 0, 5], [0, 1, 5]]], dtype=float)
    t = ray_triangles(np.array([0.2, 0.2, -1.0]), np.array([0.0, 0.0, 1.0]), tri)
    np.testing.assert_allclose(t, [1.0, 6.0])
    t = ray_triangles(np.array([2.0, 2.0, -1.0]), np.array([0.0, 0.0, 1.0]), tri)
    assert np.all(np.isinf(t))


def test_normals_from_winding_when_not_given(box):
    b = box.body
    hit = raycast(np.array([0.0, 0.0, 4.0]), np.array([0.1, 0.05, -1.0]), b.vertices, b.faces)
    np.testing.assert_allclose(hit.normal, [0.0, 0.0, -1.0], atol=1e-12)


def test_world_to_object_frame():
    R = rotation_matrix(np.array([0.0, 1.0, 0.0]), 30.0)
    t = np.array([0.2, -0.1, 0.7])
    p_obj = np.array([0.5, 0.1, -0.3])
    cam_obj = np.array([3.0, -2.0, 1.0])
    o, d = to_object_frame(R @ cam_obj + t, R @ p_obj + t, R, t)
    np.testing.assert_allclose(o, cam_obj, atol=1e-12)
    np.testing.assert_allclose(d, p_obj - cam_obj, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    size=st.tuples(*[st.floats(0.2, 3.0)] * 3),
    u=st.floats(-0.45, 0.45),
    v=st.floats(-0.45, 0.45),
    face=st.integers(0, 5),
    theta=st.floats(0.0, 6.28),
    phi=st.floats(0.05, 1.45),
)
def test_aimed_rays_land_on_the_surface_in_front_of_the_target(size, u, v, face, theta, phi):
    """A ray from outside aimed at a surface point hits the surface no farther than that point."""
    sc = solver.load_scenario(
        {
            "format": "graspless-scenario/1",
            "object": {"shape": {"box": list(size)}},
            "environment": {"floor": {"mu": 0.2}},
            "fingers": [],
        }
    )
    half = np.asarray(size) / 2.0
    axis, sign = face // 2, 1.0 if face % 2 else -1.0
    target = np.zeros(3)
    others = [k for k in range(3) if k != axis]
    target[axis] = sign * half[axis]
    target[others[0]], target[others[1]] = 2 * u * half[others[0]], 2 * v * half[others[1]]
    n_out = np.zeros(3)
    n_out[axis] = sign
    a, b = [np.eye(3)[k] for k in others]
    d_out = np.cos(phi) * n_out + np.sin(phi) * (np.cos(theta) * a + np.sin(theta) * b)
    origin = target + 10.0 * d_out
    hit = cast(sc, origin, target - origin)
    assert hit.hit
    assert hit.distance <= 1.0 + 1e-9
    d_min, _ = closest_faces(sc.body, hit.point)
    assert d_min < 1e-9
    # the normal faces the ray (the ray enters the object through the hit face)
    assert float(hit.normal @ (target - origin)) > 0
