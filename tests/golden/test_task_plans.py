"""Manipulation tasks with known answers: one tumble, one slide, a tumble and a slide (in the only order the
working area allows), a pivot, and goals the fingers cannot reach, each with its reason."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import solver
from solver.task.floor import rotation_of
from tests.schemas import validate
from tests.task_cases import EXTRA, TASKS, angle, document, leaning_prism, onto_next_face, planned, rotation


def kinds(name: str) -> list[str]:
    return [s.kind for s in planned(name).steps]


def test_one_tumble_onto_the_adjacent_face_is_one_tumble() -> None:
    m = planned("ex2-tumble")
    assert m.status == "planned" and m.reason is None
    assert kinds("ex2-tumble") == ["tumble"]
    assert m.totals is not None and (m.totals.primitives, m.totals.regrasps) == (1, 0)
    tumble = m.steps[0]
    assert tumble.detail["from_face"] == 2 and tumble.detail["to_face"] == 5
    assert tumble.detail["angle_deg"] == pytest.approx(90.0)
    turned = [s.turned for s in tumble.samples]
    assert turned == sorted(turned) and math.degrees(turned[-1]) == pytest.approx(90.0)
    assert all(s.moving for s in tumble.samples[:-1]) and not tumble.samples[-1].moving  # the landing at rest
    assert tumble.samples[-1].scenario["motion"] == {}


def test_a_pure_slide_is_one_slide() -> None:
    m = planned("ex1-slide")
    assert kinds("ex1-slide") == ["slide"]
    assert m.totals is not None and m.totals.regrasps == 0
    slide = m.steps[0]
    assert slide.detail["vector"] == pytest.approx([-0.5, 0.2])
    # the slide's direction, object frame, is the scenario's motion; the fingers stay where they are
    v = np.array(slide.samples[0].scenario["motion"]["linear"])
    assert v == pytest.approx(np.array([-0.5, 0.2, 0.0]) / math.hypot(0.5, 0.2))
    assert slide.samples[0].points == slide.samples[-1].points


def test_a_tumble_and_a_slide_come_in_a_feasible_order() -> None:
    assert sorted(kinds("ex2-next-face")) == ["slide", "tumble"]
    # in the narrow area the tumble first would leave it: the slide comes first, regrasps between allowed
    order = [k for k in kinds("ex2-area") if k != "regrasp"]
    assert order == ["slide", "tumble"]
    m = planned("ex2-area")
    task = m.task
    assert task.area is not None
    (x0, x1), (y0, y1) = task.area
    for s in m.samples():
        R, (px, py) = s.rotation, s.position
        world = task.body.hull_vertices @ R.T + np.array([px, py, 0.0])
        assert np.all(world[:, 0] >= x0 - 1e-9) and np.all(world[:, 0] <= x1 + 1e-9)
        assert np.all(world[:, 1] >= y0 - 1e-9) and np.all(world[:, 1] <= y1 + 1e-9)


def test_a_pivot_turns_the_object_to_the_goals_yaw() -> None:
    m = planned("ex1-turn")
    assert m.status == "planned"
    assert "pivot" in kinds("ex1-turn")
    pivot = next(s for s in m.steps if s.kind == "pivot")
    assert pivot.detail["angle_deg"] == pytest.approx(30.0)
    # the vertex it turns about stays where it is on the floor
    v = np.array(pivot.detail["vertex"])
    spots = [s.rotation @ v + np.array([*s.position, 0.0]) for s in pivot.samples]
    assert np.ptp(np.array(spots)[:, :2], axis=0) == pytest.approx([0, 0], abs=1e-9)


@pytest.mark.parametrize("name", ["ex2-tumble", "ex1-slide", "ex2-next-face", "ex2-area", "ex1-turn", "ex2-regrasp"])
def test_the_manipulation_goes_from_the_start_to_the_goal_step_after_step(name: str) -> None:
    doc = document(name)
    validate(doc, "manipulation")
    task = planned(name).task
    samples = [s for st in doc["steps"] for s in st["samples"]]
    first, last = samples[0], samples[-1]
    start_R = rotation_of(task.body, task.start)
    assert angle(rotation(first), start_R) < 1e-9 and first["position"] == pytest.approx(task.start.position)
    assert angle(rotation(last), task.goal_rotation) <= task.angle_tolerance
    assert math.dist(last["position"], task.goal.position) <= task.position_tolerance
    for a, b in itertools.pairwise(samples):  # consecutive samples follow each other
        assert math.dist(a["position"], b["position"]) <= 0.6 * task.body.extent
        assert angle(rotation(a), rotation(b)) <= task.step + 1e-9
    for st_a, st_b in zip(doc["steps"], doc["steps"][1:]):  # a step starts where the one before ended
        a, b = st_a["samples"][-1], st_b["samples"][0]
        assert angle(rotation(a), rotation(b)) < 1e-9 and a["position"] == pytest.approx(b["position"])
    t = doc["totals"]
    assert t["primitives"] == sum(s["kind"] != "regrasp" for s in doc["steps"])
    assert t["regrasps"] == sum(s["kind"] == "regrasp" for s in doc["steps"])
    assert t["least_stability"] == min(s["stability"] for s in samples) >= doc["task_file"]["min_stability"]


def test_fingers_starting_where_they_cannot_lift_the_box_are_regrasped_one_at_a_time() -> None:
    doc = document("ex2-regrasp")
    assert [s["kind"] for s in doc["steps"]][-1] == "tumble"
    regrasps = [s for s in doc["steps"] if s["kind"] == "regrasp"]
    assert regrasps and len(regrasps) == doc["totals"]["regrasps"]
    start = [f["point"] for f in doc["task_file"]["scenario"]["fingers"]]  # the paper's pinch
    moved = {r["finger"] for r in regrasps}
    for r in regrasps:
        (sample,) = r["samples"]
        assert sample["scenario"]["motion"] == {} and r["finger"] not in sample["fingers"]
        assert sample["finger_points"][r["finger"]] is None
        assert len(sample["scenario"]["fingers"]) == len(sample["fingers"]) == 1
        assert r["from"] == pytest.approx(start[r["finger"]])
    tumble = doc["steps"][-1]["samples"][0]
    for i, p in enumerate(tumble["finger_points"]):  # the fingers not regrasped stay where they started
        if i not in moved:
            assert p == pytest.approx(start[i])


@pytest.mark.parametrize("name", ["too-heavy", "too-slippery"])
def test_a_face_the_fingers_cannot_reach_is_unreachable_with_the_reason(name: str) -> None:
    m = planned(name)
    assert m.status == "unreachable" and not m.steps and m.totals is None
    assert m.reason is not None
    assert "no placement of the fingers holds the tumble from face 2 onto face 5" in m.reason
    assert m.closest is not None and m.closest["failed"]["kind"] == "tumble"
    assert m.closest["distance_to_goal"] == pytest.approx(1.5)
    assert m.search["complete"] is True
    validate(document(name), "manipulation")
    assert EXTRA[name]["scenario"]["object"]["mass"] > 0


def test_a_goal_on_a_face_the_object_cannot_stay_on_is_unreachable() -> None:
    from solver.task.floor import resting_faces

    scenario = solver.load_scenario(leaning_prism())
    faces = resting_faces(scenario.body)
    base = next(f for f in faces if f.normal[2] < -0.99)
    assert not base.stable and base.margin < 0
    side = next(f for f in faces if f.stable)
    task = {
        "format": "graspless-task/1",
        "scenario": leaning_prism(),
        "start": {"face": side.face, "yaw_deg": 0, "position": [0, 0]},
        "goal": {"face": base.face, "yaw_deg": 0, "position": [0, 0]},
    }
    m = solver.plan_task(task)
    assert m.status == "unreachable" and m.search["solves"] == 0
    assert f"face {base.face}, where it does not stay at rest" in (m.reason or "")


def test_another_face_without_tumbles_is_unreachable_before_any_plan() -> None:
    m = solver.plan_task(onto_next_face(EXTRA["too-heavy"]["scenario"], primitives=["slide"]))
    assert m.status == "unreachable" and m.search["solves"] == 0
    assert m.reason == "the goal rests the object on face 5, the start on face 2, and tumble is not allowed"


def test_a_spent_budget_says_so_and_how_close_it_came() -> None:
    task = solver.read_task(TASKS / "ex2-tumble.json")
    small = solver.read_task({**task.to_dict(), "budget": {"solves": 20, "placements": 10}})
    m = solver.plan_task(small)
    assert m.status == "budget" and not m.steps
    assert m.reason is not None and "the budget of 20 plans was spent" in m.reason
    assert m.search["complete"] is False and m.search["solves"] >= 20
    assert m.closest is not None and m.closest["failed"]["kind"] == "tumble"
