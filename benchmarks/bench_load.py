"""Benchmark: many browsers dragging fingertips at once on one planner.

    python benchmarks/bench_load.py [--browsers 10 30] [--seconds 20] [--rate 20]

Starts a ``Planner`` in this process and connects fake browsers
(``tests.viser_client.ViserWsClient``: viser's wire protocol, no Chromium).
Each browser drags finger 0 of the pinch example back and forth along the top
face at ``--rate`` updates per second (a real browser sends about 20) for
``--seconds``.  The baseline, in the same run, is one browser alone.  Printed
per load: the drag latency (event received -> re-solved scene sent, the
server's own measure) p50 / p95 / max, the fingertip-moved latency, updates
sent / re-solved / dropped by the rate limit, the event loop's round trip, and
the process's resident memory (RSS) over time.  Not a test: the machine is
shared and noisy, so only the ratios to the baseline measured in the same run
mean something.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from app.web.server import Planner
from tests.viser_client import ViserWsClient

PINCH = Path(__file__).resolve().parent.parent / "assets" / "scenarios" / "ex1-pinch.json"


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def loop_roundtrip(planner: Planner) -> float:
    async def nop() -> None:
        return None

    t = time.perf_counter()
    asyncio.run_coroutine_threadsafe(nop(), planner.server._event_loop).result(30)
    return time.perf_counter() - t


def drag(client: ViserWsClient, session: Any, seconds: float, rate: float, phase: float) -> int:
    """Finger 0 back and forth along the top face (object frame y = 0.6, z = 0.5); returns updates sent."""
    pose = session.state.good.pose
    owner = str(session.client.client_id)
    name = "/object/fingers/0/sphere"

    def at(t: float) -> np.ndarray:
        x = 0.7 * np.sin(2 * np.pi * (t / 4.0 + phase))
        return pose.to_world(np.array([x, 0.6, 0.5]))

    client.drag(name, "start", at(0.0), owner)
    t0 = time.perf_counter()
    k = 0
    while True:
        t = k / rate
        if t >= seconds:
            break
        time.sleep(max(0.0, t0 + t - time.perf_counter()))
        client.drag(name, "update", at(t), owner)
        k += 1
    client.drag(name, "end", at(seconds), owner)
    return k


def run(n: int, seconds: float, rate: float) -> dict[str, Any]:
    planner = Planner(PINCH, port=0)
    rss: list[tuple[float, float]] = []
    loop: list[float] = []
    stop = threading.Event()
    t_start = time.perf_counter()

    def sample() -> None:
        while not stop.is_set():
            rss.append((time.perf_counter() - t_start, rss_mb()))
            loop.append(loop_roundtrip(planner))
            stop.wait(0.5)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    clients: list[ViserWsClient] = []
    try:
        clients = [ViserWsClient(planner.port) for _ in range(n)]
        sessions = planner.wait_for_session(n, timeout=60 + 5 * n)
        for s in sessions:
            s.wait_idle(60)
        t_drag = time.perf_counter()
        sent = [0] * n
        threads = [
            threading.Thread(target=lambda k=k, c=c, s=s: sent.__setitem__(k, drag(c, s, seconds, rate, k / n)))
            for k, (c, s) in enumerate(zip(clients, sessions))
        ]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        for s in sessions:
            s.wait_idle(120)
        t_done = time.perf_counter()
        lat = np.concatenate([np.asarray(s.latencies) for s in sessions]) * 1e3
        move = np.concatenate([np.asarray(s.move_latencies) for s in sessions]) * 1e3
        return {
            "n": n,
            "sent": sum(sent),
            "solved": len(lat),
            "dropped": sum(s.metrics.dropped_drags for s in sessions),
            "p50": float(np.percentile(lat, 50)),
            "p95": float(np.percentile(lat, 95)),
            "max": float(lat.max()),
            "move_p50": float(np.percentile(move, 50)),
            "move_p95": float(np.percentile(move, 95)),
            "loop_p95": float(np.percentile(np.asarray(loop) * 1e3, 95)),
            "loop_max": float(max(loop) * 1e3),
            "drain": t_done - t_drag - seconds,
            "rss": rss,
        }
    finally:
        stop.set()
        sampler.join(5)
        for c in clients:
            c.close()
        planner.stop()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--browsers", type=int, nargs="+", default=[10, 30])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rate", type=float, default=20.0, help="drag updates per second and browser")
    args = ap.parse_args()
    results = [run(n, args.seconds, args.rate) for n in [1, *args.browsers]]
    base = results[0]
    print(
        f"{args.seconds:g} s of dragging at {args.rate:g} updates/s per browser; latencies in ms "
        "(drag event received -> re-solved scene sent)"
    )
    print(
        f"{'browsers':>8} {'sent':>6} {'solved':>6} {'dropped':>7} {'p50':>7} {'p95':>7} {'max':>7} "
        f"{'x p50':>6} {'move p50':>8} {'p95':>6} {'loop p95':>8} {'max':>6} {'drain s':>7} {'RSS MB':>16}"
    )
    for r in results:
        mem = [m for _, m in r["rss"]]
        print(
            f"{r['n']:8d} {r['sent']:6d} {r['solved']:6d} {r['dropped']:7d} {r['p50']:7.1f} {r['p95']:7.1f} "
            f"{r['max']:7.1f} {r['p50'] / base['p50']:6.2f} {r['move_p50']:8.1f} {r['move_p95']:6.1f} "
            f"{r['loop_p95']:8.1f} {r['loop_max']:6.1f} {r['drain']:7.2f} "
            f"{mem[0]:5.0f} -> {max(mem):4.0f} -> {mem[-1]:4.0f}"
        )
    for r in results[1:]:
        trace = " ".join(f"{t:.0f}s:{m:.0f}" for t, m in r["rss"][:: max(1, len(r["rss"]) // 12)])
        print(f"RSS over time, {r['n']} browsers [s:MB]: {trace}")
    print(
        f"median of the per-load p50 ratios to one browser: "
        f"{statistics.median(r['p50'] / base['p50'] for r in results[1:]):.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
