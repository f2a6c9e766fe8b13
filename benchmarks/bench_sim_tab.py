"""Benchmark: another browser's drags while one browser's Simulate tab runs simulations.

    python benchmarks/bench_sim_tab.py [--pairs 4] [--seconds 5] [--rate 20] [--directions 6]

One ``Planner`` in this process, two fake browsers (``tests.viser_client``).
Browser B drags finger 0 of the pinch along the top face at ``--rate``
updates per second for ``--seconds`` per block; blocks alternate, paired:
``idle`` (browser A does nothing) and ``simulating`` (browser A's Simulate
tab runs the pinch's plan with a ``--directions`` disturbance study, started
again whenever it ends).  Printed: B's drag latency (event received ->
re-solved scene sent, the server's own measure) p50 / p95 per condition and
the ratios of the medians over the pairs.  Not a test: the machine is shared,
only the ratios measured together mean something.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import threading
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from app.web.server import Planner
from benchmarks.bench_load import drag
from tests.app_harness import connect, fire
from tests.viser_client import ViserWsClient

PINCH = Path(__file__).resolve().parent.parent / "assets" / "scenarios" / "ex1-pinch.json"


def keep_simulating(session: Any, stop: threading.Event, directions: int) -> int:
    """Run simulations in ``session``'s tab back to back until ``stop``; the number started."""
    tab = session.simulate_tab
    fire(session, tab.directions, directions)
    started = 0
    while not stop.is_set():
        fire(session, tab.run)
        started += 1
        tab.wait_idle(600)
    return started


def block(client: ViserWsClient, session: Any, seconds: float, rate: float) -> np.ndarray:
    """Drag for ``seconds``; the latencies of this block [ms]."""
    before = len(session.latencies)
    drag(client, session, seconds, rate, 0.0)
    session.wait_idle(120)
    return np.asarray(session.latencies[before:]) * 1e3


def main() -> int:
    """Run the paired blocks and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--rate", type=float, default=20.0)
    ap.add_argument("--directions", type=int, default=6)
    args = ap.parse_args()
    planner = Planner(PINCH, port=0)
    clients: list[ViserWsClient] = []
    try:
        # one at a time: each client with its own session
        (ca,), (a,) = connect(planner, 1, timeout=120)
        (cb,), (b,) = connect(planner, 1, timeout=120)
        clients = [ca, cb]
        got: dict[str, list[np.ndarray]] = {"idle": [], "simulating": []}
        sims = 0
        for _ in range(args.pairs):
            got["idle"].append(block(clients[1], b, args.seconds, args.rate))
            stop = threading.Event()
            counter: list[int] = []
            th = threading.Thread(target=lambda c=counter, e=stop: c.append(keep_simulating(a, e, args.directions)))
            th.start()
            got["simulating"].append(block(clients[1], b, args.seconds, args.rate))
            stop.set()
            th.join()
            sims += counter[0] if counter else 0
        print(f"{args.pairs} pairs of {args.seconds:g} s blocks, {args.rate:g} updates/s; {sims} simulations run")
        print(f"{'condition':<12} {'p50 ms':>8} {'p95 ms':>8} {'updates':>8}")
        medians: dict[str, list[float]] = {}
        for name, blocks in got.items():
            lat = np.concatenate(blocks)
            medians[name] = [float(np.median(x)) for x in blocks if len(x)]
            if not len(lat):
                raise SystemExit(f"no drag latency recorded while {name}")
            print(f"{name:<12} {np.percentile(lat, 50):8.1f} {np.percentile(lat, 95):8.1f} {len(lat):8d}")
        ratios = [s / i for s, i in zip(medians["simulating"], medians["idle"], strict=False)]
        print(f"median latency, simulating / idle, per pair: {', '.join(f'{r:.2f}' for r in ratios)}")
        print(f"median of the ratios: {statistics.median(ratios):.2f}")
    finally:
        for c in clients:
            c.close()
        planner.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
