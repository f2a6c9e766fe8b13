"""A scenario's keys this version does not know are skipped, and the commands and the planner say which."""

from __future__ import annotations

import json
from pathlib import Path

from app.cli.main import main
from app.state.planner_state import PlannerState
from tests.helpers import ROOT

PINCH = ROOT / "assets" / "scenarios" / "ex1-pinch.json"


def _misspelt(tmp_path: Path) -> Path:
    d = json.loads(PINCH.read_text())
    d["pose"] = {"rotation": {"axis": [0, 1, 0], "angle": 30}}  # angle_deg misspelt
    path = tmp_path / "typo.json"
    path.write_text(json.dumps(d))
    return path


def test_solve_warns_of_a_misspelt_key_and_still_writes_the_plan(tmp_path, capsys):
    src = _misspelt(tmp_path)
    assert main(["solve", str(src), "-o", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and str(src) in err and "pose.rotation.angle" in err, err
    plan = json.loads((tmp_path / "typo.plan.json").read_text())
    assert plan["scenario"]["pose"]["rotation"]["angle"] == 30  # kept, as the format says


def test_solve_of_a_preset_warns_of_nothing(tmp_path, capsys):
    assert main(["solve", str(PINCH), "-o", str(tmp_path)]) == 0
    assert "warning" not in capsys.readouterr().err


def test_map_warns_of_a_misspelt_key(tmp_path, capsys):
    src = _misspelt(tmp_path)
    out = tmp_path / "m.json"
    assert main(["map", str(src), "--finger", "0", "--samples", "20", "--workers", "0", "-q", "-o", str(out)]) == 0
    assert "pose.rotation.angle" in capsys.readouterr().err
    assert out.exists()


def test_an_upload_remembers_its_skipped_keys(tmp_path):
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    st.solve_now()
    st.upload_scenario("typo.json", _misspelt(tmp_path).read_bytes())
    assert st.skipped_keys == ("pose.rotation.angle",)
    st.upload_scenario("fine.json", PINCH.read_bytes())
    assert st.skipped_keys == ()


def test_the_session_says_which_keys_of_an_upload_it_skipped(tmp_path):
    import viser

    from tests.app_harness import connect, fire, running_planner

    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.upload_scenario, viser.UploadedFile("typo.json", _misspelt(tmp_path).read_bytes()))
        assert s.wait_idle(60)
        title, body = s.notifications[-1]
        assert title == "Scenario uploaded, keys skipped" and "'typo.json'" in body, (title, body)
        assert "pose.rotation.angle" in body, body
        c.close()


def test_task_warns_of_a_misspelt_key_of_its_scenario(tmp_path, capsys):
    task = json.loads((ROOT / "assets" / "tasks" / "ex1-slide.json").read_text())
    task["scenario"] = _misspelt(tmp_path).name
    path, out = tmp_path / "t.json", tmp_path / "m.json"
    path.write_text(json.dumps(task))
    assert main(["task", str(path), "-o", str(out), "-q"]) == 0
    assert "scenario.pose.rotation.angle" in capsys.readouterr().err
    assert out.exists()


def test_batch_warns_of_the_files_with_skipped_keys_and_counts_the_rest(tmp_path, capsys):
    from app.cli import batch
    from solver.studies.batch import collect_inputs

    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "fine.json").write_text(PINCH.read_text())
    for i in range(batch.SKIPPED_FILES_SHOWN + 2):
        _misspelt(tmp_path).rename(folder / f"typo{i:02d}.json")
    batch._warn_skipped_keys(collect_inputs([folder]))
    err = capsys.readouterr().err
    assert err.count("pose.rotation.angle") == batch.SKIPPED_FILES_SHOWN and "fine.json" not in err, err
    assert "2 more files hold keys this version does not know" in err, err
