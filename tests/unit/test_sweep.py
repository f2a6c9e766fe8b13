"""Sweeps: reading graspless-sweep/1, every sample equal to solver.plan, the schedule, the CLI's errors."""

from __future__ import annotations

import copy
import json
import math
import random
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
from app.cli.main import main
from solver.studies import sweep_plot
from solver.studies.executor import Executor
from solver.studies.sweep import (
    SweepError,
    SweepResult,
    get_path,
    make_schedule,
    parse_key,
    read_sweep,
    solve_sample,
    sweep,
)
from tests.helpers import ROOT, SCENARIOS

SWEEPS = ROOT / "assets" / "sweeps"


def slide(samples: int = 9, **extra: Any) -> dict[str, Any]:
    """The pinch finger sliding across its face (assets/sweeps/ex1-pinch-slide.json), fewer samples."""
    d = json.loads((SWEEPS / "ex1-pinch-slide.json").read_text())
    d["scenario"] = str(SCENARIOS / "ex1-pinch.json")
    d["samples"] = samples
    d.update(extra)
    return d


@pytest.fixture(scope="module")
def slide_result() -> SweepResult:
    return sweep(read_sweep(slide(9)))


# ------------------------------------------------------------------ reading


def test_key_paths() -> None:
    assert parse_key("fingers[0].point", "k") == ("fingers", 0, "point")
    assert parse_key("pose.rotation.angle_deg", "k") == ("pose", "rotation", "angle_deg")
    assert get_path({"a": [{"b": 3}]}, ("a", 0, "b")) == 3
    for bad in ("", "a..b", "a[x]", "0a", "a[0", 3):
        with pytest.raises(SweepError) as e:
            parse_key(bad, "vary[0].key")
        assert e.value.key == "vary[0].key"


def test_interpolation_and_values() -> None:
    sw = read_sweep(slide(5))
    assert [sw.t(k) for k in range(5)] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert sw.values(2) == {"fingers[0].point": [0.0, 1.0, 0.0]}
    assert sw.scenario_data(4)["fingers"][0]["point"] == [0.9, 1.0, 0.4]
    listed = read_sweep(slide(3, vary=[{"key": "finger_defaults.mu", "values": [0.3, 0.5, 0.7]}]))
    # a default varied: every finger without its own mu follows it
    assert [f.mu for f in listed.scenario(2).fingers] == [0.7, 0.7]
    tumble = read_sweep(SWEEPS / "ex2-tumble.json")
    assert tumble.samples == 61 and tumble.values(30) == {"pose.rotation.angle_deg": 30.0}
    assert tumble.min_stability == 0.2 and tumble.min_fraction == 0.8


@pytest.mark.parametrize(
    ("change", "key", "words"),
    [
        ({"vary": [{"key": "fingers[0].pointy", "from": [0, 1, 0], "to": [0, 1, 0]}]}, "vary[0].key", "not a key"),
        ({"vary": [{"key": "fingers[5].point", "from": [0, 1, 0], "to": [0, 1, 0]}]}, "vary[0].key", "not a key"),
        ({"vary": [{"key": "fingers[0].point", "values": [[0, 1, 0]] * 3}]}, "vary[0].values", "samples = 9"),
        ({"vary": [{"key": "fingers[0].point", "from": [0, 1], "to": [0, 1, 0]}]}, "vary[0].from", "3 numbers"),
        ({"vary": [{"key": "gravity", "from": 9.8, "to": [1, 2]}]}, "vary[0].to", "finite number"),
        ({"vary": [{"key": "name", "values": ["a"] * 9}]}, "vary[0].values[0]", "not a number"),
        ({"vary": [{"key": "gravity", "from": 1}]}, "vary[0]", "from and to"),
        (
            {"vary": [{"key": "gravity", "from": 1, "to": 2}, {"key": "gravity", "from": 1, "to": 2}]},
            "vary[1].key",
            "twice",
        ),
        ({"vary": []}, "vary", "1 to"),
        ({"samples": 1}, "samples", "from 2 to 10000"),
        ({"samples": 10001}, "samples", "from 2 to 10000"),
        ({"samples": 2.5}, "samples", "integer"),
        ({"samples": True}, "samples", "integer"),
        ({"format": "graspless-sweep/2"}, "format", "graspless-sweep/1"),
        ({"schedule": {"min_fraction": 1.5}}, "schedule.min_fraction", "from 0 to 1"),
        ({"schedule": {"min_stability": -1}}, "schedule.min_stability", "0 or more"),
        ({"scenario": {"format": "graspless-scenario/1"}}, "scenario.object", ""),
    ],
)
def test_bad_sweeps_name_the_key(change: dict[str, Any], key: str, words: str) -> None:
    with pytest.raises(SweepError) as e:
        read_sweep({**slide(9), **change})
    assert e.value.key == key, str(e.value)
    assert words in str(e.value)


def test_a_finger_leaving_the_surface_names_the_key_and_the_sample() -> None:
    d = slide(
        4,
        vary=[
            {"key": "gravity", "from": 9.8, "to": 9.8},
            {"key": "fingers[0].point", "values": [[0, 1, 0], [0.5, 1, 0], [0, 1.2, 0], [0, 1.3, 0]]},
        ],
    )
    with pytest.raises(SweepError) as e:
        sweep(read_sweep(d))
    assert e.value.key == "vary[1]" and e.value.sample == 2
    assert str(e.value).startswith("vary[1] at sample 2: fingers[0].point 0.2 m off the object's surface")


# ------------------------------------------------------------------ solving


def _same_as_plan(res: Any, scenario: solver.Scenario) -> None:
    p = solver.plan(scenario, exhaustive=True)
    assert res.status is p.status
    assert res.best.modes == p.best.modes
    assert res.best.stability == (p.best.stability if p.stable else None)
    adm = [c for c in p.combinations if not c.internal_force]
    assert [a.modes for a in res.admissible] == [c.modes for c in adm]
    assert [a.stability for a in res.admissible] == [c.stability for c in adm]
    assert [a.f_com for a in res.admissible] == [c.f_com for c in adm]


def test_every_sample_equals_solver_plan_in_any_order(slide_result: SweepResult) -> None:
    sw = slide_result.sweep
    for k in range(sw.samples):
        _same_as_plan(slide_result.samples[k], sw.scenario(k))
    order = list(range(sw.samples))
    random.Random(17).shuffle(order)
    for k in order:  # solved alone, in another order: the same answers
        assert solve_sample(sw.scenario(k), k) == slide_result.samples[k]
    # chunks of another size through the executor, in this process: the same again
    with Executor(workers=0) as ex:
        again = sweep(sw, executor=ex, chunk=3)
    assert again.samples == slide_result.samples
    assert again.to_dict() == slide_result.to_dict()


def test_warm_starts_along_the_path_keep_the_stabilities(slide_result: SweepResult) -> None:
    warm = sweep(slide_result.sweep, warm=True)
    for a, b in zip(warm.samples, slide_result.samples):
        assert a.status is b.status and a.best.modes == b.best.modes
        for x, y in zip(a.admissible, b.admissible):
            assert x.modes == y.modes
            assert (x.stability is None) == (y.stability is None)
            if x.stability is not None and y.stability is not None:
                assert x.stability == pytest.approx(y.stability, rel=1e-9, abs=1e-12)


def test_slide_schedule_known_answer(slide_result: SweepResult) -> None:
    r = slide_result
    assert r.status == "gaps"  # the finger's first sample, near the corner, has no stable combination
    assert r.scheduled[0] is None
    assert r.switches <= r.best_switches
    d = r.to_dict()
    assert d["format"] == "graspless-schedule/1" and d["status"] == "gaps"
    assert d["sweep"]["scenario"]["format"] == "graspless-scenario/1"  # embedded: the file stands alone
    assert len(d["samples"]) == 9 and d["samples"][0]["scheduled"] is None
    json.dumps(d, allow_nan=False)


def test_tumble_known_answer() -> None:
    d = json.loads((SWEEPS / "ex2-tumble.json").read_text())
    d["scenario"] = str(SCENARIOS / "ex2-pinch.json")
    d["samples"] = 13  # every 5 degrees
    r = sweep(read_sweep(d))
    assert r.samples[0].status is solver.PlanStatus.NO_STABLE_MODE  # upright: the pinch cannot hold it
    k30 = 6
    assert r.samples[k30].best.stability == pytest.approx(2.5496, abs=1e-3)  # the paper's Example 2 at 30 deg
    assert r.status == "gaps" and r.switches == 0
    modes = {c.modes for c in r.scheduled if c is not None}
    assert modes == {(solver.Mode.FORCE, solver.Mode.POSITION)}


@settings(max_examples=40, deadline=None)
@given(zmin=st.sampled_from([0.0, 0.5, 1.0, 2.0, 10.0]) | st.floats(0, 3), frac=st.floats(0, 1))
def test_schedule_never_below_threshold_and_never_more_switches(
    slide_result: SweepResult, zmin: float, frac: float
) -> None:
    sw = copy.copy(slide_result.sweep)
    object.__setattr__(sw, "min_stability", zmin)
    object.__setattr__(sw, "min_fraction", frac)
    r = make_schedule(sw, slide_result.samples)
    assert r.switches <= r.best_switches
    for k, c in enumerate(r.scheduled):
        thr = r.thresholds[k]
        if c is None:
            assert thr is None or all(
                a.stability is None or a.stability < thr or a.stability <= 1e-9 for a in r.samples[k].admissible
            )
            continue
        assert thr is not None and c.stability is not None
        assert c.stability >= thr and c.stability >= zmin
        best = r.samples[k].best.stability
        assert best is not None and c.stability >= frac * best
        assert c in r.samples[k].admissible


# ------------------------------------------------------------------ plot and CLI


def test_plot_html(slide_result: SweepResult, tmp_path: Path) -> None:
    fig = sweep_plot.figure(slide_result)
    names = [t.name for t in fig.data]
    assert "per-sample best" in names and any(str(n).startswith("schedule") for n in names)
    assert {"F P", "P F"} <= set(names)
    out = sweep_plot.write(slide_result, tmp_path / "p.html")
    assert "plotly" in out.read_text()[:5_000_000].lower()
    with pytest.raises(ValueError):
        sweep_plot.write(slide_result, tmp_path / "p.svg")


def _cli(tmp_path: Path, data: dict[str, Any], *extra: str) -> tuple[int, list[str]]:
    src = tmp_path / "in" / "s.json"
    src.parent.mkdir(exist_ok=True)
    src.write_text(json.dumps(data))
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    code = main(["sweep", str(src), "-o", str(out / "s.schedule.json"), "--plot", str(out / "s.html"), *extra])
    return code, sorted(p.name for p in out.iterdir())


def test_cli_writes_the_schedule_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, files = _cli(tmp_path, slide(5))
    assert code == 0 and files == ["s.html", "s.schedule.json"]
    d = json.loads((tmp_path / "out" / "s.schedule.json").read_text())
    assert d["format"] == "graspless-schedule/1" and len(d["samples"]) == 5
    assert "sweep" in capsys.readouterr().err  # the progress bar and the summary


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (slide(5, vary=[{"key": "fingers[0].nose", "from": [0, 1, 0], "to": [0, 1, 0]}]), "vary[0].key"),
        (slide(5, vary=[{"key": "fingers[0].point", "values": [[0, 1, 0]] * 4}]), "vary[0].values"),
        (
            slide(3, vary=[{"key": "fingers[0].point", "values": [[0, 1, 0], [0, 1, 0], [0, 1.5, 0]]}]),
            "vary[0] at sample 2: fingers[0].point",
        ),
        (slide(0), "samples"),
        (slide(20000), "samples"),
    ],
)
def test_cli_errors_exit_2_and_write_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], data: dict[str, Any], words: str
) -> None:
    code, files = _cli(tmp_path, data, "-q")
    assert code == 2 and files == []
    assert words in capsys.readouterr().err


def test_cli_bad_plot_name(tmp_path: Path) -> None:
    code, _files = _cli(tmp_path, slide(3))  # fine
    assert code == 0
    src = tmp_path / "in" / "s.json"
    assert main(["sweep", str(src), "-o", str(tmp_path / "x.json"), "--plot", str(tmp_path / "x.svg"), "-q"]) == 2
    assert not (tmp_path / "x.json").exists()


def test_cli_help_stays_light() -> None:
    import subprocess
    import sys

    code = (
        "import sys; from app.cli.main import build_parser; build_parser(); "
        "print('numpy' in sys.modules or 'solver.planning' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "False", r.stderr


def test_unbounded_or_missing_values_are_json_null(slide_result: SweepResult) -> None:
    for row in slide_result.to_dict()["samples"]:
        for a in row["admissible"]:
            assert a["stability"] is None or math.isfinite(a["stability"])


def test_files_match_the_json_schemas(slide_result: SweepResult) -> None:
    from tests.schemas import validate

    for p in sorted(SWEEPS.glob("*.json")):
        validate(json.loads(p.read_text()), "sweep")
    out = slide_result.to_dict()
    validate(out, "schedule")
    validate(out["sweep"], "sweep")
    with pytest.raises(AssertionError, match="samples"):
        validate({**slide(9), "samples": 1}, "sweep")


def test_a_local_dask_cluster_gives_the_same_schedule(slide_result: SweepResult, dask_scheduler: str) -> None:
    with Executor(scheduler=dask_scheduler) as ex:
        r = sweep(slide_result.sweep, executor=ex, chunk=2)
    assert r.samples == slide_result.samples
    assert r.to_dict() == slide_result.to_dict()


@pytest.mark.slow
@pytest.mark.long  # waits for Dask's 20 s connect timeout (tests/unit/test_batch.py checks a short one)
def test_cli_unreachable_scheduler_fails_cleanly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "s.json"
    src.write_text(json.dumps(slide(3)))
    code = main(["sweep", str(src), "-o", str(tmp_path / "o.json"), "-q", "--scheduler", "tcp://127.0.0.1:9"])
    assert code == 1 and not (tmp_path / "o.json").exists()
    assert "graspless sweep:" in capsys.readouterr().err


def test_the_plots_x_axis_names_the_varied_key_in_words() -> None:
    assert sweep_plot.key_words("pose.rotation.angle_deg") == "tilt: rotation angle of the pose [deg]"
    assert sweep_plot.key_words("fingers[1].mu") == "finger 1 \N{GREEK SMALL LETTER MU}"
    assert sweep_plot.key_words("fingers[0].f_max") == "finger 0 f_max [N]"
    assert sweep_plot.key_words("gravity") == "gravity g [m/s²]"
    assert sweep_plot.key_words("some.other[2].key") == "some.other[2].key"  # as it is, rather than wrong
