"""The plan file (solver/io/plan_file.py): written by Plan.to_dict/to_json, read back by read_plan."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import solver
from solver.io import plan_file
from tests.helpers import SCENARIOS, STRICT


def test_round_trip_of_a_plan_file(tmp_path: Path) -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json"), tol=STRICT)
    text = p.to_json()
    assert json.loads(text) == json.loads(plan_file.plan_to_json(p)) == json.loads(json.dumps(p.to_dict()))
    f = tmp_path / "p.plan.json"
    f.write_text(text)
    d = solver.read_plan(f)
    assert d["format"] == solver.PLAN_FORMAT == "graspless-plan/1"
    assert d["best"] == p.best.to_dict() and d["best"]["modes"] == ["force", "position"]
    again = solver.plan(solver.load_scenario(d["scenario"]), tol=STRICT)
    assert again.best.to_dict() == p.best.to_dict()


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
