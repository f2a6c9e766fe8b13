"""The CLI and the face a fingertip cannot reach: solve names the finger, map and place leave the face out."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tests.helpers import ROOT, SCENARIOS
from tests.schemas import validate


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_solve_of_a_finger_on_the_floor_face_says_so(tmp_path: Path) -> None:
    data = json.loads((SCENARIOS / "ex1-pinch.json").read_text())
    data["fingers"][0] = {"point": [0.3, 0.2, -0.5]}  # on the face lying on the floor
    src = tmp_path / "under.json"
    src.write_text(json.dumps(data))
    out = tmp_path / "under.plan.json"
    r = run("solve", str(src), "-o", str(out))
    assert r.returncode == 0, r.stderr
    plan = json.loads(out.read_text())
    validate(plan, "plan")
    assert [(u["finger"], u["faces"]) for u in plan["unreachable_fingers"]] == [(0, [2])]
    assert "finger 0 unreachable: on face 2" in r.stdout + r.stderr


def test_map_takes_allow_faces_and_never_offers_the_floor_face(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    r = run("map", "ex1-pinch", "--finger", "0", "--samples", "60", "--allow-faces", "2,3", "-o", str(out), "-q")
    assert r.returncode == 0, r.stderr
    faces = {p["face"] for p in json.loads(out.read_text())["points"]}
    assert faces == {3}
    r = run("map", "ex1-pinch", "--finger", "0", "--samples", "60", "--allow-faces", "2", "-o", str(out), "-q")
    assert r.returncode == 2 and "--allow-faces" in r.stderr and "environment" in r.stderr


def test_place_refuses_faces_that_all_lie_on_the_floor(tmp_path: Path) -> None:
    r = run(
        "place", "ex1-pinch", "--fingers", "0", "--allow-faces", "2", "--budget", "20", "-o", str(tmp_path / "p.json")
    )
    assert r.returncode == 2 and "--allow-faces" in r.stderr and "environment" in r.stderr
    assert not (tmp_path / "p.json").exists()
