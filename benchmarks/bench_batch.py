"""Benchmark: a batch of generated scenarios on 1 and 2 Dask workers against a plain loop, in one run.

    python benchmarks/bench_batch.py [--n 1000] [--blocks 5] [--chunk-sizes 1,auto] [--in-process] [--quick]

The inputs are ``benchmarks.batch_cases.variants`` (the paper's seven cases
with fingers moved on their faces and mu varied), written as files, in
``--blocks`` blocks; each block is solved with each of these, alternating (the
order rotated from block to block, so a change of the shared machine's load
hits them alike):

- ``plain loop``: ``solver.plan`` of each file and an atomic write of its plan, in this process;
- ``batch, 0 workers`` (with ``--in-process``): ``run_batch`` in this process (``Executor(workers=0)``);
- ``batch, 1 worker`` / ``batch, 2 workers``: ``run_batch`` on a local Dask cluster of
  processes (started, and warmed with the imports and a few plans, before the clock starts),
  for each chunk size asked for.

Prints the total and median block times, scenarios per second, the ratio
2 workers / 1 worker (goal >= 1.8; the median of the blocks' ratios) and the
scheduling overhead per task, (1 worker - plain loop) / tasks of a block.
Not a test: the machine is shared, so only ratios measured in the same run
mean something.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import solver
from benchmarks.batch_cases import write_variants
from benchmarks.bench_solver import machine
from solver.io.atomic import atomic_write
from solver.studies.batch import BatchTask, collect_inputs, run_batch, solve_task
from solver.studies.executor import Executor


def plain_loop(paths: list[Path], out: Path) -> None:
    for p in paths:
        plan = solver.plan(solver.load_scenario(p))
        atomic_write(out / f"{p.stem}.plan.json", plan.to_json() + "\n")


def warm(ex: Executor, folder: Path) -> None:
    ex.preload("solver.studies.batch")
    tasks = [BatchTask(i.name, i.kind, i.data or {}, str(folder)) for i in collect_inputs([folder])[: 4 * ex.threads]]
    for o in ex.map(solve_task, tasks):
        assert o.error is None, o.error


def timed_batch(ex: Executor, paths: list[Path], out: Path, chunk: int | None) -> float:
    start = time.perf_counter()
    report = run_batch(collect_inputs(paths, outdir=out), out, ex, force=True, chunk_size=chunk)
    seconds = time.perf_counter() - start
    assert report.failed == 0, [line["error"] for line in report.lines if line["error"]][:3]
    return seconds


def measure(
    paths: list[Path],
    out: Path,
    clusters: dict[int, Executor],
    chunks: dict[str, int | None],
    blocks: int,
    in_process: bool,
) -> dict[str, list[float]]:
    """Time each configuration on each block of inputs, in seconds.

    The configurations alternate within each block (in an order rotated from block to block), so a change
    of the machine's load hits them alike.
    """
    configs: list[tuple[str, Any]] = [("plain loop", None)]
    if in_process:
        configs.append(("batch, 0 workers", (Executor(workers=0), None)))
    configs += [
        (f"batch, {w} worker{'s' if w > 1 else ''}, chunks {c}", (ex, size))
        for w, ex in clusters.items()
        for c, size in chunks.items()
    ]
    times: dict[str, list[float]] = {name: [] for name, _ in configs}
    size = -(-len(paths) // blocks)
    for b in range(blocks):
        block = paths[b * size : (b + 1) * size]
        order = configs[b % len(configs) :] + configs[: b % len(configs)]
        for name, how in order:
            target = out / name.replace(" ", "").replace(",", "-")
            if how is None:
                start = time.perf_counter()
                plain_loop(block, target)
                times[name].append(time.perf_counter() - start)
            else:
                times[name].append(timed_batch(how[0], block, target, how[1]))
        print(f"  block {b + 1}/{blocks}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items()), flush=True)
    return times


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument(
        "--blocks", type=int, default=5, help="the inputs in this many blocks, configurations alternating within each"
    )
    ap.add_argument("--chunk-sizes", default="auto", help="comma-separated: numbers or auto (e.g. 1,auto)")
    ap.add_argument("--in-process", action="store_true", help="also run_batch in this process (0 workers)")
    ap.add_argument("--quick", action="store_true", help="100 scenarios in 2 blocks: a smoke run")
    args = ap.parse_args()
    n, blocks = (100, 2) if args.quick else (args.n, args.blocks)
    chunks = {c: (None if c == "auto" else int(c)) for c in args.chunk_sizes.split(",")}
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.1f} at the start")
    print(f"{n} generated scenarios in {blocks} blocks, chunk sizes {', '.join(chunks)}")
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "in", Path(tmp) / "out"
        paths = write_variants(src, n, seed=1000)
        t0 = time.perf_counter()
        clusters = {w: Executor(workers=w).__enter__() for w in (1, 2)}
        print(f"two local clusters (1 and 2 workers) started in {time.perf_counter() - t0:.1f} s (not counted)")
        try:
            for ex in clusters.values():
                warm(ex, src)
            times = measure(paths, out, clusters, chunks, blocks, args.in_process)
        finally:
            for ex in clusters.values():
                ex.close()
    report(times, chunks, n, blocks)
    return 0


def report(times: dict[str, list[float]], chunks: dict[str, int | None], n: int, blocks: int) -> None:
    print(f"{'':<34}{'total s':>9}{'median block s':>16}{'scen./s':>9}")
    for k, v in times.items():
        print(f"{k:<34}{sum(v):>9.2f}{statistics.median(v):>16.2f}{n / sum(v):>9.1f}")
    plain = times["plain loop"]
    per_block = n / blocks
    for c in chunks:
        one, two = times[f"batch, 1 worker, chunks {c}"], times[f"batch, 2 workers, chunks {c}"]
        speedup = statistics.median([a / b for a, b in zip(one, two)])
        overhead = statistics.median([(a - p) / per_block for a, p in zip(one, plain)])
        print(
            f"chunks {c}: 2 workers / 1 worker = {speedup:.2f}x, median over blocks (goal >= 1.8); "
            f"overhead per task, median of (1 worker - plain loop) / tasks = {1000 * overhead:+.2f} ms; "
            f"plain loop / 2 workers = {statistics.median([p / b for p, b in zip(plain, two)]):.2f}x"
        )


if __name__ == "__main__":
    sys.exit(main())
