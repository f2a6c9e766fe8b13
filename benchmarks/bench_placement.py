"""Benchmark: placement search against random search, as a share of the best z known, over cases and seeds.

    python benchmarks/bench_placement.py [--budget 300] [--seeds 4] [--known-budget 3000]

Six cases (the paper's three pinches, the generated three-finger box, two
boxes of the placement tests), every finger placed.  Per case the best z
known is the best of two long searches (``--known-budget`` solves each) and
of every run below; each run is reported as its share of it.  Random search
draws the same budget of placements uniformly by area; "random x4" has four
times the budget.  Not a test: it measures how good, not how fast (times are
given only to show the cost).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import solver
from benchmarks.bench_solver import machine
from benchmarks.cases import PAPER, generated
from solver.studies.placement import Placement, place, random_search


def _box(
    size: list[float], fingers: list[list[float]], linear: list[float], mu_env: float, mu: float
) -> dict[str, Any]:
    return {
        "format": "graspless-scenario/1",
        "name": "box",
        "object": {"shape": {"box": size}, "mass": 1.0},
        "environment": {"floor": {"mu": mu_env}},
        "motion": {"linear": linear},
        "finger_defaults": {"mu": mu, "f_max": 10.0},
        "fingers": [{"point": p} for p in fingers],
    }


def cases() -> list[tuple[str, solver.Scenario]]:
    out = [(p.stem, solver.load_scenario(p)) for p in PAPER if p.stem in ("ex1-pinch", "ex2-pinch", "ex3-pinch-x")]
    out.append(("generated-3", solver.load_scenario(generated(3))))
    out.append(
        (
            "box-y",
            solver.load_scenario(_box([1.5, 1.0, 0.8], [[0.75, 0.0, 0.1], [-0.75, 0.2, 0.0]], [0, 1, 0], 0.2, 0.3)),
        )
    )
    out.append(
        (
            "box-xy",
            solver.load_scenario(_box([1.0, 2.0, 1.0], [[0.2, 1.0, 0.0], [0.0, -1.0, 0.2]], [1, 1, 0], 0.4, 0.5)),
        )
    )
    return out


def best_z(p: Placement) -> float:
    return p.best.z if p.best is not None else 0.0


def _shares(zs: list[float], top: float) -> str:
    return " ".join(f"{z / top:.3f}" for z in zs)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=300)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--known-budget", type=int, default=3000)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"placement of every finger, budget {args.budget}, seeds 0-{args.seeds - 1}; share of the best z known")
    ours_all, rand_all, ahead = [], [], 0
    for name, sc in cases():
        known = [best_z(place(sc, budget=args.known_budget, seed=100 + k)) for k in range(2)]
        t = time.perf_counter()
        ours = [best_z(place(sc, budget=args.budget, seed=s)) for s in range(args.seeds)]
        t_ours = (time.perf_counter() - t) / args.seeds
        rand = [best_z(random_search(sc, budget=args.budget, seed=s)) for s in range(args.seeds)]
        four = [best_z(random_search(sc, budget=4 * args.budget, seed=10 + s)) for s in range(2)]
        top = max(known + ours + rand + four)
        ours_all += [z / top for z in ours]
        rand_all += [z / top for z in rand]
        ahead += sum(z > max(rand) for z in ours)
        print(
            f"  {name:<12} place {_shares(ours, top)} ({t_ours:.1f} s each)   random {_shares(rand, top)}   "
            f"random x4 {_shares(four, top)}   best known z {top:.4f}"
        )
    print(
        f"place: mean {statistics.mean(ours_all):.3f}, worst {min(ours_all):.3f}; random: mean "
        f"{statistics.mean(rand_all):.3f}, worst {min(rand_all):.3f}; runs ahead of every random run of their "
        f"case: {ahead} of {len(ours_all)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
