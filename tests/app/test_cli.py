"""The graspless command: solve to stdout, to a file, to a folder; bad input exits 2 and writes nothing."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import solver
from tests.golden.test_paper_table import TABLE
from tests.golden_plans import differences, golden_path
from tests.helpers import ROOT, SCENARIOS, asset
from tests.schemas import validate


def run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_solve_one_to_stdout() -> None:
    r = run("solve", str(SCENARIOS / "ex1-pinch.json"))
    assert r.returncode == 0, r.stderr
    plan = json.loads(r.stdout)  # stdout holds nothing but the plan
    assert plan["format"] == "graspless-plan/1" and plan["status"] == "stable"
    assert plan["best"]["modes"] == ["force", "position"]
    assert "stability z = 2.37" in r.stderr  # the summary for people
    solver.read_plan(plan)
    validate(plan, "plan")


def test_solve_all_to_folder_reproduces_table(tmp_path: Path) -> None:
    files = sorted(str(p) for p in SCENARIOS.glob("*.json"))
    r = run("solve", *files, "-o", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == sorted(Path(f).name.replace(".json", ".plan.json") for f in files)
    for written in (tmp_path / "out").iterdir():
        validate(json.loads(written.read_text()), "plan")
    assert len(TABLE) == 7
    for name, (modes, alternatives, z, f_com) in TABLE.items():  # every row of the paper's table
        plan = json.loads((tmp_path / "out" / f"{name}.plan.json").read_text())
        assert plan["status"] == "stable", name
        assert tuple(plan["best"]["modes"]) == modes, name
        assert sorted(tuple(e["modes"]) for e in plan["equivalent"]) == sorted(alternatives), name
        assert plan["best"]["stability"] == pytest.approx(z, abs=0.06), name
        assert [f for f in plan["best"]["f_com"] if f is not None] == pytest.approx(f_com, abs=0.3), name
        # and to 1e-6, the golden plan the library gives (tests/golden/)
        assert differences(plan, json.loads(golden_path(name).read_text())) == [], name
    assert "pinching a sliding cuboid" in r.stdout


def test_solve_one_to_file_and_exhaustive(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    r = run("solve", str(SCENARIOS / "ex1-pinch.json"), "-o", str(out), "--exhaustive", "-q")
    assert r.returncode == 0, r.stderr
    plan = json.loads(out.read_text())
    validate(plan, "plan")
    assert plan["solver"]["search"] == "exhaustive"
    assert all("pruned" not in c for c in plan["combinations"])


def test_bad_input_exit_2_nothing_written(tmp_path: Path) -> None:
    bad = asset("ex1-pinch")
    bad["fingers"][1]["point"] = [0, -1.31, 0]
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    shutil.copy(SCENARIOS / "ex1-push.json", tmp_path / "good.json")
    out = tmp_path / "out"
    r = run("solve", str(tmp_path / "good.json"), str(tmp_path / "bad.json"), "-o", str(out))
    assert r.returncode == 2
    assert "fingers[1].point: 0.31 m off the object's surface" in r.stderr
    assert not out.exists()
    r = run("solve", str(tmp_path / "bad.json"), "-o", str(tmp_path / "single.json"))
    assert r.returncode == 2 and not (tmp_path / "single.json").exists()
    r = run("solve", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "not found" in r.stderr
    (tmp_path / "broken.json").write_text("{not json")
    r = run("solve", str(tmp_path / "broken.json"))
    assert r.returncode == 2 and "file: not valid JSON" in r.stderr and r.stdout == ""


def test_several_need_output_folder() -> None:
    r = run("solve", str(SCENARIOS / "ex1-push.json"), str(SCENARIOS / "ex1-pinch.json"))
    assert r.returncode == 2 and "-o DIR" in r.stderr


def test_api_round_trip(tmp_path: Path) -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / "ex2-pinch.json"))
    path = tmp_path / "x.plan.json"
    path.write_text(p.to_json())
    back = solver.read_plan(path)
    validate(back.to_dict(), "plan")
    again = solver.plan(back.scenario)
    assert again.to_dict()["best"] == back.to_dict()["best"]
    assert again.to_dict()["combinations"] == back.to_dict()["combinations"]
    assert again.best == back.best
