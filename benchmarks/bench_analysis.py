"""Benchmark: what ``--analyse`` costs beside the plain plan, in one run.

    python benchmarks/bench_analysis.py [--repeats 9]

For the seven paper scenarios: the median time of ``solver.plan`` (a scenario
already read), of the analysis without the bracket (f_com band, limiting
disturbance, internal-force witnesses), and of the stability bracket alone
(with its default 1 s budget), as ratios to the plain plan; and the bracket
reached (upper / lower, directions).  Not a test: only ratios from the same
run mean something on a shared machine.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

import solver
from benchmarks.cases import PAPER
from solver.analysis import f_com_band, internal_force_witness, limiting_disturbance, stability_bracket
from solver.modes import mask_of


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3


def analysis(model: solver.GraspModel, force: np.ndarray, f: np.ndarray, z: float, admitted: list[np.ndarray]) -> None:
    """Run the analysis without the bracket: band, limiting disturbance, witnesses."""
    f_com_band(model, force, f, z, 0.1)
    limiting_disturbance(model, force, f, z)
    for mask in admitted:
        internal_force_witness(model, mask)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    print(
        f"{'scenario':<16}{'plan ms':>9}{'analysis ms':>13}{'x plan':>8}{'bracket ms':>12}{'x plan':>8}"
        f"{'upper/lower':>13}{'dirs':>6}"
    )
    ratios = []
    for path in PAPER:
        sc = solver.load_scenario(path)
        p = solver.plan(sc)
        force = mask_of(p.best.modes)
        f = np.array([0.0 if v is None else v for v in p.best.f_com])
        assert p.best.stability is not None
        z = float(p.best.stability)
        admitted = [c.force for c in p.combinations if c.internal_force and c.pruned is None]
        plan_ms = median_ms(functools.partial(solver.plan, sc), args.repeats)
        an_ms = median_ms(functools.partial(analysis, p.model, force, f, z, admitted), args.repeats)
        br = stability_bracket(p.model, force, f, z)
        br_ms = median_ms(functools.partial(stability_bracket, p.model, force, f, z), max(3, args.repeats // 3))
        ratios.append(an_ms / plan_ms)
        print(
            f"{path.stem:<16}{plan_ms:>9.2f}{an_ms:>13.2f}{an_ms / plan_ms:>8.1f}{br_ms:>12.1f}"
            f"{br_ms / plan_ms:>8.1f}{br.ratio:>13.4f}{br.directions:>6}"
        )
    print(
        f"analysis (bracket aside) / plan, median over the paper scenarios: {statistics.median(ratios):.1f}x "
        "(goal: at most 3x added)"
    )


if __name__ == "__main__":
    main()
