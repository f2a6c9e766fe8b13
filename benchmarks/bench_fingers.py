"""Benchmark: the search as the number of fingers grows, time as a ratio to 2 fingers in the same run.

    python benchmarks/bench_fingers.py [--repeats 3] [--max 20]

Generated cases: a 2 x 2 x 1 box sliding along the floor with n fingertips
on its sides and top (seeded: ``tests.helpers.box_with``, as in tests/unit/test_lattice.py).  For each
n: the median time of ``solver.plan`` (compact listing above 10 fingers),
the ratio to n = 2 and to the two-finger paper pinches (the generated 2-finger
box has no equilibrium, which one certificate settles), the problems (8) settled for their own combination (of
which by the LP), the problems (5), the frontier's size, and 2^n for
comparison (what deciding every combination one by one would take).
Goals: 12 fingers <= 15x, 16 fingers <= 100x, 20 fingers < 10 s.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import solver
from benchmarks.cases import PAPER
from tests.helpers import box_with


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max", type=int, default=20)
    args = ap.parse_args()
    sizes = [n for n in (2, 4, 6, 8, 10, 12, 16, 20) if n <= args.max]
    print(f"{'n':>3}{'median ms':>12}{'x n=2':>9}{'x pinch':>9}{'(8) own':>9}{'(8) LP':>8}{'(5)':>6}{'2^n':>9}")
    cases = {n: solver.load_scenario(box_with(n, 0)) for n in sizes}
    plans = {n: solver.plan(sc) for n, sc in cases.items()}  # warm-up: imports and caches
    times: dict[int, list[float]] = {n: [] for n in sizes}
    # the generated 2-finger box has no equilibrium (one certificate settles it): the two-finger paper
    # pinches, which have stable modes, are timed beside it as a second yardstick
    pinches = [solver.load_scenario(p) for p in PAPER if p.stem in ("ex1-pinch", "ex2-pinch", "ex3-pinch-x")]
    pinch_times: list[float] = []
    # interleaved: every round times each size once, so a drift of the machine's speed hits all alike
    for rnd in range(args.repeats):
        for sc in pinches:
            t0 = time.perf_counter()
            solver.plan(sc)
            pinch_times.append(time.perf_counter() - t0)
        for n in sizes:
            if n > 12 and rnd >= max(1, args.repeats // 5):
                continue  # the large ones are long: fewer rounds
            t0 = time.perf_counter()
            plans[n] = solver.plan(cases[n])
            times[n].append(time.perf_counter() - t0)
    base = statistics.median(times[sizes[0]]) * 1e3
    pinch = statistics.median(pinch_times) * 1e3
    for n in sizes:
        ms = statistics.median(times[n]) * 1e3
        st = plans[n].stats
        print(
            f"{n:>3}{ms:>12.1f}{ms / base:>9.1f}{ms / pinch:>9.1f}{st.lp8_solved:>9}{st.lp8_by_lp:>8}"
            f"{st.lp5_solved:>6}{2**n:>9}"
        )
    print(f"x pinch: against the median of the two-finger paper pinches, {pinch:.2f} ms in the same rounds")


if __name__ == "__main__":
    main()
