"""Benchmark: the fast method against the reference method (the baseline), alternating in one process.

    python benchmarks/bench_solver.py [--repeats 15] [--quick]

Prints, for the seven paper scenarios and generated scenarios with 2, 4, 6
and 8 fingers: the median wall time of a full determination (``solver.plan``
of a scenario already read: model, problems (8) and (5), search, best) by
the fast method ("solver") and by the reference method ("baseline":
``solver.plan(..., method="reference")``, the paper's LPs built densely and
solved directly), the ratio baseline / solver, the geometric mean of the
ratios on the paper scenarios, the LP counts, and - apart - the median time
of the nominal contact forces (a QP the paper does not have; ``Plan.nominal``
computes it on first use, the baseline does not ask for it).  Not a test: the machine is shared and
noisy, so only ratios measured in the same run mean something.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

import solver
from benchmarks.cases import PAPER, generated


def baseline_plan(sc: solver.Scenario) -> solver.Plan:
    """Plan with the baseline: the reference method (``solver.formulation.reference``)."""
    return solver.plan(sc, method="reference")


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--quick", action="store_true", help="3 repeats, for a smoke run")
    args = ap.parse_args()
    repeats = 3 if args.quick else args.repeats
    cases = [(p.stem, solver.load_scenario(p)) for p in PAPER]
    cases += [(f"gen-{n}", solver.load_scenario(generated(n))) for n in (2, 4, 6, 8)]
    print(f"machine: {machine()}")
    print(f"repeats: {repeats} (alternating solver / baseline)")
    print(
        f"{'case':<14}{'solver ms':>10}{'baseline ms':>12}{'ratio':>8}   (8)/(5) decided   baseline (8)/(5)  same"
        f"{'nominal ms':>12}  (5) by c.g."
    )
    determinations(cases, repeats)
    print()
    drags(repeats)
    return 0


def determinations(cases: list[tuple[str, solver.Scenario]], repeats: int) -> None:
    """One full determination per case, fast method and reference alternating; prints the table."""
    ratios = {}
    ts: list[float]
    tb: list[float]
    tn: list[float]
    for name, sc in cases:
        solver.plan(sc)
        baseline_plan(sc)  # warm up imports and caches
        ts, tb, tn = [], [], []
        for _ in range(repeats):
            t = time.perf_counter()
            p = solver.plan(sc)
            ts.append(time.perf_counter() - t)
            t = time.perf_counter()
            _ = p.nominal
            tn.append(time.perf_counter() - t)
            t = time.perf_counter()
            b = baseline_plan(sc)
            tb.append(time.perf_counter() - t)
        ms, mb = statistics.median(ts) * 1e3, statistics.median(tb) * 1e3
        ratios[name] = mb / ms
        z, zb = p.best.stability or 0.0, b.best.stability or 0.0
        same = p.status == b.status and (
            not p.stable or (abs(zb - z) <= 1e-6 * abs(zb) and b.best.modes == p.best.modes)
        )
        print(
            f"{name:<14}{ms:>10.2f}{mb:>12.2f}{mb / ms:>8.1f}   "
            f"{p.stats.lp8_solved:>8}/{p.stats.lp5_solved:<10}"
            f"{b.stats.lp8_solved:>8}/{b.stats.lp5_solved:<8}  {'yes' if same else 'NO ':<3}"
            f"{statistics.median(tn) * 1e3:>12.2f}  {p.stats.lp5_by_generation:>11}"
        )
    paper = [ratios[p.stem] for p in PAPER]
    print(f"geometric mean of the ratio, paper scenarios: {float(np.exp(np.mean(np.log(paper)))):.2f}x")
    print(f"geometric mean of the ratio, all cases: {float(np.exp(np.mean(np.log(list(ratios.values()))))):.2f}x")


def drags(repeats: int) -> None:
    """Time a drag over each paper scenario (the fast method warm and cold, the reference); print the table."""
    print("drag: finger 0 sweeps its face in 20 steps; solver with a WarmStart (as the web planner) vs baseline")
    print(f"{'case':<14}{'warm ms':>10}{'cold ms':>10}{'baseline ms':>12}{'ratio':>8}")
    drag_ratios = []
    for path in PAPER:
        sc = solver.load_scenario(path)
        seq = drag_sequence(sc, 20)
        warm = solver.WarmStart()
        tw: list[float] = []
        tc: list[float] = []
        tb: list[float] = []
        for _ in range(max(1, repeats // 5)):
            for k, moved in enumerate(seq):
                # warm and cold take turns to run first, right after the baseline's large LPs
                for use in (warm, None) if k % 2 == 0 else (None, warm):
                    t = time.perf_counter()
                    solver.plan(moved, warm=use)
                    (tw if use is not None else tc).append(time.perf_counter() - t)
                t = time.perf_counter()
                baseline_plan(moved)
                tb.append(time.perf_counter() - t)
        mw, mc, mb = (statistics.median(x) * 1e3 for x in (tw, tc, tb))
        drag_ratios.append(mb / mw)
        print(f"{path.stem:<14}{mw:>10.2f}{mc:>10.2f}{mb:>12.2f}{mb / mw:>8.1f}")
    print(f"geometric mean of the drag ratio (warm vs baseline): {float(np.exp(np.mean(np.log(drag_ratios)))):.2f}x")


def drag_sequence(sc: solver.Scenario, steps: int) -> list[solver.Scenario]:
    """Finger 0 moved along its face (first tangent of its cone basis), +-4 % of the object's size."""
    from solver.mechanics.contacts import tangent_basis

    f = sc.fingers[0]
    t1, t2 = tangent_basis(f.normal)
    out = []
    for k in range(steps):
        a = 2 * np.pi * k / steps
        offset = 0.04 * sc.body.extent * (np.cos(a) * t1 + 0.5 * np.sin(a) * t2)
        out.append(sc.with_finger(0, f.point + offset))
    return out


if __name__ == "__main__":
    sys.exit(main())
