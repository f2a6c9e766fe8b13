"""The object on the floor: resting faces, poses, rotations, and the kinematics of slides, tumbles, pivots."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
from solver.io.scenario import rotation_matrix
from solver.task.floor import Pose, height, pose_of, resting_faces, rotation_of, world_points
from solver.task.primitives import pivot, slide, tumble
from solver.task.rotations import about_axis, angle_between, axis_angle, between, wrap, yaw_matrix, yaw_of
from solver.task.samples import key_of, sample_data, solved_data
from tests.helpers import asset


def body(name: str = "ex2-pinch") -> solver.Scenario:
    return solver.load_scenario(asset(name))


def test_a_box_rests_on_its_six_faces_and_a_pyramid_on_its_five() -> None:
    box = resting_faces(body().body)
    assert len(box) == 6 and all(f.stable for f in box)
    assert sorted(f.face if f.face is not None else -1 for f in box) == list(
        range(6)
    )  # every facet is a face of the map files
    assert all(len(f.edges) == 4 and len(f.vertices) == 4 for f in box)
    assert all(e.angle == pytest.approx(math.pi / 2) for f in box for e in f.edges)
    pyramid = resting_faces(body("ex3-pinch-x").body)
    assert len(pyramid) == 5 and all(f.stable for f in pyramid)
    base = next(f for f in pyramid if f.normal[2] < -0.99)
    assert base.margin == pytest.approx(1.0)  # the centre of mass over the 2 x 2 base's centre
    assert all(e.angle == pytest.approx(math.pi - math.atan2(2.0, 1.0)) for e in base.edges)


def test_a_resting_faces_rotation_turns_its_normal_straight_down() -> None:
    for f in resting_faces(body().body):
        assert f.rotation @ f.normal == pytest.approx([0, 0, -1])


def test_pose_of_finds_the_face_and_the_yaw() -> None:
    b = body().body
    R = yaw_matrix(0.7) @ rotation_matrix(np.array([0, 1.0, 0]), 90.0)
    pose, off = pose_of(b, R, (1.0, 2.0))
    assert off < 1e-12 and resting_faces(b)[pose.face].face == 5 and pose.yaw == pytest.approx(0.7)
    assert angle_between(rotation_of(b, pose), R) < 1e-12
    _tilted, off = pose_of(b, rotation_matrix(np.array([0, 1.0, 0]), 30.0), (0, 0))
    assert math.degrees(off) == pytest.approx(30.0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 1e-3),
    st.floats(0.0, 180.0),
)
def test_axis_angle_round_trips_through_the_scenarios_rotation(axis: list[float], angle: float) -> None:
    R = rotation_matrix(np.array(axis), angle)
    a, deg = axis_angle(R)
    assert angle_between(rotation_matrix(np.array(a), deg), R) < 1e-7
    assert 0.0 <= deg <= 180.0 and np.linalg.norm(a) == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1, 1), min_size=6, max_size=6).filter(
        lambda v: min(np.linalg.norm(v[:3]), np.linalg.norm(v[3:])) > 1e-3
    )
)
def test_between_takes_one_direction_onto_the_other(v: list[float]) -> None:
    u, w = np.array(v[:3]), np.array(v[3:])
    u, w = u / np.linalg.norm(u), w / np.linalg.norm(w)
    R = between(u, w)
    assert R @ u == pytest.approx(w, abs=1e-9) and R.T @ R == pytest.approx(np.eye(3), abs=1e-12)
    assert between(u, -u) @ u == pytest.approx(-u, abs=1e-9)


def test_yaw_and_wrap() -> None:
    assert yaw_of(yaw_matrix(2.5)) == pytest.approx(2.5)
    assert wrap(3 * math.pi) == pytest.approx(math.pi) and wrap(-math.pi) == pytest.approx(math.pi)
    assert about_axis(np.array([0, 0, 1.0]), 0.3) == pytest.approx(yaw_matrix(0.3))


def test_the_papers_tumble_puts_the_cuboid_on_its_next_face_half_its_height_along() -> None:
    b = body().body
    start = Pose(0, 0.0, (0.0, 0.0))  # standing on its 1 x 1 end
    t = tumble(b, start, 1, math.radians(10))  # about its +x bottom edge
    assert len(t.samples) == 10 and [s.moving for s in t.samples] == [True] * 9 + [False]
    assert resting_faces(b)[t.end.face].face == 5 and t.end.yaw == pytest.approx(0.0, abs=1e-12)
    assert t.end.position == pytest.approx((1.5, 0.0))  # the origin, 1 m above the edge, swings over it
    assert t.angular == pytest.approx([0, 1, 0]) and t.about[0] == pytest.approx(0.5) and t.about[2] == -1
    assert set(t.floor_faces) == {2, 5}
    for s in t.samples:  # the edge stays on the floor where it is, the origin at its height
        edge = world_points(b, s.rotation, s.position, np.array([[0.5, -0.5, -1], [0.5, 0.5, -1]]))
        assert edge == pytest.approx(np.array([[0.5, -0.5, 0], [0.5, 0.5, 0]]), abs=1e-12)
    # sample 3 is the paper's 30 degrees: the scenario the file gives is Example 2's, pinch and all
    data = sample_data(asset("ex2-pinch"), t.samples[3].rotation, t.motion(), asset("ex2-pinch")["fingers"])
    z = solver.plan(solver.load_scenario(data)).best.stability
    assert z == pytest.approx(solver.plan(body()).best.stability, rel=1e-9)


def test_a_slide_moves_along_the_floor_in_the_object_frames_direction() -> None:
    b = body().body
    pose = Pose(2, math.radians(90), (1.0, 1.0))  # lying on its +x face, turned a quarter
    s = slide(b, pose, (0.0, -0.5))
    assert s.end.position == pytest.approx((1.0, 0.5)) and s.end.face == pose.face
    R = rotation_of(b, pose)
    assert R @ s.linear == pytest.approx([0, -1, 0], abs=1e-12)
    assert len(s.samples) == 2 and s.floor_faces == (5,)


def test_a_pivot_keeps_its_vertex_and_turns_the_yaw() -> None:
    b = body().body
    pose = Pose(0, 0.0, (0.0, 0.0))
    p = pivot(b, pose, 2, math.radians(45), math.radians(10))
    assert len(p.samples) == 6 and p.end.yaw == pytest.approx(math.radians(45))
    v = resting_faces(b)[0].vertices[2]
    spots = [world_points(b, s.rotation, s.position, v[None, :])[0] for s in p.samples]
    assert np.ptp(np.array(spots), axis=0) == pytest.approx([0, 0, 0], abs=1e-12)
    assert rotation_of(b, pose) @ p.angular == pytest.approx([0, 0, 1], abs=1e-12)


def test_a_sample_solved_at_another_yaw_shares_its_key_and_its_plan() -> None:
    b = body().body
    data = asset("ex2-pinch")
    keys, zs = set(), []
    for yaw in (0.0, 1.0, -2.0):
        t = tumble(b, Pose(0, yaw, (3.0, -1.0)), 1, math.radians(10))
        s = t.samples[3]
        full = sample_data(data, s.rotation, t.motion(), data["fingers"])
        keys.add(key_of(solved_data(full, s.rotation)))
        zs.append(solver.plan(solver.load_scenario(full)).best.stability)
    assert len(keys) == 1
    assert zs == pytest.approx([zs[0]] * 3, rel=1e-12)


def test_the_origins_height_puts_the_lowest_vertex_on_the_floor() -> None:
    b = body().body
    R = rotation_matrix(np.array([0, 1.0, 0]), 30.0)
    assert height(b, R) == pytest.approx(0.5 * math.sin(math.radians(30)) + math.cos(math.radians(30)))
