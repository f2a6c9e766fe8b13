"""``graspless task`` end to end: a planned manipulation written with its picture, an unreachable one written
with its reason, bad input refused with nothing written; ``--help`` loads nothing heavy; and the task room
is imported by no other part of the solver."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli.main import main
from tests.helpers import ROOT
from tests.schemas import validate
from tests.task_cases import EXTRA, TASKS

HEAVY = ("numpy", "scipy", "trimesh", "highspy", "osqp", "viser", "dask", "distributed", "plotly", "tqdm")


def test_a_planned_task_is_written_with_its_picture(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, plot = tmp_path / "out" / "m.json", tmp_path / "m.html"
    rc = main(["task", str(TASKS / "ex1-slide.json"), "-o", str(out), "--plot", str(plot)])
    assert rc == 0
    doc = json.loads(out.read_text())
    validate(doc, "manipulation")
    assert doc["status"] == "planned" and [s["kind"] for s in doc["steps"]] == ["slide"]
    html = plot.read_text()
    assert "plotly" in html.lower() and "finger, position control" in html
    err = capsys.readouterr().err
    assert "planned, 1 primitives, 0 regrasps" in err and str(out) in err


def test_an_unreachable_task_is_written_with_its_reason_and_exit_status_1(tmp_path: Path) -> None:
    task, out = tmp_path / "heavy.json", tmp_path / "m.json"
    task.write_text(json.dumps(EXTRA["too-heavy"]))
    assert main(["task", str(task), "-o", str(out), "-q"]) == 1
    doc = json.loads(out.read_text())
    validate(doc, "manipulation")
    assert doc["status"] == "unreachable" and doc["steps"] == [] and doc["totals"] is None
    assert "no placement of the fingers holds the tumble" in doc["reason"]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--plot", "m.svg"], "--plot m.svg: the file must end in .html or .png"),
        (["--workers", "-1"], "--workers: must be 0 or more"),
    ],
)
def test_bad_options_exit_2_and_write_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], words: str
) -> None:
    out = tmp_path / "m.json"
    assert main(["task", str(TASKS / "ex1-slide.json"), "-o", str(out), "-q", *args]) == 2
    assert not out.exists() and words in capsys.readouterr().err


def test_a_bad_task_exits_2_naming_the_key_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = json.loads((TASKS / "ex1-slide.json").read_text())
    data["goal"]["face"] = 9
    data["scenario"] = str((TASKS / data["scenario"]).resolve())
    task, out = tmp_path / "t.json", tmp_path / "m.json"
    task.write_text(json.dumps(data))
    assert main(["task", str(task), "-o", str(out)]) == 2
    assert not out.exists()
    assert "goal.face: must be a face the object can rest on" in capsys.readouterr().err


def test_the_output_may_not_be_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["task", str(TASKS / "ex1-slide.json"), "-o", str(tmp_path), "-q"]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_the_command_as_typed_writes_the_file(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    r = subprocess.run(
        [sys.executable, "-m", "app", "task", str(TASKS / "ex1-slide.json"), "-o", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["status"] == "planned"
    assert "plan" in r.stderr  # the progress counter and the summary go to stderr


def test_task_help_imports_nothing_heavy() -> None:
    code = (
        "from app.cli import main\ntry:\n    main(['task', '--help'])\nexcept SystemExit:\n    pass\n"
        "import json, sys\nprint('MODULES ' + json.dumps(sorted(sys.modules)))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    mods = set(json.loads(r.stdout.split("MODULES ")[-1]))
    assert not {m.split(".")[0] for m in mods} & set(HEAVY)
    assert "graspless-task/1" in r.stdout


def test_the_task_room_is_imported_by_no_other_part_of_the_solver() -> None:
    offenders = []
    for path in (ROOT / "solver").rglob("*.py"):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("solver/task/") or rel == "solver/__init__.py":  # the package's lazy table names it
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{rel}: {n}" for n in names if n == "solver.task" or n.startswith("solver.task.")]
    assert offenders == []


def test_a_sample_written_by_graspless_task_is_re_solved_by_graspless_solve(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    assert main(["task", str(TASKS / "ex1-turn.json"), "-o", str(out), "-q"]) == 0
    doc = json.loads(out.read_text())
    sample = doc["steps"][0]["samples"][-1]
    scenario, plan = tmp_path / "sample.json", tmp_path / "sample.plan.json"
    scenario.write_text(json.dumps(sample["scenario"]))
    assert main(["solve", str(scenario), "-o", str(plan), "--exhaustive", "-q"]) == 0
    combos = json.loads(plan.read_text())["combinations"]
    (same,) = [c for c in combos if c["modes"] == sample["modes"]]
    assert same["stability"] == pytest.approx(sample["stability"], rel=1e-9)
    assert same["stability"] >= doc["task_file"]["min_stability"]
