"""Benchmark: a batch of generated scenarios on 1 and 2 Dask workers against a plain loop, in one run.

    python benchmarks/bench_batch.py [--n 1000] [--repeats 3] [--chunk-sizes 1,auto] [--quick]

The inputs are ``benchmarks.batch_cases.variants`` (the paper's seven cases
with fingers moved on their faces and mu varied), written as files. Each
round, alternating, solves all of them with:

- ``plain loop``: ``solver.plan`` of each file and an atomic write of its plan, in this process;
- ``batch, 0 workers``: ``run_batch`` in this process (``Executor(workers=0)``);
- ``batch, 1 worker`` / ``batch, 2 workers``: ``run_batch`` on a local Dask cluster of
  processes (started, and warmed with the imports and a few plans, before the clock starts),
  for each chunk size asked for.

Prints the median wall time, scenarios per second, the ratio 2 workers / 1
worker (goal >= 1.8) and the scheduling overhead per task: (1 worker - plain
loop) / n. Not a test: the machine is shared, so only ratios measured in the
same run mean something.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import solver  # noqa: E402
from benchmarks.batch_cases import write_variants  # noqa: E402
from benchmarks.bench_solver import machine  # noqa: E402
from solver.io.atomic import atomic_write  # noqa: E402
from solver.studies.batch import BatchTask, collect_inputs, run_batch, solve_task  # noqa: E402
from solver.studies.executor import Executor  # noqa: E402


def plain_loop(paths: list[Path], out: Path) -> None:
    for p in paths:
        plan = solver.plan(solver.load_scenario(p))
        atomic_write(out / f"{p.stem}.plan.json", plan.to_json() + "\n")


def warm(ex: Executor, folder: Path) -> None:
    ex.preload("solver.studies.batch")
    tasks = [BatchTask(i.name, i.kind, i.data or {}, str(folder)) for i in collect_inputs([folder])[:4 * ex.threads]]
    for o in ex.map(solve_task, tasks):
        assert o.error is None, o.error


def timed_batch(ex: Executor, src: Path, out: Path, chunk: int | None) -> float:
    start = time.perf_counter()
    report = run_batch(collect_inputs([src], outdir=out), out, ex, force=True, chunk_size=chunk)
    seconds = time.perf_counter() - start
    assert report.failed == 0, [line["error"] for line in report.lines if line["error"]][:3]
    return seconds


def note(times: dict[str, list[float]], key: str, seconds: float) -> None:
    times.setdefault(key, []).append(seconds)
    print(f"  {key}: {seconds:.2f} s", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--chunk-sizes", default="1,auto", help="comma-separated: numbers or auto")
    ap.add_argument("--quick", action="store_true", help="100 scenarios, 1 repeat, auto chunks: a smoke run")
    args = ap.parse_args()
    n, repeats = (100, 1) if args.quick else (args.n, args.repeats)
    chunk_names = ["auto"] if args.quick else args.chunk_sizes.split(",")
    chunks = {c: (None if c == "auto" else int(c)) for c in chunk_names}
    print(f"machine: {machine()}")
    print(f"{n} generated scenarios, {repeats} round(s), chunk sizes {', '.join(chunks)}")
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "in", Path(tmp) / "out"
        paths = write_variants(src, n, seed=1000)
        times: dict[str, list[float]] = {}
        t0 = time.perf_counter()
        clusters = {w: Executor(workers=w).__enter__() for w in (1, 2)}
        print(f"two local clusters (1 and 2 workers) started in {time.perf_counter() - t0:.1f} s (not counted)")
        try:
            for ex in clusters.values():
                warm(ex, src)
            with Executor(workers=0) as local:
                for _ in range(repeats):
                    start = time.perf_counter()
                    plain_loop(paths, out / "plain")
                    note(times, "plain loop", time.perf_counter() - start)
                    note(times, "batch, 0 workers", timed_batch(local, src, out / "w0", None))
                    for w, ex in clusters.items():
                        for c, size in chunks.items():
                            key = f"batch, {w} worker{'s' if w > 1 else ''}, chunks {c}"
                            note(times, key, timed_batch(ex, src, out / f"w{w}-{c}", size))
        finally:
            for ex in clusters.values():
                ex.close()
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{'':<34}{'median s':>10}{'scen./s':>10}")
    for k, t in med.items():
        print(f"{k:<34}{t:>10.2f}{n / t:>10.1f}")
    plain = med["plain loop"]
    for c in chunks:
        one, two = med[f"batch, 1 worker, chunks {c}"], med[f"batch, 2 workers, chunks {c}"]
        print(f"chunks {c}: 2 workers / 1 worker = {one / two:.2f}x (goal >= 1.8); "
              f"overhead per task (1 worker - plain loop) / n = {1000 * (one - plain) / n:+.2f} ms; "
              f"plain loop / 2 workers = {plain / two:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
