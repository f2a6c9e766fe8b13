"""Where a study runs by default (``solver.studies.where``) and the forked local processes (``Executor(pool=True)``)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

import solver
from app.cli.main import main
from solver.studies.executor import Executor
from solver.studies.stability_map import stability_map
from solver.studies.sweep import sweep
from solver.studies.where import LARGE_SECONDS, SMALL_SECONDS, choose
from tests.helpers import ROOT, SCENARIOS

needs_fork = pytest.mark.skipif(not hasattr(os, "fork"), reason="forked local processes need fork")


def test_the_size_of_the_work_decides() -> None:
    per = 0.001
    small = choose(int(SMALL_SECONDS / per) - 1, per, n_cores=2, fork=True)
    medium = choose(int(SMALL_SECONDS / per) + 10, per, n_cores=2, fork=True)
    large = choose(int(LARGE_SECONDS / per) + 10, per, n_cores=2, fork=True)
    assert (small.kind, small.workers) == ("process", 0)
    assert (medium.kind, medium.workers) == ("pool", 2)
    assert (large.kind, large.workers) == ("cluster", 2)
    assert "too little" in small.line and "pay" in medium.line and "start-up" in large.line
    assert medium.executor().pool and not large.executor().pool and large.executor().workers == 2


def test_the_user_s_options_win() -> None:
    assert choose(10**6, 1.0, scheduler="tcp://h:1").kind == "address"
    assert choose(10**6, 1.0, scheduler="tcp://h:1").executor().scheduler == "tcp://h:1"
    assert choose(10**6, 1.0, workers=0, n_cores=2).kind == "process"
    asked = choose(100, 0.001, workers=3, n_cores=2, fork=True)
    assert (asked.kind, asked.workers) == ("pool", 3) and "asked for" in asked.reason
    assert choose(10**6, 1.0, workers=3, n_cores=2, fork=True).kind == "cluster"  # large: Dask's cluster


def test_one_core_or_no_fork_stays_in_this_process() -> None:
    assert choose(10_000, 0.01, n_cores=1, fork=True).kind == "process"
    assert choose(10_000, 0.01, n_cores=2, fork=False).kind == "process"
    assert choose(10_000, 0.01, workers=2, n_cores=2, fork=False).kind == "cluster"
    assert choose(1, 100.0, n_cores=2, fork=True).kind == "process"


@needs_fork
def test_a_map_on_forked_processes_equals_the_map_in_this_process() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    here = stability_map(sc, 0, samples=150)
    with Executor(workers=2, pool=True) as ex:
        assert ex.distributed and ex.forked and ex.threads == 2
        there = stability_map(sc, 0, samples=150, executor=ex)
        where = {o.worker for o in ex.map(abs, [-1, -2, -3, -4], chunk_size=1)}
    assert here.results == there.results  # every point back in its place, exactly
    assert any(r.stability is not None for r in here.results) and any(r.stability is None for r in here.results)
    assert all(w.startswith("pid:") for w in where) and f"pid:{os.getpid()}" not in where


@needs_fork
def test_a_sweep_on_forked_processes_equals_the_sweep_in_this_process() -> None:
    path = ROOT / "assets" / "sweeps" / "ex2-tumble.json"
    here = sweep(path)
    with Executor(workers=2, pool=True) as ex:
        there = sweep(path, executor=ex, chunk=8)
    assert here.to_dict() == there.to_dict()


@needs_fork
def test_a_failing_item_and_a_dying_process_are_outcomes_not_the_end() -> None:
    with Executor(workers=2, pool=True) as ex:
        outs = sorted(ex.map(_fail_on_two, [1, 2, 3]), key=lambda o: o.index)
        assert [o.value for o in outs] == [1, None, 3] and outs[1].error == "ValueError: two"
        lost = list(ex.map(os._exit, [3]))
    assert lost[0].value is None and lost[0].error and lost[0].worker == ""


def _fail_on_two(x: int) -> int:
    if x == 2:
        raise ValueError("two")
    return x


@needs_fork
@pytest.mark.parametrize(
    ("args", "where"),
    [
        (["--samples", "40"], "map on this process (about 0.1 s of work: too little"),
        (["--samples", "400"], "map on 2 local processes (about 1 s of work: processes forked"),
        (["--samples", "40", "--workers", "0"], "map on this process (asked for)"),
    ],
)
def test_the_map_command_says_where_it_runs_and_why(
    args: list[str], where: str, tmp_path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from solver.studies import where as w

    monkeypatch.setattr(w, "cores", lambda: 2)
    out = tmp_path / "m.json"
    assert main(["map", str(SCENARIOS / "ex1-pinch.json"), "--finger", "0", *args, "-o", str(out)]) == 0
    assert where in capsys.readouterr().err
    z = [p["stability"] for p in json.loads(out.read_text())["points"]]
    assert np.isfinite([v for v in z if v is not None]).all()
