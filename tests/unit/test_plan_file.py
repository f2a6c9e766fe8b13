"""The plan file: written by Plan.to_dict/to_json (solver/plan_writer.py), read back by read_plan
(solver/io/plan_file.py) as a typed, frozen ``PlanFile`` whose ``to_dict()`` is the file's data exactly."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import pytest

import solver
from solver import plan_writer
from solver.io import plan_file
from tests.helpers import SCENARIOS, STRICT


def test_round_trip_of_a_plan_file(tmp_path: Path) -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json"), tol=STRICT)
    text = p.to_json()
    assert json.loads(text) == json.loads(plan_writer.plan_to_json(p)) == json.loads(json.dumps(p.to_dict()))
    f = tmp_path / "p.plan.json"
    f.write_text(text)
    back = solver.read_plan(f)
    assert isinstance(back, solver.PlanFile)
    assert json.dumps(back.to_dict(), indent=2, allow_nan=False) == text  # the file's data, byte for byte
    assert back.status is solver.PlanStatus.STABLE and back.stable
    assert back.best == p.best and back.best.modes == (solver.Mode.FORCE, solver.Mode.POSITION)
    assert back.equivalent == p.equivalent
    assert back.method == "fast" and back.search == "pruned" and back.best_index == p.best_index
    assert [c.modes for c in back.combinations] == [c.modes for c in p.combinations]
    assert [c.internal_force for c in back.combinations] == [c.internal_force for c in p.combinations]
    assert [c.stability for c in back.combinations] == [c.stability for c in p.combinations]
    assert [c.f_com for c in back.combinations] == [c.f_com for c in p.combinations]
    assert [c.pruned for c in back.combinations] == [c.pruned for c in p.combinations]
    again = solver.plan(back.scenario, tol=STRICT)
    assert again.best == back.best


def test_a_plan_file_is_frozen_and_its_data_cannot_be_changed_through_it() -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json"), tol=STRICT)
    data = p.to_dict()
    back = solver.read_plan(data)
    data["best"]["modes"] = ["position", "position"]  # the caller's dict: read_plan kept its own copy
    out = back.to_dict()
    out["status"] = "no-stable-mode"  # a copy: the plan file stays as read
    assert back.to_dict() == p.to_dict()
    with pytest.raises(dataclasses.FrozenInstanceError):
        back.status = solver.PlanStatus.TIME_LIMIT  # type: ignore[misc]


@pytest.mark.parametrize("exhaustive", [False, True])
@pytest.mark.parametrize("name", ["ex1-push", "ex2-pinch", "ex3-pinch-x"])
def test_every_combination_reads_back_as_written(name: str, exhaustive: bool) -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json"), tol=STRICT, exhaustive=exhaustive)
    back = solver.read_plan(json.loads(p.to_json()))
    assert back.to_dict() == json.loads(p.to_json())
    assert back.search == ("exhaustive" if exhaustive else "pruned")
    for c, r in zip(p.combinations, back.combinations, strict=True):
        assert (r.modes, r.internal_force, r.stability, r.f_com, r.pruned) == (
            c.modes,
            c.internal_force,
            c.stability,
            c.f_com,
            c.pruned,
        )


def test_an_unbounded_stability_reads_back_as_infinity() -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json"), tol=STRICT)
    d = p.to_dict()
    d["combinations"][0].update(stability=None, stability_unbounded=True)
    back = solver.read_plan(d)
    assert back.combinations[0].stability == math.inf
    assert back.to_dict()["combinations"][0]["stability"] is None


def test_a_compact_plan_lists_each_combinations_index() -> None:
    data = {
        "format": "graspless-scenario/1",
        "object": {"shape": {"box": [1.0, 1.0, 1.0]}, "mass": 1.0},
        "environment": {"floor": {"mu": 0.5}},
        "fingers": [{"point": [0.5, 0.0, 0.0], "mu": 0.5, "f_max": 10.0}] * 3,
    }
    p = solver.plan(solver.load_scenario(data), tol=STRICT, all_combinations=False)
    back = solver.read_plan(p.to_dict())
    assert [c.index for c in back.combinations] == [c.index for c in p.combinations]
    assert all(c.index is not None for c in back.combinations)


GOOD: dict[str, Any] = solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json")).to_dict()


def _bad(path: str, value: Any) -> dict[str, Any]:
    """GOOD with the value at ``path`` (dots and [i]) replaced."""
    d = json.loads(json.dumps(GOOD))
    keys = [int(k) if k.isdigit() else k for k in path.replace("[", ".").replace("]", "").split(".")]
    target = d
    for k in keys[:-1]:
        target = target[k]
    target[keys[-1]] = value
    return d


@pytest.mark.parametrize(
    ("path", "value", "key"),
    [
        ("status", "wobbly", "status"),
        ("best", [], "best"),
        ("best.modes[1]", "pushy", "best.modes[1]"),
        ("best.f_com", [1.0], "best.f_com"),
        ("best.f_com[0]", "six", "best.f_com[0]"),
        ("best.stability", True, "best.stability"),
        ("equivalent", {}, "equivalent"),
        ("combinations[2].internal_force", "no", "combinations[2].internal_force"),
        ("combinations[3].pruned", {"superset_of": "one"}, "combinations[3].pruned.superset_of"),
        ("combinations[0].stability_lp", 3, "combinations[0].stability_lp"),
        ("solver.best_index", "1", "solver.best_index"),
        ("solver", [], "solver"),
    ],
)
def test_a_wrong_type_names_its_key(path: str, value: Any, key: str) -> None:
    with pytest.raises(solver.PlanFormatError) as info:
        solver.read_plan(_bad(path, value))
    assert info.value.key == key, str(info.value)


@pytest.mark.parametrize(
    ("content", "key"),
    [
        ("[1, 2]", "file"),
        ("{not json", "file"),
        ('{"format": "graspless-plan/0"}', "format"),
        (
            '{"format": "graspless-plan/1", "scenario": {}, "status": "stable", "best": {}, "equivalent": []}',
            "combinations",
        ),
        (
            '{"format": "graspless-plan/1", "scenario": {"format": "x"}, "status": "stable", "best": {}, '
            '"equivalent": [], "combinations": []}',
            "scenario.format",
        ),
    ],
)
def test_bad_plan_files_name_the_key(tmp_path: Path, content: str, key: str) -> None:
    f = tmp_path / "bad.plan.json"
    f.write_text(content)
    with pytest.raises(solver.PlanFormatError) as info:
        solver.read_plan(f)
    assert info.value.key == key, str(info.value)


def test_unbounded_stability_is_null_and_flagged() -> None:
    c = solver.Choice((solver.Mode.FORCE,), (1.0,), float("inf"))
    assert c.to_dict() == {"modes": ["force"], "f_com": [1.0], "stability": None, "stability_unbounded": True}
    assert plan_file.number(-0.0) == 0.0 and str(plan_file.number(-0.0)) == "0.0"
