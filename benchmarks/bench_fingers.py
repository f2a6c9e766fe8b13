"""Benchmark: the search as the number of fingers grows, time as a ratio to 2 fingers in the same run.

    python benchmarks/bench_fingers.py [--repeats 3] [--max 20] [--seeds 3]

Generated cases: a 2 x 2 x 1 box sliding along the floor with n fingertips
on its sides and top (seeded: ``tests.helpers.box_with``, as in tests/unit/test_lattice.py).  For each
n: the median time of ``solver.plan`` over ``--seeds`` placements and the
rounds, its ratio to the family's stable two-finger boxes (what one more
finger costs: a two-finger box without equilibrium is settled by one
certificate and would flatter the ratio) and to the two-finger paper pinches,
the problems (8) and (5) solved (medians), how many placements are stable,
and 2^n for comparison (what deciding every combination one by one would take).
Goals (against the stable two-finger boxes): 12 fingers <= 15x, 16 fingers <= 100x, 20 fingers <= 1 s.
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

#: Seeds of the two-finger boxes that the yardstick is drawn from (its stable ones only).
YARDSTICK_SEEDS = range(10)


def stable_pairs() -> list[solver.Scenario]:
    """Return the family's two-finger boxes with a stable mode: what one more finger is measured against."""
    scenarios = [solver.load_scenario(box_with(2, s)) for s in YARDSTICK_SEEDS]
    return [sc for sc in scenarios if solver.plan(sc).status == solver.PlanStatus.STABLE]


def _timed(sc: solver.Scenario) -> tuple[float, solver.Plan]:
    t0 = time.perf_counter()
    p = solver.plan(sc)
    return time.perf_counter() - t0, p


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max", type=int, default=20)
    ap.add_argument("--seeds", type=int, default=3, help="placements per size (seeds of box_with)")
    args = ap.parse_args()
    sizes = [n for n in (2, 4, 6, 8, 10, 12, 16, 20) if n <= args.max]
    print(f"{'n':>3}{'median ms':>12}{'x stable 2':>12}{'x pinch':>9}{'(8) own':>9}{'(5)':>6}{'stable':>8}{'2^n':>9}")
    cases = {n: [solver.load_scenario(box_with(n, s)) for s in range(args.seeds)] for n in sizes}
    plans = {n: [solver.plan(sc) for sc in scs] for n, scs in cases.items()}  # warm-up: imports and caches
    pairs = stable_pairs()
    pinches = [solver.load_scenario(p) for p in PAPER if p.stem in ("ex1-pinch", "ex2-pinch", "ex3-pinch-x")]
    times: dict[int, list[float]] = {n: [] for n in sizes}
    pair_times: list[float] = []
    pinch_times: list[float] = []
    # interleaved: every round times each case once, so a drift of the machine's speed hits all alike
    for rnd in range(args.repeats):
        pair_times += [_timed(sc)[0] for sc in pairs]
        pinch_times += [_timed(sc)[0] for sc in pinches]
        for n in sizes:
            if n > 12 and rnd >= max(1, args.repeats // 5):
                continue  # the large ones are long: fewer rounds
            for k, sc in enumerate(cases[n]):
                dt, plans[n][k] = _timed(sc)
                times[n].append(dt)
    pair = statistics.median(pair_times) * 1e3
    pinch = statistics.median(pinch_times) * 1e3
    for n in sizes:
        ms = statistics.median(times[n]) * 1e3
        lp8 = statistics.median(p.stats.lp8_solved for p in plans[n])
        lp5 = statistics.median(p.stats.lp5_solved for p in plans[n])
        stable = sum(p.status == solver.PlanStatus.STABLE for p in plans[n])
        print(
            f"{n:>3}{ms:>12.1f}{ms / pair:>12.1f}{ms / pinch:>9.1f}{lp8:>9.0f}{lp5:>6.0f}"
            f"{f'{stable}/{len(plans[n])}':>8}{2**n:>9}"
        )
    print(
        f"x stable 2: against the median of the family's stable two-finger boxes ({len(pairs)} of seeds "
        f"0-{YARDSTICK_SEEDS[-1]}), {pair:.2f} ms; x pinch: the two-finger paper pinches, {pinch:.2f} ms; "
        "same rounds"
    )


if __name__ == "__main__":
    main()
