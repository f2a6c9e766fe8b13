"""Benchmark: stability maps (points per second; 1 vs 2 workers; warm vs cold) and placement vs random search.

    python benchmarks/bench_map.py [--samples 500] [--repeats 3] [--quick]

The reference is ``solver.plan(..., method="reference")`` (the paper's LPs
built densely and solved directly), timed on the
map's own moved scenarios in the same run: "x ref" is the reference's
per-point time over the map's wall time per point.  Dask clusters are
started and warmed up (a small map) before they are timed: the figures are
those of a planner or batch that keeps its cluster.  Not a test: the machine
is shared, only ratios measured in the same run mean something.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

import solver  # noqa: E402
from benchmarks.bench_solver import machine  # noqa: E402
from benchmarks.cases import PAPER, generated  # noqa: E402
from solver.studies.executor import Executor  # noqa: E402
from solver.studies.placement import place, random_search  # noqa: E402
from solver.studies.stability_map import moved, stability_map  # noqa: E402


def reference_per_point(sc: solver.Scenario, m: solver.StabilityMap, count: int) -> float:
    """Median seconds of the reference method on ``count`` of the map's moved scenarios."""
    idx = np.linspace(0, len(m.results) - 1, count).astype(int)
    times = []
    for k in idx:
        s = moved(sc, [(m.finger, m.surface.points[k], -m.surface.normal[k])])
        t = time.perf_counter()
        solver.plan(s, method="reference")
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def time_map(sc: solver.Scenario, samples: int, repeats: int, ex: Executor | None, warm: bool) -> float:
    out = []
    for r in range(repeats):
        t = time.perf_counter()
        stability_map(sc, 0, samples, seed=r, executor=ex, warm=warm)
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=int, default=300, help="placement budget")
    ap.add_argument("--quick", action="store_true", help="100 points, 1 repeat, budget 100")
    args = ap.parse_args()
    samples, repeats, budget = (100, 1, 100) if args.quick else (args.samples, args.repeats, args.budget)
    path = next(p for p in PAPER if p.stem == "ex1-pinch")
    sc = solver.load_scenario(path)
    print(f"machine: {machine()}")
    print(f"map of finger 0 of {path.stem} (two fingers), {samples} points, median of {repeats}")
    m = stability_map(sc, 0, samples)
    ref = reference_per_point(sc, m, 5 if args.quick else 15)
    print(f"reference (method='reference') per point: {ref * 1e3:.1f} ms")
    print(f"{'configuration':<34}{'map s':>8}{'points/s':>10}{'x ref':>8}")
    rows = [("in process, warm", None, True, 0), ("in process, cold", None, False, 0),
            ("Dask 1 worker, warm", None, True, 1), ("Dask 2 workers, warm", None, True, 2),
            ("Dask 2 workers, cold", None, False, 2)]
    clusters: dict[int, Executor] = {}
    try:
        for name, _, warm, workers in rows:
            ex = None
            if workers:
                if workers not in clusters:
                    clusters[workers] = Executor(workers=workers).__enter__()
                    stability_map(sc, 0, 4 * workers, executor=clusters[workers])  # start and import
                ex = clusters[workers]
            sec = time_map(sc, samples, repeats, ex, warm)
            print(f"{name:<34}{sec:>8.2f}{samples / sec:>10.0f}{ref * samples / sec:>8.1f}")
    finally:
        for ex in clusters.values():
            ex.close()
    print(f"\nplacement (budget {budget}) against random search of the same budget, best z, seeds 0-2:")
    cases = [(p.stem, solver.load_scenario(p)) for p in PAPER if p.stem in ("ex1-pinch", "ex2-pinch", "ex3-pinch-x")]
    ratios, worst = [], []
    for name, case in [*cases, ("gen-3", solver.load_scenario(generated(3)))]:
        t = time.perf_counter()
        ours = [place(case, budget=budget, seed=seed) for seed in range(3)]
        t_ours = (time.perf_counter() - t) / 3
        rand = [random_search(case, budget=budget, seed=seed) for seed in range(3)]
        four = random_search(case, budget=4 * budget, seed=9)
        zo = [p.best.z if p.best else float("nan") for p in ours]
        zr = [p.best.z if p.best else float("nan") for p in rand]
        z4 = four.best.z if four.best else float("nan")
        ratios.append(statistics.mean(zo) / statistics.mean(zr))
        worst.append(min(zo) / max(zr))
        print(f"  {name:<11} place {' '.join(f'{z:7.4f}' for z in zo)} ({t_ours:.1f} s each)   random "
              f"{' '.join(f'{z:7.4f}' for z in zr)}   random x4 budget {z4:7.4f}")
    print(f"  place / random, mean over seeds: {' '.join(f'{r:.3f}' for r in ratios)}; "
          f"worst place / best random: {' '.join(f'{r:.3f}' for r in worst)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
