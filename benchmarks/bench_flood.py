"""Benchmark: what one flooding browser costs the others.

    python benchmarks/bench_flood.py [--browsers 20] [--seconds 10] [--flood 4000]

Starts a ``Planner`` in this process with ``--browsers`` fake browsers
(``tests.viser_client.ViserWsClient``) dragging finger 0 at 20 updates per
second (as ``bench_load.py`` does), three times: alone (the baseline), with
one more browser sending drag updates at ``--flood`` per second, and the same
with the message guard off (``app.web.flood``: its rate set beyond any
flood), which is how the planner was before.  Printed per run: the others'
drag latency p50 / p95 (event received -> re-solved scene sent) and its ratio
to the baseline, and what happened to the flooding browser.  Not a test: the
machine is shared, so only the ratios within one run mean something.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

import app.web.flood as flood
from app.web.server import Planner
from benchmarks.bench_load import PINCH, drag
from tests.viser_client import ViserWsClient


def flooder(client: ViserWsClient, session: Any, rate: float, stop: threading.Event) -> int:
    """Drag updates at ``rate`` per second until ``stop`` or the planner closes the connection; updates sent."""
    point = session.state.good.pose.to_world(np.array([0.0, 0.6, 0.5]))
    owner, name = str(session.client.client_id), "/object/fingers/0/sphere"
    t0, k = time.perf_counter(), 0
    try:
        while not stop.is_set():
            client.drag(name, "update", point, owner)
            k += 1
            ahead = t0 + k / rate - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)
    except Exception:
        pass  # closed by the planner
    return k


def run(n: int, seconds: float, flood_rate: float | None) -> dict[str, Any]:
    """``n`` dragging browsers for ``seconds``, with one flooding at ``flood_rate`` (None: no flood)."""
    planner = Planner(PINCH, port=0)
    clients: list[ViserWsClient] = []
    try:
        for k in range(n + (flood_rate is not None)):  # one at a time: no handshake waits behind many
            clients.append(ViserWsClient(planner.port))
            planner.wait_for_session(k + 1, timeout=120)
        sessions = list(planner.sessions.values())
        for s in sessions:
            s.wait_idle(60)
        by_id = {s.client.client_id: s for s in sessions}
        order = sorted(by_id)
        stop = threading.Event()
        sent = [0]
        th_flood = None
        if flood_rate is not None:
            fs = by_id[order[-1]]
            fc = clients[-1]
            th_flood = threading.Thread(target=lambda: sent.__setitem__(0, flooder(fc, fs, flood_rate, stop)))
            th_flood.start()
        others = [by_id[k] for k in order[:n]]
        threads = [
            threading.Thread(target=drag, args=(c, s, seconds, 20.0, k / n))
            for k, (c, s) in enumerate(zip(clients[:n], others))
        ]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        stop.set()
        if th_flood is not None:
            th_flood.join(30)
        for s in others:
            s.wait_idle(120)
        lat = np.concatenate([np.asarray(s.latencies) for s in others]) * 1e3
        closed = clients[-1].error is not None if flood_rate is not None else False
        return {
            "p50": float(np.percentile(lat, 50)),
            "p95": float(np.percentile(lat, 95)),
            "flood_sent": sent[0],
            "flood_closed": closed,
        }
    finally:
        for c in clients:
            c.close()
        planner.stop()


def main() -> int:
    """Run the three loads and print the others' latencies."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--browsers", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--flood", type=float, default=4000.0, help="the flooding browser's updates per second")
    args = ap.parse_args()
    base = run(args.browsers, args.seconds, None)
    guarded = run(args.browsers, args.seconds, args.flood)
    rate = flood.MAX_MESSAGE_RATE
    flood.MAX_MESSAGE_RATE = 1e12  # the guard off: as before
    try:
        unguarded = run(args.browsers, args.seconds, args.flood)
    finally:
        flood.MAX_MESSAGE_RATE = rate
    print(f"{args.browsers} browsers dragging at 20 updates/s for {args.seconds:g} s; latencies of the others in ms")
    for label, r in (("no flood", base), ("flood, guard on", guarded), ("flood, guard off", unguarded)):
        extra = "" if label == "no flood" else f"; flooder sent {r['flood_sent']}, closed: {r['flood_closed']}"
        print(
            f"{label:>17}: p50 {r['p50']:7.1f} ({r['p50'] / base['p50']:.2f}x)  "
            f"p95 {r['p95']:7.1f} ({r['p95'] / base['p95']:.2f}x){extra}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
