"""Reading ``graspless-task/1``: the example tasks, the defaults, and bad task files refused naming the key."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest

import solver
from solver.task.task_file import TaskError, read_task
from tests.helpers import asset
from tests.schemas import validate
from tests.task_cases import TASKS, ex2_box, leaning_prism


def good() -> dict[str, Any]:
    return {
        "format": "graspless-task/1",
        "name": "a task",
        "scenario": asset("ex2-pinch"),
        "start": {"face": 2, "yaw_deg": 0, "position": [0, 0]},
        "goal": {"rotation": {"axis": [0, 1, 0], "angle_deg": 90}, "position": [2.0, 0]},
    }


@pytest.mark.parametrize("path", sorted(TASKS.glob("*.json")), ids=lambda p: p.name)
def test_the_example_tasks_read_and_follow_the_schema(path: Path) -> None:
    task = read_task(path)
    assert task.name and task.scenario.n >= 1
    validate(json.loads(path.read_text()), "task")
    validate(task.to_dict(), "task")


def test_the_defaults() -> None:
    task = read_task(good())
    assert task.primitives == ("slide", "tumble")
    assert task.min_stability == 0.0 and task.min_fraction == 0.0
    assert (task.cost.primitive, task.cost.regrasp, task.cost.switch) == (1.0, 1.0, 1.0)
    assert (task.budget.solves, task.budget.primitives, task.budget.placements) == (20000, 4, 120)
    assert task.position_tolerance == pytest.approx(0.02) and task.angle_tolerance == pytest.approx(math.radians(1))
    assert task.step == pytest.approx(math.radians(10)) and task.area is None
    assert task.start_grasp == "free" and task.allow_faces is None and task.seed == 0
    assert task.clearance == pytest.approx(0.04)  # 2 % of the largest extent, as the margin


def test_a_face_and_yaw_are_the_rotation_they_name() -> None:
    by_rotation = read_task(good())
    by_face = read_task({**good(), "goal": {"face": 5, "yaw_deg": 0, "position": [2.0, 0]}})
    assert by_face.goal == by_rotation.goal
    turned = read_task({**good(), "goal": {"face": 5, "yaw_deg": 30, "position": [2.0, 0]}})
    assert turned.goal.face == by_face.goal.face and math.degrees(turned.goal.yaw) == pytest.approx(30)


def test_without_a_start_the_scenarios_pose_stands_at_the_origin() -> None:
    data = good()
    del data["start"]
    data["scenario"]["pose"]["rotation"]["angle_deg"] = 0  # ex2-pinch is tilted by 30 degrees
    task = read_task(data)
    assert task.start.position == (0.0, 0.0) and task.start.yaw == pytest.approx(0.0)


def test_a_scenario_path_is_relative_to_the_task_file(tmp_path: Path) -> None:
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "box.json").write_text(json.dumps(ex2_box()))
    (tmp_path / "t.json").write_text(json.dumps({**good(), "scenario": "scenarios/box.json"}))
    assert read_task(tmp_path / "t.json").scenario.body.mass == 1.0


def _set(doc: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    keys = path.split(".")
    node = out
    for k in keys[:-1]:
        node = node[k]
    if value is ...:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return out


CONTACTS = {"contacts": [{"point": [0.5, 0.5, -1], "normal": [0, 0, 1], "mu": 0.2}]}
BAD = [
    ("format", "graspless-task/2", "format", "must be 'graspless-task/1'"),
    ("name", 3, "name", "must be text"),
    ("scenario", ..., "scenario", "is required"),
    ("scenario", 5, "scenario", "must be a scenario object or a path"),
    ("scenario", "missing.json", "file", "not found"),
    ("scenario.environment", CONTACTS, "scenario.environment", "a task needs a floor"),
    ("scenario.fingers", [], "scenario.fingers", "at least one finger"),
    ("scenario.fingers", [{"point": [0, 3, 0]}], "scenario.fingers[0].point", "off the object's surface"),
    ("goal", ..., "goal", "is required"),
    ("goal.position", ..., "goal.position", "is required"),
    ("goal.position", [1, 2, 3], "goal.position", "3"),
    ("goal.rotation", {"axis": [0, 1, 0], "angle_deg": 60}, "goal.rotation", "does not rest the object on a face"),
    ("goal.rotation", {"axis": [0, 0, 0], "angle_deg": 60}, "goal.rotation.axis", "non-zero"),
    ("goal.face", 5, "goal", "exactly one of rotation or face"),
    ("start.face", 7, "start.face", "must be a face the object can rest on"),
    ("start.yaw_deg", "north", "start.yaw_deg", "must be a number"),
    ("tolerance", {"position": 0}, "tolerance.position", "must be"),
    ("tolerance", {"angle_deg": 91}, "tolerance.angle_deg", "at most 90"),
    ("primitives", [], "primitives", "non-empty list"),
    ("primitives", ["slide", "roll"], "primitives[1]", "must be one of"),
    ("primitives", ["slide", "slide"], "primitives", "twice"),
    ("min_stability", -0.1, "min_stability", "must be"),
    ("schedule", {"min_fraction": 1.5}, "schedule.min_fraction", "at most 1"),
    ("cost", {"switch": -1}, "cost.switch", "must be"),
    ("cost", [1, 1, 1], "cost", "must be"),
    ("budget", {"solves": 0}, "budget.solves", "whole number from 1"),
    ("budget", {"primitives": 13}, "budget.primitives", "from 1 to 12"),
    ("budget", {"placements": 2.5}, "budget.placements", "whole number"),
    ("area", {"x": [3, 1], "y": [-1, 1]}, "area.x", "low < high"),
    ("area", {"x": [-1, 3]}, "area.y", "is required"),
    ("area", {"x": [-1, 1], "y": [-1, 1]}, "goal.position", "leaves the working area"),
    ("resolution", {"angle_deg": 0}, "resolution.angle_deg", "must be"),
    ("start_grasp", "given", "start_grasp", "'free' or 'scenario'"),
    ("allow_faces", [1, 9], "allow_faces[1]", "face index 0 .. 5"),
    ("allow_faces", [], "allow_faces", "non-empty"),
    ("margin", -1, "margin", "must be"),
    ("clearance", "high", "clearance", "must be a number"),
    ("seed", -1, "seed", "whole number"),
]


@pytest.mark.parametrize(("path", "value", "key", "words"), BAD, ids=[f"{p}={v!r}"[:60] for p, v, _k, _w in BAD])
def test_a_bad_task_names_the_key_and_the_reason(path: str, value: Any, key: str, words: str) -> None:
    with pytest.raises(TaskError) as info:
        read_task(_set(good(), path, value))
    assert info.value.key == key, str(info.value)
    assert words in info.value.reason, str(info.value)
    assert isinstance(info.value, solver.ScenarioError)


def test_a_start_the_object_cannot_stay_on_is_refused() -> None:
    from solver.task.floor import resting_faces

    scenario = solver.load_scenario(leaning_prism())
    base = next(f for f in resting_faces(scenario.body) if f.normal[2] < -0.99)
    data = {**good(), "scenario": leaning_prism(), "start": {"face": base.face, "position": [0, 0]}}
    data["goal"] = {"face": base.face, "position": [1, 0]}
    with pytest.raises(TaskError) as info:
        read_task(data)
    assert info.value.key == "start" and "does not rest stably" in info.value.reason


@pytest.mark.parametrize("content", [b"not json", b"[1, 2]", b'{"format": "graspless-task/1", "x": NaN}'])
def test_a_file_that_is_no_task_is_refused_as_the_file(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "t.json"
    path.write_bytes(content)
    with pytest.raises(TaskError) as info:
        read_task(path)
    assert info.value.key == "file"


def test_a_missing_task_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(TaskError) as info:
        read_task(tmp_path / "nothing.json")
    assert info.value.key == "file" and "cannot read" in info.value.reason


def test_unknown_keys_are_kept_and_ignored() -> None:
    task = read_task({**good(), "x_future": {"a": 1}})
    assert task.to_dict()["x_future"] == {"a": 1}
