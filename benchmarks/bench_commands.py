"""Benchmark: the study commands as typed (start-up included) against the reference method in the same run.

    python benchmarks/bench_commands.py [--repeats 3] [--root OTHER_CHECKOUT]

Each row is a whole ``graspless`` command in a fresh interpreter, as a user
types it, timed round robin with the others: the wall time (median) and the
CPU time of the command and everything it started (``RUSAGE_CHILDREN``).  The
reference is ``solver.plan(..., method="reference")`` in this process on a
spread of the same work's scenarios (25 map points, 20 sweep samples,
exhaustive as the sweep is), its mean per item times the items: "x ref" is
that over the command's median wall time.  ``--root`` also runs every
command from another checkout (``python -m app`` there), in the same rounds:
before against after.  Not a test: the machine is shared; only ratios
measured together mean something.

By default the commands run as from an installed wheel (pip compiles the
modules when it installs them) or a checkout where Python keeps its
``__pycache__``: the bytecode of both checkouts is written once, by a first
run of each command before the rounds, into a temporary
``PYTHONPYCACHEPREFIX``, and read from there.  ``--source`` runs them with
``PYTHONDONTWRITEBYTECODE=1`` (as this machine's shell sets it): every module
compiled from its source at every start, about 45 ms of a study command's
start on the EPYC.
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

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

import solver
from benchmarks.bench_solver import machine
from solver.studies.stability_map import moved
from solver.studies.surface_points import surface_points
from solver.studies.sweep import read_sweep

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "assets" / "scenarios" / "ex1-pinch.json"


def tumble_file(folder: Path, samples: int) -> Path:
    """Write the tumble of Example 2 with ``samples`` samples, as a sweep file with an absolute scenario path."""
    d = json.loads((ROOT / "assets" / "sweeps" / "ex2-tumble.json").read_text())
    d["scenario"] = str(ROOT / "assets" / "scenarios" / "ex2-pinch.json")
    d["samples"] = samples
    path = folder / f"tumble-{samples}.json"
    path.write_text(json.dumps(d))
    return path


def commands(folder: Path, samples: int) -> list[tuple[str, list[str], int, str]]:
    """(label, arguments, items, reference kind) of every row."""
    sweep = str(tumble_file(folder, samples))
    out = str(folder / "out.json")
    m = ["map", str(SCENARIO), "--finger", "0", "-o", out, "-q"]
    return [
        ("map 500 points, default", [*m], 500, "map"),
        ("map 500 points, --workers 0", [*m, "--workers", "0"], 500, "map"),
        ("map 100 points, default", [*m, "--samples", "100"], 100, "map"),
        ("map 100 points, --workers 0", [*m, "--samples", "100", "--workers", "0"], 100, "map"),
        (f"sweep {samples} samples, default", ["sweep", sweep, "-o", out, "-q"], samples, "sweep"),
        (
            f"sweep {samples} samples, --workers 0",
            ["sweep", sweep, "-o", out, "-q", "--workers", "0"],
            samples,
            "sweep",
        ),
        (
            f"sweep {samples} samples, --workers 0 --warm",
            ["sweep", sweep, "-o", out, "-q", "--workers", "0", "--warm"],
            samples,
            "sweep",
        ),
    ]


def run_once(root: Path, args: list[str], pycache: Path | None = None) -> tuple[float, float]:
    """Run ``python -m app ARGS`` from checkout ``root``: (wall s, CPU s of it and its children).

    ``pycache``: the folder of the modules' bytecode (written there when missing); None: none written.
    """
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
    if pycache is not None:
        del env["PYTHONDONTWRITEBYTECODE"]
        env["PYTHONPYCACHEPREFIX"] = str(pycache)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "app", *args], cwd=root, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{args}: exit {r.returncode}: {r.stderr[-800:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def reference_map(count: int = 25) -> float:
    """Return the reference's mean seconds per point over ``count`` points of the 500-point map of finger 0."""
    sc = solver.load_scenario(SCENARIO)
    sp = surface_points(sc.body, 500, None, 0)
    times = []
    for k in np.linspace(0, 499, count).astype(int):
        s = moved(sc, [(0, sp.points[k], -sp.normal[k])])
        t = time.perf_counter()
        solver.plan(s, method="reference")
        times.append(time.perf_counter() - t)
    return statistics.fmean(times)


def reference_sweep(path: Path, count: int = 20) -> float:
    """Return the reference's mean seconds per sample (exhaustive, as the sweep) over ``count`` samples."""
    sw = read_sweep(path)
    times = []
    for k in np.linspace(0, sw.samples - 1, count).astype(int):
        s = sw.scenario(int(k))
        t = time.perf_counter()
        solver.plan(s, exhaustive=True, method="reference")
        times.append(time.perf_counter() - t)
    return statistics.fmean(times)


def compile_once(rows: list[tuple[str, list[str], int, str]], roots: list[tuple[str, Path]], pycache: Path) -> None:
    """Run each command once from each checkout, untimed: it writes the bytecode of what it imports."""
    for _, argv, _, _ in rows:
        for prefix, root in roots:
            if not (prefix and "--warm" in argv):  # an option the other checkout may not have
                run_once(root, argv, pycache)


def main() -> None:
    """Run the rounds and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--samples", type=int, default=200, help="samples of the tumble (default 200)")
    ap.add_argument("--root", type=Path, help="another checkout to run the same commands from")
    ap.add_argument("--only", choices=("map", "sweep"), help="only the rows of maps, or of the sweep")
    ap.add_argument(
        "--source", action="store_true", help="compile every module from its source at each start (no bytecode)"
    )
    args = ap.parse_args()
    print(machine())
    roots = [("", ROOT)] + ([("before: ", args.root.resolve())] if args.root else [])
    with tempfile.TemporaryDirectory() as tmp:
        rows = [row for row in commands(Path(tmp), args.samples) if args.only in (None, row[3])]
        pycache = None if args.source else Path(tmp) / "pycache"
        if pycache is not None:
            compile_once(rows, roots, pycache)
        times: dict[str, list[tuple[float, float]]] = {}
        refs: dict[str, list[float]] = {"map": [], "sweep": []}
        for r in range(args.repeats):
            for label, argv, _, _ in rows:
                for prefix, root in roots if r % 2 == 0 else roots[::-1]:
                    if prefix and "--warm" in argv:
                        continue  # an option the other checkout may not have
                    times.setdefault(prefix + label, []).append(run_once(root, argv, pycache))
            for kind in {row[3] for row in rows}:
                refs[kind].append(
                    reference_map() if kind == "map" else reference_sweep(tumble_file(Path(tmp), args.samples))
                )
            print(f"round {r + 1} of {args.repeats}, load {os.getloadavg()[0]:.1f}", file=sys.stderr)
    ref = {k: statistics.median(v) for k, v in refs.items() if v}
    print(", ".join(f"reference per {k} item {v * 1e3:.1f} ms" for k, v in ref.items()))
    print("| command | wall (median) | CPU (median) | x ref |")
    print("|---|---:|---:|---:|")
    for label, _, items, kind in rows:
        for prefix, _ in roots:
            if prefix + label not in times:
                continue
            walls, cpus = zip(*times[prefix + label])
            wall = statistics.median(walls)
            print(
                f"| {prefix}{label} | {wall:.2f} s | {statistics.median(cpus):.2f} s | {ref[kind] * items / wall:.1f} |"
            )


if __name__ == "__main__":
    main()
