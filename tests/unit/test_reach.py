"""A fingertip cannot get under the table: maps, placements and plans leave out what it cannot reach."""

from __future__ import annotations

import json

import numpy as np
import pytest

import solver
from solver.mechanics.faces import faces_of
from solver.mechanics.reach import faces_at, reach_of, unreachable_fingers
from solver.studies.placement import place
from solver.studies.stability_map import stability_map
from solver.studies.surface_points import StudyError, surface_points
from tests.helpers import SCENARIOS
from tests.schemas import validate

FLOOR_FACE = 2  # ex1-pinch's face z = -0.5, lying on the floor


def _pinch() -> solver.Scenario:
    return solver.load_scenario(SCENARIOS / "ex1-pinch.json")


def _with_finger_under(point: list[float]) -> solver.Scenario:
    data = json.loads((SCENARIOS / "ex1-pinch.json").read_text())
    data["fingers"][0] = {"point": point}
    return solver.load_scenario(data)


def test_the_face_on_the_floor_is_blocked_and_its_height_is_zero() -> None:
    sc = _pinch()
    reach = reach_of(sc)
    assert reach.blocked == (FLOOR_FACE,)
    assert faces_of(sc.body)[FLOOR_FACE].normal == pytest.approx([0, 0, -1])
    assert reach.margin == pytest.approx(0.02 * sc.body.extent)
    h = reach.heights(np.array([[0.0, 0.0, -0.5], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]]))
    assert h == pytest.approx([0.0, 0.5, 1.0])
    ok = reach.reachable(np.array([[0.0, 1.0, 0.0], [0.0, 1.0, -0.49]]), np.array([4, 4]))
    assert ok.tolist() == [True, False]  # a side face's point nearer the floor than the margin is out


def test_no_map_point_of_ex1_pinch_lies_on_the_floor_face() -> None:
    """Before: 75 of 300 map points lay on the face on the floor; now none, and still 300 points."""
    sc = _pinch()
    m = stability_map(sc, 0, 300)
    assert len(m.surface) == 300
    assert int(np.sum(m.surface.face == FLOOR_FACE)) == 0
    assert np.all(reach_of(sc).heights(m.surface.points) >= m.surface.margin)
    # the same seed gives the same points
    again = surface_points(sc.body, 300, None, 0, None, reach_of(sc))
    assert np.array_equal(again.points, m.surface.points)


def test_no_placement_of_ex1_pinch_puts_a_finger_on_the_floor_face() -> None:
    """Before: at the planner's budget (300) all ten placements were on faces (2, 3), 2 the floor's."""
    res = place(_pinch(), budget=300)
    assert res.best is not None and res.placements
    assert all(FLOOR_FACE not in p.faces for p in res.placements)


def test_allowed_faces_that_all_lie_on_the_floor_are_refused() -> None:
    sc = _pinch()
    with pytest.raises(StudyError) as err:
        stability_map(sc, 0, 50, allow_faces=[FLOOR_FACE])
    assert err.value.key == "allow_faces" and "environment" in err.value.reason
    m = stability_map(sc, 0, 50, allow_faces=[FLOOR_FACE, 3])  # the floor face dropped, the top kept
    assert set(m.surface.face.tolist()) == {3}


def test_a_tilted_box_has_no_blocked_face_but_no_point_near_the_floor() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex2-pinch.json")  # resting on an edge
    reach = reach_of(sc)
    assert reach.blocked == ()
    sp = surface_points(sc.body, 400, None, 0, None, reach)
    assert float(reach.heights(sp.points).min()) >= reach.margin
    plain = surface_points(sc.body, 400, None, 0)
    assert float(reach.heights(plain.points).min()) < reach.margin  # without it, points near the edge


def test_a_face_against_an_explicit_contact_is_blocked() -> None:
    data = json.loads((SCENARIOS / "ex1-pinch.json").read_text())
    data["environment"] = {
        "contacts": [
            {"point": [1.0, y, z], "normal": [-1.0, 0.0, 0.0], "mu": 0.3} for y in (-0.5, 0.5) for z in (-0.25, 0.25)
        ]
    }
    sc = solver.load_scenario(data)
    reach = reach_of(sc)
    (face,) = reach.blocked
    assert faces_of(sc.body)[face].normal == pytest.approx([1, 0, 0])
    assert len(reach.planes) == 1  # four contacts, one plane


def test_a_finger_on_the_floor_face_is_named_in_the_plan() -> None:
    sc = _with_finger_under([0.3, 0.2, -0.5])
    (u,) = unreachable_fingers(sc)
    assert (u.finger, u.faces) == (0, (FLOOR_FACE,)) and u.reason == "on face 2, which lies on the floor"
    plan = solver.plan(sc).to_dict()
    assert plan["unreachable_fingers"] == [u.to_dict()]
    validate(plan, "plan")
    assert [x.finger for x in unreachable_fingers(sc, margin=0.0)] == [0]  # no margin: the face itself
    low = unreachable_fingers(_with_finger_under([0.0, 1.0, -0.49]))  # on a side face, 1 cm above the floor
    assert [x.finger for x in low] == [0] and "margin" in low[0].reason


def test_the_paper_scenarios_have_no_unreachable_finger() -> None:
    for path in sorted(SCENARIOS.glob("*.json")):
        sc = solver.load_scenario(path)
        assert unreachable_fingers(sc) == (), path.name
        assert "unreachable_fingers" not in solver.plan(sc).to_dict(), path.name


def test_faces_at_names_the_faces_a_point_lies_on() -> None:
    sc = _pinch()
    assert faces_at(sc, np.array([0.0, 1.0, 0.0])) == (4,)
    assert len(faces_at(sc, np.array([1.0, 1.0, 0.0]))) == 2  # an edge: both faces
    assert faces_at(sc, np.array([0.0, 0.0, 0.0])) == ()
