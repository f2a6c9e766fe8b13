"""Benchmark: start-up of the command line, as ratios to a bare interpreter and to ``import numpy, highspy``.

    python benchmarks/bench_startup.py [--repeats 15] [--root CHECKOUT]

Runs, round robin in one run (so the machine's load falls on all alike), fresh
interpreters of: ``python -c pass`` (bare), ``python -c "import numpy,
highspy"`` (what any solve needs), ``graspless --version``, ``graspless solve``
of the box scenario ex1-pinch, and of the mesh scenario mesh-wedge (each
written to a temporary plan file).  Prints the median wall time of each and
its ratios to the two references.  ``--root`` measures another checkout
(``git worktree add /tmp/before <commit>``) with the same script; given more
than once, the checkouts are measured round robin in the same run, so their
figures compare (``--root /tmp/before --root .``).

Goals: ``--version`` <= 5x bare; ``solve`` of ex1-pinch <= 4x ``import numpy, highspy``.
Not a test: the machine is shared and noisy, so only ratios measured in the same run mean something.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def cases(root: Path, out: Path) -> dict[str, list[str]]:
    py = sys.executable
    scen = root / "assets" / "scenarios"
    return {
        "bare interpreter": [py, "-c", "pass"],
        "import numpy, highspy": [py, "-c", "import numpy, highspy"],
        "graspless --version": [py, "-m", "app", "--version"],
        "graspless solve --help": [py, "-m", "app", "solve", "--help"],
        "solve ex1-pinch (box)": [py, "-m", "app", "solve", str(scen / "ex1-pinch.json"), "-o", str(out), "-q"],
        "solve mesh-wedge (mesh)": [py, "-m", "app", "solve", str(scen / "mesh-wedge.json"), "-o", str(out), "-q"],
    }


def run_once(cmd: list[str], root: Path) -> float:
    env = {**os.environ, "PYTHONPATH": str(root)}
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-500:]}")
    return seconds


def report(root: Path, times: dict[str, list[float]], repeats: int) -> None:
    med = {name: statistics.median(ts) for name, ts in times.items()}
    bare, numpy_highspy = med["bare interpreter"], med["import numpy, highspy"]
    print(f"start-up of {root} ({repeats} runs each, round robin; medians)")
    print(f"{'case':28s} {'median s':>9s} {'x bare':>8s} {'x numpy+highspy':>16s}")
    for name, m in med.items():
        print(f"{name:28s} {m:9.3f} {m / bare:8.2f} {m / numpy_highspy:16.2f}")
    print(
        f"goals: --version {med['graspless --version'] / bare:.2f}x bare (<= 5); "
        f"solve ex1-pinch {med['solve ex1-pinch (box)'] / numpy_highspy:.2f}x numpy+highspy (<= 4)\n"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument(
        "--root",
        type=Path,
        action="append",
        help="a checkout to measure (default: this one); several are measured round robin",
    )
    args = ap.parse_args()
    roots = [r.resolve() for r in (args.root or [HERE])]
    with tempfile.TemporaryDirectory() as tmp:
        tables = {root: cases(root, Path(tmp) / f"p{i}.plan.json") for i, root in enumerate(roots)}
        times: dict[Path, dict[str, list[float]]] = {
            root: {name: [] for name in table} for root, table in tables.items()
        }
        for root, table in tables.items():  # warm the file cache once
            for cmd in table.values():
                run_once(cmd, root)
        for _ in range(args.repeats):
            for root, table in tables.items():
                for name, cmd in table.items():
                    times[root][name].append(run_once(cmd, root))
    for root in roots:
        report(root, times[root], args.repeats)


if __name__ == "__main__":
    main()
