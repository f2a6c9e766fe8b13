"""Speed of the physics check: one run of 1 s of motion, and a 26-direction study as a user types it.

    .venv/bin/python benchmarks/bench_sim.py            # 5 repeats of each
    .venv/bin/python benchmarks/bench_sim.py --quick    # 1 repeat, 4 directions (a smoke run)

Targets: one run of 1 s of simulated motion in at most 1 s of wall time; a 26-direction study of
one plan in at most 30 s on this machine's 2 cores.  The run is timed in this process (model built once,
``Runner.run``, full measures and rollout, as ``runs[0]`` is measured); the study is the command as typed,
``graspless simulate SCENARIO --disturbances 26 --no-compare -o OUT`` in a fresh interpreter, start-up and
the local Dask cluster included, and beside it (interleaved, same repeats) ``graspless solve`` of the same
scenario as a baseline of the machine's load.  Medians; the CPU time of the run too (what the load does
not change much).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SCENARIOS = ["ex1-pinch", "ex2-pinch", "ex3-pinch-x", "mesh-wedge"]


def time_runs(repeats: int) -> list[tuple[str, float, float, float]]:
    """(scenario, simulated seconds, median wall [s], median CPU [s]) of one run of 1 s of motion."""
    import solver
    from solver.sim.run import Runner
    from solver.sim.scene import scene_of
    from solver.sim.simulate import SimOptions, prepare

    out = []
    for name in SCENARIOS:
        scenario = solver.load_scenario(ROOT / "assets" / "scenarios" / f"{name}.json")
        req = prepare(scenario, options=SimOptions(compare=False))
        runner = Runner(scene_of(scenario), req.executed.command(0.0), 1.0)
        runner.run(rollout=True)  # warm
        walls, cpus = [], []
        for _ in range(repeats):
            w, c = time.perf_counter(), time.process_time()
            runner.run(rollout=True, stop_at_failure=False)
            walls.append(time.perf_counter() - w)
            cpus.append(time.process_time() - c)
        simulated = runner.line.load_time + runner.line.seconds
        out.append((name, simulated, statistics.median(walls), statistics.median(cpus)))
    return out


def command(args: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"graspless {' '.join(args)} failed:\n{r.stderr[-2000:]}")
    return time.perf_counter() - t0


def time_study(repeats: int, directions: int) -> tuple[list[float], list[float]]:
    """Wall times [s] of the study command and of ``graspless solve`` of the same scenario, interleaved."""
    scenario = str(ROOT / "assets" / "scenarios" / "ex1-pinch.json")
    studies, solves = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            out = str(Path(tmp) / "sim.json")
            studies.append(
                command(["simulate", scenario, "--disturbances", str(directions), "--no-compare", "-q", "-o", out])
            )
            solves.append(command(["solve", scenario, "-q", "-o", str(Path(tmp) / "p.json")]))
    return studies, solves


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="one repeat, 4 directions")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    directions = 4 if args.quick else 26
    print(f"one run of 1 s of motion (+0.3 s load phase), median of {repeats}:")
    print(f"{'scenario':14s} {'simulated':>9s} {'wall':>8s} {'cpu':>8s} {'wall / simulated':>17s}")
    for name, simulated, wall, cpu in time_runs(repeats):
        print(f"{name:14s} {simulated:8.2f}s {wall:7.3f}s {cpu:7.3f}s {wall / simulated:17.3f}")
    studies, solves = time_study(repeats, directions)
    s, b = statistics.median(studies), statistics.median(solves)
    print(f"\ngraspless simulate ex1-pinch --disturbances {directions} --no-compare (as typed, start-up included):")
    print(f"  median {s:.2f} s of {repeats} (all: {', '.join(f'{x:.2f}' for x in studies)}); target 30 s: {s / 30:.2f}")
    print(f"  graspless solve ex1-pinch, interleaved: median {b:.2f} s (the study takes {s / b:.1f}x that)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
