"""Benchmark: placement search against random search, as a share of the best z known, over cases and seeds.

    python benchmarks/bench_placement.py [--budget 300] [--seeds 4] [--known-budget 3000]
        [--save RUN.json] [--compare OTHER.json] [--only-place]
    python benchmarks/bench_placement.py --report RUN.json OTHER.json ...

Six cases (the paper's three pinches, the generated three-finger box, two
boxes of the placement tests), every finger placed.  Per case the best z
known is the best of two long searches (``--known-budget`` solves each) and
of every run below; each run is reported as its share of it.  Random search
draws the same budget of placements uniformly by area; "random x4" has four
times the budget.  Not a test: it measures how good, not how fast (times are
given only to show the cost).

``--save`` writes every z of the run; ``--compare`` reads such a file of
another version of the placement (the same budget and seeds, run in the same
session) and reports both as shares of the best z known over the two runs.
``--known-budget 0`` skips the long searches (the best z known is then the
best of the runs reported); ``--only-place`` skips random search too (for a
run that another, with random search, is compared with).  ``--report``
reads saved runs (the same settings) and reports them together, running
nothing.
"""

from __future__ import annotations

import argparse
import json
import math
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


def run_cases(budget: int, seeds: int, known_budget: int, only_place: bool) -> dict[str, dict[str, Any]]:
    """Per case: the best z of the long searches, of each seed's placement and random searches; seconds.

    ``seconds`` is the placement's mean time per seed (only to show the cost).
    """
    out: dict[str, dict[str, Any]] = {}
    for name, sc in cases():
        known = [best_z(place(sc, budget=known_budget, seed=100 + k)) for k in range(2)] if known_budget else []
        t = time.perf_counter()
        ours = [best_z(place(sc, budget=budget, seed=s)) for s in range(seeds)]
        t_ours = (time.perf_counter() - t) / seeds
        rand = [] if only_place else [best_z(random_search(sc, budget=budget, seed=s)) for s in range(seeds)]
        four = [] if only_place else [best_z(random_search(sc, budget=4 * budget, seed=10 + s)) for s in range(2)]
        out[name] = {"known": known, "place": ours, "random": rand, "random4": four, "seconds": t_ours}
    return out


def report(runs: dict[str, dict[str, dict[str, Any]]]) -> None:
    """Each run's shares of the best z known over every run (per case)."""
    names = list(next(iter(runs.values())))
    tops = {
        n: max(max(r[n]["known"] + r[n]["place"] + r[n]["random"] + r[n]["random4"]) for r in runs.values())
        for n in names
    }
    for label, run in runs.items():
        ours_all, rand_all, ahead = [], [], 0
        print(f"{label}:")
        for n in names:
            c, top = run[n], tops[n]
            ours_all += [z / top for z in c["place"]]
            rand_all += [z / top for z in c["random"]]
            ahead += sum(z > max(c["random"], default=math.inf) for z in c["place"])
            print(
                f"  {n:<12} place {_shares(c['place'], top)} ({c['seconds']:.1f} s each)   random "
                f"{_shares(c['random'], top)}   random x4 {_shares(c['random4'], top)}   best known z {top:.4f}"
            )
        line = f"  place: mean {statistics.mean(ours_all):.3f}, worst {min(ours_all):.3f}"
        if rand_all:
            line += (
                f"; random: mean {statistics.mean(rand_all):.3f}, worst {min(rand_all):.3f}; runs ahead of every "
                f"random run of their case: {ahead} of {len(ours_all)}"
            )
        print(line)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=300)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--known-budget", type=int, default=3000)
    ap.add_argument("--save", type=Path, help="write this run's z values (JSON) for a later --compare")
    ap.add_argument("--compare", type=Path, help="another version's --save file (same budget and seeds)")
    ap.add_argument("--only-place", action="store_true", help="no random search (only the placement's runs)")
    ap.add_argument("--report", type=Path, nargs="+", help="saved runs to report together (runs nothing)")
    args = ap.parse_args()
    if args.report:
        saved = {p.name: json.loads(p.read_text()) for p in args.report}
        if len({json.dumps(d["settings"], sort_keys=True) for d in saved.values()}) != 1:
            print("--report: the runs have different settings", file=sys.stderr)
            return 2
        print(f"saved runs, {next(iter(saved.values()))['settings']}; share of the best z known over them all")
        report({name: d["cases"] for name, d in saved.items()})
        return 0
    print(f"machine: {machine()}")
    print(f"placement of every finger, budget {args.budget}, seeds 0-{args.seeds - 1}; share of the best z known")
    settings = {"budget": args.budget, "seeds": args.seeds, "known_budget": args.known_budget}
    other = json.loads(args.compare.read_text()) if args.compare else None
    if other is not None and other["settings"] != settings:
        print(f"--compare: {args.compare} was run with {other['settings']}, not {settings}", file=sys.stderr)
        return 2
    this = run_cases(args.budget, args.seeds, args.known_budget, args.only_place)
    if args.save:
        args.save.write_text(json.dumps({"settings": settings, "cases": this}, indent=1) + "\n")
    runs = {"this": this} if other is None else {f"other ({args.compare.name})": other["cases"], "this": this}
    report(runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
