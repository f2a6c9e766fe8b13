"""The app's one rotation helper (scipy's ``Rotation``) against viser's own ``SO3``: the same rotations."""

from __future__ import annotations

import math

import numpy as np
import viser.transforms as tf
from hypothesis import given, settings
from hypothesis import strategies as st

from app.state.rotations import turned_about, wxyz_of_matrix, wxyz_turning_z_to
from solver.io.scenario import rotation_matrix

vectors = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: math.fsum(x * x for x in v) > 1e-4)
angles = st.floats(-180.0, 180.0)


def _rotation(axis: list[float], angle_deg: float) -> np.ndarray:
    a = np.asarray(axis) / np.linalg.norm(axis)
    return tf.SO3.exp(a * math.radians(angle_deg)).as_matrix()


def _same_rotation(q: np.ndarray, R: np.ndarray) -> None:
    assert q[0] >= 0.0 and abs(float(np.linalg.norm(q)) - 1.0) < 1e-12
    np.testing.assert_allclose(tf.SO3(q).as_matrix(), R, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(vectors, angles)
def test_the_quaternion_of_a_matrix_is_viser_s(axis: list[float], angle: float) -> None:
    R = _rotation(axis, angle)
    q = wxyz_of_matrix(R)
    _same_rotation(q, R)
    ref = tf.SO3.from_matrix(R).wxyz
    np.testing.assert_allclose(q, ref if ref[0] >= 0 else -ref, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(vectors, min_size=1, max_size=5))
def test_the_discs_turn_z_onto_their_normals(normals: list[list[float]]) -> None:
    n = np.array(normals) / np.linalg.norm(normals, axis=1, keepdims=True)
    q = wxyz_turning_z_to(n)
    for k in range(len(n)):
        np.testing.assert_allclose(tf.SO3(q[k]).apply(np.array([0.0, 0.0, 1.0])), n[k], atol=1e-12)


def test_normals_along_z_and_against_it() -> None:
    q = wxyz_turning_z_to(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
    np.testing.assert_allclose(q[0], [1.0, 0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(tf.SO3(q[1]).apply(np.array([0.0, 0.0, 1.0])), [0.0, 0.0, -1.0], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(vectors, angles, vectors, angles)
def test_a_turn_about_the_world_composes_as_viser_does(a0: list[float], d0: float, a: list[float], d: float) -> None:
    R0 = _rotation(a0, d0)
    axis, deg = turned_about(np.array(a), d, R0)
    assert 0.0 <= deg <= 180.0 + 1e-9
    want = _rotation(a, d) @ R0
    # the scenario's own reading of (axis, angle): the pose the sweep writes is the pose solved
    np.testing.assert_allclose(rotation_matrix(np.array(axis), deg), want, atol=1e-9)


def test_no_turn_is_the_identity() -> None:
    assert turned_about(np.array([0.0, 1.0, 0.0]), 0.0, np.eye(3)) == ([0.0, 0.0, 1.0], 0.0)
    axis, deg = turned_about(np.array([0.0, 1.0, 0.0]), 180.0, np.eye(3))
    assert deg == 180.0 and np.allclose(np.abs(axis), [0.0, 1.0, 0.0])
