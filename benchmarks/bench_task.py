"""Benchmark: ``graspless task`` as typed, start-up included, against ``graspless solve`` in the same run.

    python benchmarks/bench_task.py [--repeats 5] [--task assets/tasks/ex2-next-face.json] [--ab-warm 0]

Runs, round robin (so the machine's load falls on both alike), fresh
interpreters of ``graspless task TASK -o OUT -q`` and of ``graspless solve``
of the task's scenario (the start-up and one plan: the floor under any
command), and prints per case the median wall time, the median CPU time of
the process (user + system, which a shared machine's load inflates far less
than the wall time), the ratio of the medians, and the load average before
and after.  The task's own ``search.seconds`` and ``search.solves`` (read
from its manipulation file) are printed too.

``--ab-warm N``: then N pairs in one process, interleaved, of ``plan_task``
with and without warm starts along the primitives (CPU seconds of the
search), and the median of the pairs' ratios.

Goal: the paper's Example 2 cuboid onto its next face and 0.5 m
along the floor (``assets/tasks/ex2-next-face.json``) in at most 10 s on
this machine, the command as typed.  Not a test: the machine is shared and
noisy, so figures are medians and only ratios measured in the same run
compare.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def say(text: str) -> None:
    """Print a line of the report."""
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def run_once(cmd: list[str]) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the child) of one fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=HERE, env={**os.environ, "PYTHONPATH": str(HERE)}, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-800:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def commands(task: Path, out: Path) -> dict[str, list[str]]:
    """Return the two commands as typed: the task, and ``graspless solve`` of its scenario."""
    data = json.loads(task.read_text())
    scenario = data["scenario"]
    scen = (task.parent / scenario) if isinstance(scenario, str) else None
    py = sys.executable
    cases = {"graspless task": [py, "-m", "app", "task", str(task), "-o", str(out / "m.json"), "-q"]}
    if scen is not None:
        cases["graspless solve (its scenario)"] = [py, "-m", "app", "solve", str(scen), "-o", str(out / "p.json"), "-q"]
    return cases


def ab_warm(task: Path, pairs: int) -> None:
    """Interleaved pairs of the search with and without warm starts, CPU seconds in this process."""
    import solver

    t = solver.read_task(task)
    solver.plan_task(t)  # imports and caches first
    ratios: list[float] = []
    times: dict[bool, list[float]] = {True: [], False: []}
    for k in range(pairs):
        pair = {}
        for warm in (True, False) if k % 2 == 0 else (False, True):
            c0 = time.process_time()
            solver.plan_task(t, warm=warm)
            pair[warm] = time.process_time() - c0
            times[warm].append(pair[warm])
        ratios.append(pair[True] / pair[False])
    say(
        f"warm starts along the primitives, {pairs} interleaved pairs: search CPU median warm "
        f"{statistics.median(times[True]):.3f} s, cold {statistics.median(times[False]):.3f} s, "
        f"median of the pairs' ratios warm / cold {statistics.median(ratios):.3f} "
        f"(range {min(ratios):.3f} .. {max(ratios):.3f})"
    )


def main() -> None:
    """Run the benchmark (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--task", type=Path, default=HERE / "assets" / "tasks" / "ex2-next-face.json")
    ap.add_argument("--ab-warm", type=int, default=0, metavar="N")
    args = ap.parse_args()
    task = args.task.resolve()
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        cases = commands(task, Path(tmp))
        walls: dict[str, list[float]] = {name: [] for name in cases}
        cpus: dict[str, list[float]] = {name: [] for name in cases}
        searched = []
        for _ in range(args.repeats):
            for name, cmd in cases.items():
                wall, cpu = run_once(cmd)
                walls[name].append(wall)
                cpus[name].append(cpu)
            m = json.loads((Path(tmp) / "m.json").read_text())
            searched.append((m["search"]["seconds"], m["search"]["solves"], m["status"]))
    load1 = os.getloadavg()
    load = f"load average {load0[0]:.1f} -> {load1[0]:.1f}"
    say(f"{task.name}, {args.repeats} runs of each, round robin; medians ({load})")
    say(f"{'case':32s} {'wall s':>8s} {'CPU s':>8s}")
    for name in cases:
        say(f"{name:32s} {statistics.median(walls[name]):8.2f} {statistics.median(cpus[name]):8.2f}")
    if len(cases) == 2:
        a, b = list(cases)
        say(
            f"task / solve: wall {statistics.median(walls[a]) / statistics.median(walls[b]):.2f}x, "
            f"CPU {statistics.median(cpus[a]) / statistics.median(cpus[b]):.2f}x"
        )
    secs = statistics.median(s for s, _n, _st in searched)
    say(f"the search itself (search.seconds): median {secs:.2f} s, {searched[0][1]} plans, status {searched[0][2]}")
    say(f"goal: at most 10 s as typed; median wall {statistics.median(walls['graspless task']):.2f} s")
    if args.ab_warm:
        ab_warm(task, args.ab_warm)


if __name__ == "__main__":
    main()
