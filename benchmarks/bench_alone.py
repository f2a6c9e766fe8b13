"""Benchmark: the paper's plans run alone, each scenario planned again and again (caches warm, as in a drag).

    python benchmarks/bench_alone.py [--plans 400] [--root OTHER_CHECKOUT]

For each of the seven paper scenarios: ``--plans`` plans of it after 50
untimed ones, the median wall time; then the median and the geometric mean
of the seven.  ``bench_solver.py`` times each plan right after a reference
plan, whose work leaves the caches cold; this one shows what a plan costs
when nothing else runs between two of them.  ``--root`` runs the same from
another checkout, in a process of its own, after this one.  Not a test:
only figures measured together mean something.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def measure(root: Path, plans: int) -> list[float]:
    """Median ms of ``plans`` plans of each paper scenario of checkout ``root``, in turn."""
    sys.path.insert(0, str(root))
    import solver
    from benchmarks.cases import PAPER

    out = []
    for item in PAPER:
        sc = item if isinstance(item, solver.Scenario) else solver.load_scenario(item)
        for _ in range(50):
            solver.plan(sc)
        times = []
        for _ in range(plans):
            t = time.perf_counter()
            solver.plan(sc)
            times.append(time.perf_counter() - t)
        out.append(statistics.median(times) * 1e3)
    return out


def main() -> None:
    """Print this checkout's line (and another's, from a process of its own)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plans", type=int, default=400)
    ap.add_argument("--root", type=Path, help="another checkout, run after this one")
    ap.add_argument("--checkout", type=Path, default=ROOT, help=argparse.SUPPRESS)  # the checkout measured
    args = ap.parse_args()
    root = args.checkout.resolve()
    ms = measure(root, args.plans)
    print(
        f"{root}: median of the seven {statistics.median(ms):.3f} ms, "
        f"geometric mean {statistics.geometric_mean(ms):.3f} ms ({' '.join(f'{m:.3f}' for m in ms)})"
    )
    if args.root is not None:
        argv = [sys.executable, __file__, "--plans", str(args.plans), "--checkout", str(args.root)]
        subprocess.run(argv, cwd=args.root, check=True)


if __name__ == "__main__":
    main()
