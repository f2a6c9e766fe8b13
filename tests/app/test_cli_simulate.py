"""``graspless simulate`` end to end, in this process: the result file follows its schema, a plan file is executed,
and bad input exits 2 naming the key with nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from app.cli.main import main
from tests.helpers import SCENARIOS, asset
from tests.schemas import validate

PINCH = str(SCENARIOS / "ex1-pinch.json")


def simulate(*args: str) -> int:
    return main(["simulate", *args])


def test_simulate_writes_a_valid_result_with_a_study_and_a_plot(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out, plot = tmp_path / "sim.json", tmp_path / "sim.html"
    code = simulate(
        PINCH, "--disturbances", "2", "--seconds", "0.5", "--workers", "0", "-o", str(out), "--plot", str(plot)
    )
    assert code == 0
    data = json.loads(out.read_text())
    validate(data, "simulation")
    assert data["scenario"] == "ex1-pinch" and data["plan_status"] == "stable"
    run = data["runs"][0]
    assert run["modes"] == ["force", "position"] and run["success"]
    assert run["disturbance"]["directions"] == 2 and len(run["disturbance"]["thresholds"]) == 2
    assert run["stability"] == pytest.approx(2.372, abs=1e-3)
    assert len(data["runs"]) == 5  # the executed one, then the four combinations with the offset
    assert {tuple(r["modes"]) for r in data["runs"][1:]} == {
        ("position", "position"),
        ("force", "position"),
        ("position", "force"),
        ("force", "force"),
    }
    assert all(r["calibration_offset"] == 0.001 for r in data["runs"][1:])
    assert "rollout" in run and len(run["rollout"]["times"]) > 10
    html = plot.read_text()
    assert "<html>" in html[:200] and "plotly" in html.lower()
    assert "wrote" in capsys.readouterr().out


def test_simulate_executes_a_plan_files_best(tmp_path: Path) -> None:
    assert main(["solve", PINCH, "-o", str(tmp_path / "p.json"), "-q"]) == 0
    plan = json.loads((tmp_path / "p.json").read_text())
    plan["best"] = {"modes": ["position", "force"], "f_com": [None, 5.0], "stability": None}
    (tmp_path / "p.json").write_text(json.dumps(plan))
    out = tmp_path / "sim.json"
    assert simulate(PINCH, "--plan", str(tmp_path / "p.json"), "--seconds", "0.5", "--no-compare", "-o", str(out)) == 0
    data = json.loads(out.read_text())
    run = data["runs"][0]
    assert run["modes"] == ["position", "force"] and run["f_com"] == [None, 5.0] and len(data["runs"]) == 1
    assert run["stability"] is not None and run["stability"] < 2.372  # z at these commands, below the optimum


def plan_with(tmp_path: Path, change) -> str:
    scenario = asset("ex1-pinch")
    assert main(["solve", PINCH, "-o", str(tmp_path / "p.json"), "-q"]) == 0
    plan = json.loads((tmp_path / "p.json").read_text())
    change(plan, scenario)
    (tmp_path / "p.json").write_text(json.dumps(plan))
    return str(tmp_path / "p.json")


def three_fingers(plan: dict, scenario: dict) -> None:
    plan["scenario"]["fingers"].append({"point": [1, 0, 0]})


def off_the_surface(plan: dict, scenario: dict) -> None:
    plan["scenario"]["fingers"][0]["point"] = [0, 1.3, 0]


def moved(plan: dict, scenario: dict) -> None:
    plan["scenario"]["fingers"][0]["point"] = [0.5, 1, 0]


def too_strong(plan: dict, scenario: dict) -> None:
    plan["best"]["f_com"] = [12.0, None]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (three_fingers, "--plan plan.scenario.fingers: the plan has 3 fingers, the scenario 2"),
        (off_the_surface, "--plan plan.scenario.fingers[0].point: 0.3 m off the object's surface"),
        (moved, "--plan plan.scenario.fingers[0].point[0]: differs from the scenario's"),
        (too_strong, "--plan plan.best.f_com[0]: must be a force in (0, f_max = 10] N"),
    ],
    ids=["finger count", "off the surface", "another point", "beyond f_max"],
)
def test_a_plan_of_another_scenario_is_refused_and_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture, change, message: str
) -> None:
    path = plan_with(tmp_path, change)
    out = tmp_path / "sim.json"
    assert simulate(PINCH, "--plan", path, "-o", str(out)) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_scenario_mujoco_cannot_hold_is_refused_naming_the_key(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    data = asset("ex1-pinch")
    data["object"]["inertia"] = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 1.0]]
    (tmp_path / "s.json").write_text(json.dumps(data))
    out = tmp_path / "sim.json"
    assert simulate(str(tmp_path / "s.json"), "-o", str(out)) == 2
    err = capsys.readouterr().err
    assert "object.inertia: its principal moments" in err and "MuJoCo refuses" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--combination", "F"], "--combination: needs one mode per finger (2), got 1"),
        (["--combination", "F,X"], "--combination[1]: must be position (P) or force (F)"),
        (["--disturbances", "-1"], "--disturbances: must be a whole number from 0 to 1000"),
        (["--seconds", "0"], "--seconds: must be from 0.1 to 60 seconds"),
        (["--plot", "x.pdf"], "--plot: must end in .html or .png"),
        (["--workers", "-2"], "--workers: must be 0 or more"),
    ],
)
def test_bad_options_exit_2_with_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str], message: str
) -> None:
    out = tmp_path / "sim.json"
    assert simulate(PINCH, *args, "-o", str(out)) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_combination_asked_for_is_executed_with_problem_5s_commands(tmp_path: Path) -> None:
    out = tmp_path / "sim.json"
    assert simulate(PINCH, "--combination", "P,F", "--seconds", "0.5", "--no-compare", "-o", str(out)) == 0
    run = json.loads(out.read_text())["runs"][0]
    assert run["modes"] == ["position", "force"] and run["f_com"][1] == pytest.approx(6.48, abs=0.01)
    assert run["stability"] == pytest.approx(2.372, abs=1e-3)


def test_a_study_on_a_dask_worker_gives_what_this_process_gives(tmp_path: Path) -> None:
    """The runs go through the project's executor: on a local cluster the result is the same, number for number."""
    here, there = tmp_path / "here.json", tmp_path / "there.json"
    common = ["--disturbances", "2", "--seconds", "0.3", "--no-compare", "-q"]
    assert simulate(PINCH, *common, "--workers", "0", "-o", str(here)) == 0
    assert simulate(PINCH, *common, "--workers", "1", "-o", str(there)) == 0
    a, b = json.loads(here.read_text()), json.loads(there.read_text())
    a.pop("wall_seconds")
    b.pop("wall_seconds")
    assert a == b
