"""Benchmark: a 200-sample sweep of a two-finger case, warm along the path vs cold vs the reference.

    python benchmarks/bench_sweep.py [--repeats 3] [--samples 200] [--case slide|tumble]

The sweep is assets/sweeps/ex1-pinch-slide.json (the pinch finger sliding
across its face; ``--case tumble``: assets/sweeps/ex2-tumble.json, Example 2
tumbled) with ``--samples`` samples.  Timed, alternating in one run, the
order of cold and warm swapped every round (the machine is shared: only
ratios of medians measured together mean something), wall and CPU time of
this process:

- ``cold``: ``solver.sweep`` as the CLI runs it (every sample read and
  solved on its own, exhaustive search: the default, order-independent);
- ``warm``: the same with ``warm=True`` in the CLI's chunks (``--warm``);
- ``reference``: ``solver.plan(..., method="reference")`` of every sample's
  scenario, exhaustive (the paper's LPs built densely and solved directly).

Each includes reading the samples' scenarios; the schedule's DP is timed apart.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import solver
from benchmarks.bench_solver import machine
from solver.studies.sweep import Sweep, make_schedule, read_sweep, sweep

ROOT = Path(__file__).resolve().parent.parent
GOAL_SECONDS = 0.5


#: The sweep file and its scenario of each ``--case``.
CASES = {"slide": ("ex1-pinch-slide.json", "ex1-pinch.json"), "tumble": ("ex2-tumble.json", "ex2-pinch.json")}


def cpu_seconds() -> float:
    """Return the CPU time of this process so far (user and system)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def the_sweep(samples: int, case: str = "slide") -> Sweep:
    sweep_file, scenario = CASES[case]
    d = json.loads((ROOT / "assets" / "sweeps" / sweep_file).read_text())
    d["scenario"] = str(ROOT / "assets" / "scenarios" / scenario)
    d["samples"] = samples
    return read_sweep(d)


def reference(sw: Sweep) -> tuple[str, Callable[[], object]]:
    def run_method() -> object:
        return [solver.plan(sw.scenario(k), exhaustive=True, method="reference") for k in range(sw.samples)]

    return 'solver.plan(method="reference")', run_method


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--case", choices=sorted(CASES), default="slide")
    args = ap.parse_args()
    sw = the_sweep(args.samples, args.case)
    ref_name, ref = reference(sw)
    runs: dict[str, Callable[[], object]] = {
        "cold": lambda: sweep(sw),
        "warm": lambda: sweep(sw, warm=True),
        "reference": ref,
    }
    times: dict[str, list[float]] = {k: [] for k in runs}
    cpus: dict[str, list[float]] = {k: [] for k in runs}
    for r in range(args.repeats):
        for name in ["cold", "warm", "reference"] if r % 2 == 0 else ["warm", "cold", "reference"]:
            t0, c0 = time.perf_counter(), cpu_seconds()
            runs[name]()
            times[name].append(time.perf_counter() - t0)
            cpus[name].append(cpu_seconds() - c0)
    result = sweep(sw)
    t0 = time.perf_counter()
    for _ in range(20):
        make_schedule(sw, result.samples)
    dp = (time.perf_counter() - t0) / 20
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"machine: {machine()}, load {os.getloadavg()[0]:.1f}")
    print(f"sweep: {sw.name}, {sw.samples} samples, 2 fingers; repeats: {args.repeats} (alternating)")
    print(f"reference: {ref_name}")
    for k in runs:
        print(
            f"  {k:<10} median {med[k]:8.3f} s   {med[k] / sw.samples * 1e3:7.2f} ms/sample   "
            f"CPU median {statistics.median(cpus[k]):8.3f} s   runs {', '.join(f'{t:.3f}' for t in times[k])}"
        )
    pairs = [c / w for c, w in zip(cpus["cold"], cpus["warm"])]
    print(f"  cold / warm CPU, per round: median {statistics.median(pairs):.3f} ({min(pairs):.2f} to {max(pairs):.2f})")
    print(f"  schedule DP alone: {dp * 1e3:.2f} ms")
    print(
        f"ratios of medians: reference / cold = {med['reference'] / med['cold']:.2f}, "
        f"reference / warm = {med['reference'] / med['warm']:.2f}, cold / warm = {med['cold'] / med['warm']:.2f}"
    )
    best = min(med["cold"], med["warm"])
    print(
        f"goal: {sw.samples} samples in <= {GOAL_SECONDS} s; reached {best:.3f} s "
        f"({'met' if best <= GOAL_SECONDS else 'not met'})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
