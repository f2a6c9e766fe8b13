"""Benchmark: stability maps (points per second; 1 vs 2 workers; warm vs cold) and placement vs random search.

    python benchmarks/bench_map.py [--samples 500] [--repeats 5] [--quick] [--no-placement]

The reference is ``solver.plan(..., method="reference")`` (the paper's LPs
built densely and solved directly), timed on the
map's own moved scenarios in the same run: "x ref" is the reference's
mean time per point (over 25 of the map's points, so what the reference
would take for the map, per point) over the map's wall time per point;
"x ref md" uses the points' median instead (lower: the reference takes
longer on the stable points).  The
configurations and the reference are timed in turn in every repeat.  Dask clusters are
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

import numpy as np

import solver
from benchmarks.bench_solver import machine
from benchmarks.cases import PAPER, generated
from solver.studies.executor import Executor
from solver.studies.placement import place, random_search
from solver.studies.stability_map import moved, stability_map


def reference_per_point(
    sc: solver.Scenario, m: solver.StabilityMap, count: int, offset: int = 0
) -> tuple[float, float]:
    """Time the reference method on ``count`` of the map's moved scenarios: (mean, median) seconds.

    The points are spread over the map and shifted by ``offset`` so that each repeat times other points.
    The mean is what a map of N points would take per point (stable points cost the reference more, so
    the median is lower than the mean).
    """
    idx = (np.linspace(0, len(m.results) - 1, count).astype(int) + offset) % len(m.results)
    times = []
    for k in idx:
        s = moved(sc, [(m.finger, m.surface.points[k], -m.surface.normal[k])])
        t = time.perf_counter()
        solver.plan(s, method="reference")
        times.append(time.perf_counter() - t)
    return statistics.fmean(times), statistics.median(times)


CONFIGS = [
    ("in process, cold", False, 0),
    ("in process, warm", True, 0),
    ("Dask 1 worker, cold", False, 1),
    ("Dask 2 workers, cold", False, 2),
    ("Dask 2 workers, warm", True, 2),
]


def bench_maps(sc: solver.Scenario, samples: int, repeats: int, ref_points: int) -> None:
    """Time every configuration once per repeat, in turn, beside the reference on that repeat's points.

    The machine's drift touches all of them alike; "x ref" is the median over repeats of each repeat's
    reference per point over the map's wall time per point.
    """
    clusters: dict[int, Executor] = {}
    times: dict[str, list[float]] = {name: [] for name, _, _ in CONFIGS}
    ratios: dict[str, list[float]] = {name: [] for name, _, _ in CONFIGS}
    by_median: dict[str, list[float]] = {name: [] for name, _, _ in CONFIGS}
    refs, medians = [], []
    try:
        for workers in sorted({w for _, _, w in CONFIGS if w}):
            clusters[workers] = Executor(workers=workers).__enter__()
            stability_map(sc, 0, 16 * workers, executor=clusters[workers])  # start, import, read the scenario
        for r in range(repeats):
            m = None
            for name, warm, workers in CONFIGS:
                t = time.perf_counter()
                m = stability_map(sc, 0, samples, seed=r, executor=clusters.get(workers), warm=warm)
                times[name].append(time.perf_counter() - t)
            assert m is not None
            mean, median = reference_per_point(sc, m, ref_points, offset=r)
            refs.append(mean)
            medians.append(median)
            for name, _, _ in CONFIGS:
                ratios[name].append(refs[-1] * samples / times[name][-1])
                by_median[name].append(medians[-1] * samples / times[name][-1])
    finally:
        for ex in clusters.values():
            ex.close()
    print(
        f"reference (method='reference') per point, mean of {ref_points} points: median over repeats "
        f"{statistics.median(refs) * 1e3:.1f} ms (repeats {' '.join(f'{x * 1e3:.1f}' for x in refs)}); "
        f"the points' median: {statistics.median(medians) * 1e3:.1f} ms"
    )
    print(f"{'configuration':<26}{'map s':>8}{'points/s':>10}{'x ref':>8}{'x ref md':>10}   x ref per repeat")
    for name, _, _ in CONFIGS:
        sec = statistics.median(times[name])
        print(
            f"{name:<26}{sec:>8.3f}{samples / sec:>10.0f}{statistics.median(ratios[name]):>8.1f}"
            f"{statistics.median(by_median[name]):>10.1f}   {' '.join(f'{x:.1f}' for x in ratios[name])}"
        )
    one, two = times["Dask 1 worker, cold"], times["Dask 2 workers, cold"]
    print(f"2 workers / 1 worker (cold): {statistics.median([a / b for a, b in zip(one, two)]):.2f}x (median)")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--budget", type=int, default=300, help="placement budget")
    ap.add_argument("--quick", action="store_true", help="100 points, 1 repeat, budget 100")
    ap.add_argument("--no-placement", action="store_true", help="the maps only")
    args = ap.parse_args()
    samples, repeats, budget = (100, 1, 100) if args.quick else (args.samples, args.repeats, args.budget)
    path = next(p for p in PAPER if p.stem == "ex1-pinch")
    sc = solver.load_scenario(path)
    print(f"machine: {machine()}")
    print(f"map of finger 0 of {path.stem} (two fingers), {samples} points, median of {repeats}")
    bench_maps(sc, samples, repeats, 5 if args.quick else 25)
    if args.no_placement:
        return 0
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
        print(
            f"  {name:<11} place {' '.join(f'{z:7.4f}' for z in zo)} ({t_ours:.1f} s each)   random "
            f"{' '.join(f'{z:7.4f}' for z in zr)}   random x4 budget {z4:7.4f}"
        )
    print(
        f"  place / random, mean over seeds: {' '.join(f'{r:.3f}' for r in ratios)}; "
        f"worst place / best random: {' '.join(f'{r:.3f}' for r in worst)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
