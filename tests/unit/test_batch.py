"""Batch studies on Dask: a LocalCluster of processes and a cluster started as commands, a worker killed
mid-run, reruns that skip what is done, bad inputs among good ones (solver.studies.batch, graspless batch)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
import types
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

import solver
from app.cli.main import main
from benchmarks.batch_cases import write_variants
from solver.errors import ClusterError
from solver.studies.batch import SUMMARY_NAME, collect_inputs, run_batch
from solver.studies.executor import MAX_AUTO_CHUNK, Executor, auto_chunk_size, chunked
from tests.batch_tasks import marked_square, square
from tests.helpers import ROOT, SCENARIOS, box_scenario, wait_until

STARTUP = 60.0  # seconds a cluster process may take to come up on a loaded machine


# ---------------------------------------------------------------- helpers


def _plan_dict(path: Path) -> dict[str, Any]:
    d = solver.plan(solver.load_scenario(path)).to_dict()
    d["solver"].pop("seconds")
    return d


def assert_same_as_plan(outdir: Path, report_lines: tuple[dict[str, Any], ...]) -> None:
    """Every solved line's result file is exactly solver.plan's file of its input (but the timing)."""
    for line in report_lines:
        if line["error"] is not None:
            continue
        got = json.loads((outdir / line["result"]).read_text())
        got["solver"].pop("seconds")
        assert got == _plan_dict(Path(line["input"])), line["name"]


def assert_nothing_half_written(outdir: Path) -> None:
    left = [p for p in outdir.rglob(".*") if p.is_file()]
    assert left == [], f"temporary files left: {left}"
    for p in outdir.rglob("*.json"):
        json.loads(p.read_text())  # every result is complete JSON


# ---------------------------------------------------------------- a cluster started as commands


class CommandCluster:
    """``dask scheduler`` and ``dask worker ADDRESS`` processes on 127.0.0.1, stopped by ``close``."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.env = {**os.environ, "PYTHONPATH": str(ROOT)}
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.address = ""

    def _spawn(self, name: str, args: list[str]) -> None:
        log = open(self.folder / f"{name}.log", "wb")
        self.procs[name] = subprocess.Popen(
            [sys.executable, "-m", "dask", *args], env=self.env, cwd=self.folder, stdout=log, stderr=subprocess.STDOUT
        )
        log.close()

    def start(self, workers: list[str]) -> None:
        sched_file = self.folder / "scheduler.json"
        self._spawn(
            "scheduler",
            ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
        )

        def written() -> bool:  # the file is complete once it parses (the scheduler writes it in one go)
            if self.procs["scheduler"].poll() is not None:
                raise RuntimeError("dask scheduler did not start:\n" + self.log("scheduler"))
            try:
                return bool(json.loads(sched_file.read_text())["address"])
            except (OSError, ValueError, KeyError):
                return False

        wait_until(written, STARTUP, "the dask scheduler's file")
        self.address = json.loads(sched_file.read_text())["address"]
        for name in workers:
            self._spawn(
                name,
                [
                    "worker",
                    self.address,
                    "--name",
                    name,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                    "--death-timeout",
                    "60",
                ],
            )
        from distributed import Client

        with Client(self.address, timeout=f"{STARTUP}s") as c:
            c.wait_for_workers(len(workers), timeout=STARTUP)

    def log(self, name: str) -> str:
        return (self.folder / f"{name}.log").read_text(errors="replace")[-3000:]

    def kill(self, name: str) -> None:
        self.procs[name].kill()
        self.procs[name].wait(timeout=30)

    def addresses(self) -> dict[str, str]:
        from distributed import Client

        with Client(self.address, timeout=f"{STARTUP}s") as c:
            return {w["name"]: a for a, w in c.scheduler_info(n_workers=-1)["workers"].items()}

    def close(self) -> None:
        """Workers killed outright (test processes, nothing to keep), then the scheduler asked to stop."""
        for name, p in self.procs.items():
            if name != "scheduler" and p.poll() is None:
                p.kill()
        for name, p in self.procs.items():
            if name == "scheduler" and p.poll() is None:
                p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[CommandCluster]:
    """A steady worker and two spares (each killed by one test); every process stopped at the end."""
    c = CommandCluster(tmp_path_factory.mktemp("dask"))
    try:
        c.start(["steady", "spare-a", "spare-b"])
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("generated")
    write_variants(folder, 40, seed=19)
    return folder


def _bad_inputs(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "not-json.json").write_text("{ nope")
    bad = box_scenario([1, 1, 1], [[0.5, 0, 0], [0, 0.7, 0]])  # the second finger is off the surface
    (folder / "off-surface.json").write_text(json.dumps(bad))
    (folder / "other-format.json").write_text(json.dumps({"format": "something/1"}))


# ---------------------------------------------------------------- the executor


@given(st.lists(st.integers(), max_size=60), st.integers(1, 20))
def test_chunked_cuts_in_order(items: list[int], size: int) -> None:
    parts = chunked(items, size)
    assert [x for p in parts for x in p] == items
    assert all(len(p) == size for p in parts[:-1]) and all(1 <= len(p) <= size for p in parts)


@given(st.integers(0, 100_000), st.integers(1, 64))
def test_auto_chunk_size_bounds(n: int, threads: int) -> None:
    k = auto_chunk_size(n, threads)
    assert 1 <= k <= MAX_AUTO_CHUNK
    assert len(chunked(list(range(n)), k)) >= min(n, threads)  # every thread gets work
    assert auto_chunk_size(n + 1, threads) >= k  # more items: chunks no smaller
    assert auto_chunk_size(100, 2) == 10 and auto_chunk_size(1000, 2) == 32  # sqrt(2 n / T)


def test_chunk_size_must_be_positive() -> None:
    with pytest.raises(ValueError, match="chunk_size"):
        chunked([1, 2], 0)


def test_in_process_map_errors_per_item() -> None:
    seen: list[tuple[int, int]] = []
    with Executor(workers=0) as ex:
        out = sorted(ex.map(square, range(5), progress=lambda d, t: seen.append((d, t))), key=lambda o: o.index)
    assert [o.value for o in out] == [0, None, 4, None, 16]
    assert out[1].error == "ValueError: odd item 1" and out[1].worker == "local"
    assert seen[-1] == (5, 5)


def test_unreachable_scheduler_is_a_clear_error(tmp_path: Path) -> None:
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    with pytest.raises(ClusterError, match=f"scheduler: cannot reach a Dask scheduler at '{address}'"):
        with Executor(scheduler=address, connect_timeout=0.5):
            pass
    out = tmp_path / "out"
    code = main(
        ["batch", str(SCENARIOS / "ex1-pinch.json"), "-o", str(out), "--scheduler", address, "--timeout", "0.5", "-q"]
    )
    assert code == 2 and not out.exists()  # nothing written


@pytest.mark.filterwarnings("ignore:Port .* is already in use")
def test_scheduler_without_workers_is_a_clear_error() -> None:
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as empty:
        with pytest.raises(ClusterError, match="has no workers"):
            with Executor(scheduler=empty.scheduler_address, connect_timeout=0.5):
                pass


def test_bad_executor_settings() -> None:
    with pytest.raises(ClusterError, match="workers"):
        Executor(workers=-1)
    with pytest.raises(ClusterError, match="scheduler"):
        Executor(scheduler="  ")


def test_cluster_map_in_chunks_errors_per_item(cluster: CommandCluster) -> None:
    with Executor(scheduler=cluster.address) as ex:
        assert ex.threads >= 2
        out = sorted(ex.map(square, range(10), chunk_size=3), key=lambda o: o.index)
    assert [o.index for o in out] == list(range(10))
    assert [o.value for o in out] == [x * x if x % 2 == 0 else None for x in range(10)]
    assert all(o.error == f"ValueError: odd item {o.index}" for o in out if o.index % 2)
    assert {o.worker for o in out} <= set(cluster.addresses().values())


def test_worker_killed_mid_map_task_retried_elsewhere(cluster: CommandCluster, tmp_path: Path) -> None:
    """The victim is killed while it is inside a task (every task waits for the test's release)."""
    from distributed import Client, Event

    victim = "spare-a"
    token = uuid.uuid4().hex
    killed = threading.Event()
    address = cluster.addresses()[victim]
    with Client(cluster.address, timeout=f"{STARTUP}s") as client:
        started, release = Event(f"{token}-started-{victim}", client=client), Event(f"{token}-release", client=client)

        def kill_when_busy() -> None:
            try:
                if started.wait(STARTUP):
                    cluster.kill(victim)
                    killed.set()
            finally:
                release.set()  # the others go on, and the victim's task is given to another worker

        killer = threading.Thread(target=kill_when_busy)
        killer.start()
        try:
            with Executor(scheduler=cluster.address) as ex:
                items = [(x, str(tmp_path), token) for x in range(8)]
                out = sorted(ex.map(marked_square, items), key=lambda o: o.index)
        finally:
            release.set()
            killer.join()
    assert killed.is_set(), "the victim never got a task"
    assert [(o.value, o.error) for o in out] == [(x * x, None) for x in range(8)]  # nothing lost
    begun_on_victim = {int(p.name.split(".")[0]) for p in tmp_path.glob(f"*.{victim}.start")}
    assert begun_on_victim
    for x in begun_on_victim:  # started on the victim, finished elsewhere
        assert out[x].worker not in ("", address)
        assert list(tmp_path.glob(f"{x}.*.start")) != [tmp_path / f"{x}.{victim}.start"]


# ---------------------------------------------------------------- batches


def test_local_cluster_same_answers_as_plan(tmp_path: Path, dask_scheduler: str) -> None:
    _bad_inputs(tmp_path / "bad")
    inputs = collect_inputs([SCENARIOS, tmp_path / "bad"], outdir=tmp_path / "out")
    with Executor(scheduler=dask_scheduler) as ex:
        report = run_batch(inputs, tmp_path / "out", ex, chunk_size=1)
    by_name = {line["name"]: line for line in report.lines}
    assert sorted(by_name) == sorted(
        [p.stem for p in SCENARIOS.glob("*.json")] + ["not-json", "off-surface", "other-format"]
    )
    assert report.failed == 3 and report.solved == len(by_name) - 3 and report.skipped == 0
    assert "fingers[1].point" in by_name["off-surface"]["error"]
    assert all(line["worker"].startswith("tcp://127.0.0.1:") for line in report.lines if line["error"] is None)
    assert by_name["mesh-wedge"]["status"] == "stable"  # the mesh path resolved relative to its file
    assert by_name["ex1-pinch"]["best_stability"] == pytest.approx(2.37, abs=0.01)
    assert_same_as_plan(tmp_path / "out", report.lines)
    assert_nothing_half_written(tmp_path / "out")
    summary = [json.loads(x) for x in (tmp_path / "out" / SUMMARY_NAME).read_text().splitlines()]
    assert tuple(summary) == report.lines


def test_command_cluster_same_answers_as_plan(cluster: CommandCluster, generated: Path, tmp_path: Path) -> None:
    inputs = collect_inputs([generated, SCENARIOS / "ex2-pinch.json"])
    with Executor(scheduler=cluster.address) as ex:
        report = run_batch(inputs, tmp_path / "out", ex)  # chunks picked for the cluster
    assert report.solved == 41 and report.failed == 0
    assert {line["worker"] for line in report.lines} <= set(cluster.addresses().values())
    assert_same_as_plan(tmp_path / "out", report.lines)


def test_worker_killed_mid_batch_nothing_lost(cluster: CommandCluster, generated: Path, tmp_path: Path) -> None:
    def progress(done: int, total: int) -> None:
        if done == 2:
            cluster.kill("spare-b")

    inputs = collect_inputs([generated])
    with Executor(scheduler=cluster.address) as ex:
        report = run_batch(inputs, tmp_path / "out", ex, progress=progress, chunk_size=1)
    assert cluster.procs["spare-b"].poll() is not None
    assert report.solved == 40 and report.failed == 0
    assert_nothing_half_written(tmp_path / "out")
    assert_same_as_plan(tmp_path / "out", report.lines)


def test_rerun_skips_what_is_done(tmp_path: Path) -> None:
    src = tmp_path / "in"
    write_variants(src, 6, seed=3)
    out = src / "results"  # inside the input folder: its plan files are not taken for inputs
    with Executor(workers=0) as ex:
        first = run_batch(collect_inputs([src], outdir=out), out, ex)
        assert first.solved == 6
        made = {p.name: p.stat().st_mtime_ns for p in out.glob("*.plan.json")}
        later = time.time() + 5
        os.utime(src / "gen-0001.json", (later, later))  # edited after its plan was made
        (out / "gen-0004.plan.json").unlink()
        again = run_batch(collect_inputs([src], outdir=out), out, ex)
        assert len(collect_inputs([src])) == 6  # walking from src without outdir: result files passed over
        forced = run_batch(collect_inputs([src], outdir=out), out, ex, force=True)
    assert (again.solved, again.skipped, again.failed) == (2, 4, 0)
    redone = {line["name"] for line in again.lines if not line["skipped"]}
    assert redone == {"gen-0001", "gen-0004"}
    skipped = [line for line in again.lines if line["skipped"]]
    first_lines = {line["name"]: line for line in first.lines}
    for line in skipped:  # the earlier line, its result untouched
        assert line["status"] == "stable" and line["best_stability"] == first_lines[line["name"]]["best_stability"]
        assert line["seconds"] == first_lines[line["name"]]["seconds"]
    for name in ("gen-0000.plan.json", "gen-0002.plan.json"):
        assert made[name] < (out / name).stat().st_mtime_ns  # rewritten by the forced run
    assert (forced.solved, forced.skipped) == (6, 0)


def test_cli_bad_inputs_among_good(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "good"
    write_variants(good, 3, seed=5)
    _bad_inputs(tmp_path / "bad")
    (tmp_path / "bad" / "sub").mkdir()
    (tmp_path / "bad" / "sub" / "gen-0000.json").write_text((good / "gen-0000.json").read_text())
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "gen-0000.json").write_text((good / "gen-0001.json").read_text())
    out = tmp_path / "out"
    code = main(
        [
            "batch",
            str(good),
            str(tmp_path / "bad"),
            str(tmp_path / "missing.json"),
            str(tmp_path / "bad" / "sub" / "gen-0000.json"),  # met twice: counts once
            str(tmp_path / "other" / "gen-0000.json"),
            "-o",
            str(out),
            "--workers",
            "0",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2
    lines = [json.loads(x) for x in (out / SUMMARY_NAME).read_text().splitlines()]
    assert len(lines) == 3 + 4 + 1 + 1
    errors = {line["name"]: line["error"] for line in lines if line["error"]}
    assert errors.keys() == {"not-json", "off-surface", "other-format", "missing", "gen-0000"}
    assert "file: not valid JSON" in errors["not-json"]
    assert "format: must be 'graspless-scenario/1' or 'graspless-sweep/1'" in errors["other-format"]
    assert "not found" in errors["missing"]
    assert "also the NAME of" in errors["gen-0000"] and str(good / "gen-0000.json") in errors["gen-0000"]
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.plan.json")) == [
        "gen-0000.plan.json",
        "gen-0001.plan.json",
        "gen-0002.plan.json",
        "sub/gen-0000.plan.json",
    ]
    assert json.loads((out / "gen-0000.plan.json").read_text())["scenario"]["name"].endswith("(variant 0)")
    assert "4 solved, 0 up to date, 5 failed" in err and "fingers[1].point" in err


def test_cli_bad_command_line_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "file"
    target.write_text("")
    (tmp_path / "empty").mkdir()
    assert main(["batch", str(SCENARIOS), "-o", str(target), "--workers", "0"]) == 2
    assert main(["batch", str(tmp_path / "empty"), "-o", str(tmp_path / "o1"), "--workers", "0"]) == 2
    assert main(["batch", str(SCENARIOS), "-o", str(tmp_path / "o2"), "--chunk-size", "0"]) == 2
    err = capsys.readouterr().err
    assert "not a directory" in err and "no scenario or sweep files" in err and "--chunk-size" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "file"]


def test_sweep_files_dispatch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    sweep = {
        "format": "graspless-sweep/1",
        "scenario": "ex2-pinch.json",
        "samples": 3,
        "vary": [{"key": "pose.rotation.angle_deg", "from": 0, "to": 60}],
    }
    (tmp_path / "tumble.json").write_text(json.dumps(sweep))
    out = tmp_path / "out"
    fake = types.ModuleType("solver.studies.sweep")
    seen: list[tuple[Any, Path]] = []

    def batch_task(data: Any, base_dir: Path) -> tuple[str, str, float]:
        seen.append((data, base_dir))
        return '{"format": "graspless-schedule/1", "status": "complete", "samples": []}\n', "complete", 1.5

    fake.batch_task = batch_task  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "solver.studies.sweep", fake)
    with Executor(workers=0) as ex:
        report = run_batch(collect_inputs([tmp_path], outdir=out), out, ex)
    (line,) = report.lines
    assert (line["kind"], line["status"], line["best_stability"], line["result"]) == (
        "sweep",
        "complete",
        1.5,
        "tumble.schedule.json",
    )
    assert seen == [(sweep, tmp_path.resolve())]
    assert json.loads((out / "tumble.schedule.json").read_text())["status"] == "complete"
    monkeypatch.setitem(sys.modules, "solver.studies.sweep", types.ModuleType("solver.studies.sweep"))
    with Executor(workers=0) as ex:
        report = run_batch(collect_inputs([tmp_path], outdir=out), out, ex, force=True)
    assert "sweeps not supported in this build" in report.lines[0]["error"]
    assert not (out / "tumble.schedule.json").exists()  # no stale result beside an error line


def test_batch_help_stays_light() -> None:
    code = (
        "import sys; from app.cli.main import build_parser; build_parser(); "
        "print(sorted(m for m in ('numpy', 'solver.planning', 'distributed', 'dask', 'tqdm') if m in sys.modules))"
    )
    r = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def test_a_real_sweep_file_gives_the_schedule_solver_sweep_gives(tmp_path: Path) -> None:
    """The sweep module's batch hook: a sweep file of assets/ (scenario path relative to it) in a batch."""
    from solver.studies.sweep import sweep as solve_sweep

    src = ROOT / "assets" / "sweeps" / "ex1-pinch-slide.json"
    data = json.loads(src.read_text())
    data["samples"] = 5
    data["scenario"] = str(ROOT / "assets" / "scenarios" / "ex1-pinch.json")
    (tmp_path / "slide.json").write_text(json.dumps(data))
    out = tmp_path / "out"
    with Executor(workers=0) as ex:
        report = run_batch(collect_inputs([tmp_path / "slide.json"], outdir=out), out, ex)
    (line,) = report.lines
    assert line["kind"] == "sweep" and line["error"] is None, line
    written = json.loads((out / "slide.schedule.json").read_text())
    direct = solve_sweep(data).to_dict()
    assert written["status"] == direct["status"] and written["switches"] == direct["switches"]
    assert [s["scheduled"] for s in written["samples"]] == [s["scheduled"] for s in direct["samples"]]
