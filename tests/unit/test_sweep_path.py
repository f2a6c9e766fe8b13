"""A sweep is a path: its samples read from one shape, and warm starts along it that keep every answer."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from app.cli.main import main
from solver.io.scenario import load_scenario, load_varied
from solver.studies.sweep import Sweep, SweepResult, read_sweep, solve_path, solve_sample, sweep
from solver.tolerances import DEFAULT
from tests.helpers import ROOT, SCENARIOS

SWEEPS = ROOT / "assets" / "sweeps"
#: The shipped sweeps at their own sample counts: the tumble (61) and the pinch finger's slide (41).
CASES = {"tumble": ("ex2-tumble.json", "ex2-pinch.json"), "slide": ("ex1-pinch-slide.json", "ex1-pinch.json")}


def shipped(name: str) -> Sweep:
    sweep_file, scenario = CASES[name]
    d = json.loads((SWEEPS / sweep_file).read_text())
    d["scenario"] = str(SCENARIOS / scenario)
    return read_sweep(d)


@pytest.fixture(scope="module", params=sorted(CASES))
def cold(request: pytest.FixtureRequest) -> SweepResult:
    return sweep(shipped(request.param))


def test_a_varied_sample_reads_as_load_scenario_reads_it(cold: SweepResult) -> None:
    sw = cold.sweep
    base = str(sw.base_dir)
    for k in range(sw.samples):
        a = load_scenario(sw.scenario_data(k), base_dir=base)
        b = load_varied(sw.scenario_data(k), base_dir=base)
        assert a.to_dict() == b.to_dict()
        assert np.array_equal(a.rotation, b.rotation)
        assert [(e.point.tolist(), e.normal.tolist(), e.mu) for e in a.env] == [
            (e.point.tolist(), e.normal.tolist(), e.mu) for e in b.env
        ]
        for fa, fb in zip(a.fingers, b.fingers, strict=True):
            assert np.array_equal(fa.point, fb.point) and np.array_equal(fa.normal, fb.normal)


@pytest.mark.parametrize("fingers_only", [False, True])
def test_a_chunk_along_the_path_answers_each_sample_as_alone(fingers_only: bool) -> None:
    sw = shipped("slide")
    chunk = [(k, sw.scenario_data(k)) for k in range(0, 40, 8)]
    chunk[2][1]["fingers"][0]["point"] = [0.0, 1.4, 0.0]  # off the surface: a section check, never skipped
    out = solve_path((chunk, str(sw.base_dir), DEFAULT, False, fingers_only))
    assert [type(r).__name__ for r in out] == ["SampleResult"] * 2 + ["_Invalid"] + ["SampleResult"] * 2
    assert out[2].key == "fingers[0].point" and "off the object's surface" in out[2].reason
    for r in out[:2] + out[3:]:
        assert r == solve_sample(sw.scenario(r.index), r.index)  # f_com and z to the last bit


@pytest.mark.parametrize("chunk", [16, 1_000])
def test_warm_along_the_path_equals_the_cold_sweep_sample_by_sample(cold: SweepResult, chunk: int) -> None:
    warm = sweep(cold.sweep, warm=True, chunk=chunk)
    assert len(warm.samples) == len(cold.samples)
    for w, c in zip(warm.samples, cold.samples, strict=True):
        assert (w.index, w.status, w.best.modes) == (c.index, c.status, c.best.modes)
        assert [a.modes for a in w.admissible] == [a.modes for a in c.admissible]
        for x, y in zip(w.admissible, c.admissible, strict=True):
            assert (x.stability is None) == (y.stability is None)
            if x.stability is not None and y.stability is not None:
                assert x.stability == pytest.approx(y.stability, rel=1e-9, abs=1e-12)
    assert [s is None or s.modes for s in warm.scheduled] == [s is None or s.modes for s in cold.scheduled]
    assert (warm.status, warm.switches, warm.best_switches) == (cold.status, cold.switches, cold.best_switches)


def test_cli_warm_writes_the_cold_schedules_modes(tmp_path: Path) -> None:
    d = json.loads((SWEEPS / "ex2-tumble.json").read_text())
    d["scenario"] = str(SCENARIOS / "ex2-pinch.json")
    d["samples"] = 21
    src = tmp_path / "tumble.json"
    src.write_text(json.dumps(d))
    for flags, name in (([], "cold.json"), (["--warm"], "warm.json")):
        assert main(["sweep", str(src), "-o", str(tmp_path / name), "-q", "--workers", "0", *flags]) == 0
    cold, warm = (json.loads((tmp_path / n).read_text()) for n in ("cold.json", "warm.json"))
    assert [s["status"] for s in warm["samples"]] == [s["status"] for s in cold["samples"]]
    assert [s["best"]["modes"] for s in warm["samples"]] == [s["best"]["modes"] for s in cold["samples"]]
    assert [s["scheduled"] and s["scheduled"]["modes"] for s in warm["samples"]] == [
        s["scheduled"] and s["scheduled"]["modes"] for s in cold["samples"]
    ]
    assert (warm["status"], warm["switches"]) == (cold["status"], cold["switches"])
