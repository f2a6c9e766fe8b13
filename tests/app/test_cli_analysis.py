"""``graspless solve --analyse`` and ``--objective min-force``: the keys in the file, the errors (exit 2,
nothing written)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT, SCENARIOS


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_analyse_writes_the_plan_analysis_keys(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    r = run("solve", str(SCENARIOS / "ex1-pinch.json"), "--analyse", "--band-fraction", "0.2", "-o", str(out))
    assert r.returncode == 0, r.stderr
    best = json.loads(out.read_text())["best"]
    assert best["band_fraction"] == 0.2
    low, high = best["f_com_band"][0]
    assert low < best["f_com"][0] < high and best["f_com_band"][1] is None
    lo, up = best["stability_bracket"]
    assert best["stability"] <= lo * (1 + 1e-9) and lo <= up
    assert "command band" in r.stdout and "true stability in" in r.stdout


def test_min_force_writes_the_objective(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    r = run(
        "solve", str(SCENARIOS / "ex1-drag.json"), "--objective", "min-force", "--min-stability", "1", "-o", str(out)
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["objective"] == {"kind": "min-force", "min_stability": 1.0}
    assert d["best"]["stability"] >= 1.0 - 1e-9


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--objective", "min-force"], "--min-stability"),
        (["--objective", "min-force", "--min-stability", "-1"], "--min-stability"),
        (["--min-stability", "1"], "--min-stability"),
        (["--analyse", "--band-fraction", "1.5"], "--band-fraction"),
        (["--analyse", "--bracket-seconds", "nan"], "--bracket-seconds"),
    ],
)
def test_bad_options_name_the_option_and_write_nothing(tmp_path: Path, args: list[str], option: str) -> None:
    out = tmp_path / "p.json"
    r = run("solve", str(SCENARIOS / "ex1-pinch.json"), *args, "-o", str(out))
    assert r.returncode == 2
    assert option in r.stderr
    assert not out.exists()
