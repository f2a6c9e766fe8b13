"""Benchmark: the planner's memory over rounds of browsers that come and go, and the cap on browsers.

    python benchmarks/bench_sessions.py [--rounds 5] [--browsers 20] [--no-release]
    python benchmarks/bench_sessions.py --cap 32 --browsers 150 --rounds 1

Starts a ``Planner`` in this process and, round after round, connects
``--browsers`` fake browsers (``tests.viser_client.ViserWsClient``: viser's
wire protocol, no Chromium), waits until each has its first plan, closes them
all and waits until every session has gone.  Printed per round: the process's
resident memory (RSS) with the browsers connected and after they left, and
how many browsers were refused by the cap (``--cap``, default: as many as the
round has).  ``--no-release`` turns off handing memory back when a browser
leaves (``app.web.admission.release_memory``), the baseline: run both, one
after the other, and compare the RSS after the last round.
"""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import app.web.server as server_module
from app.web.admission import Admission
from app.web.server import Planner
from tests.viser_client import ViserWsClient

PINCH = Path(__file__).resolve().parent.parent / "assets" / "scenarios" / "ex1-pinch.json"


def rss_mb() -> float:
    """Return this process's resident memory [MiB]."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def one_round(planner: Planner, n: int) -> tuple[float, int]:
    """Connect ``n`` browsers, wait for their plans, close them; (RSS with them [MiB], browsers refused)."""
    clients = [ViserWsClient(planner.port) for _ in range(n)]
    admitted = min(n, planner.admission.max_sessions)
    planner.wait_for_session(admitted, 300)
    for s in list(planner.sessions.values()):
        s.wait_idle(300)
    refused = sum(1 for c in clients if c.error is not None)
    with_them = rss_mb()
    for c in clients:
        c.close()
    with planner._lock:
        planner._lock.wait_for(lambda: not planner.sessions, 300)
    return with_them, refused


def main() -> int:
    """Run the rounds and print the memory."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--browsers", type=int, default=20)
    ap.add_argument("--cap", type=int, default=None, help="--max-sessions (default: --browsers)")
    ap.add_argument("--no-release", action="store_true", help="the baseline: no memory handed back")
    args = ap.parse_args()
    released = threading.Semaphore(0)
    release = server_module.release_memory

    def counted() -> None:
        if not args.no_release:
            release()
        released.release()

    server_module.release_memory = counted
    cap = args.cap or args.browsers
    planner = Planner(PINCH, port=0, admission=Admission(max_sessions=cap))
    try:
        print(f"start: RSS {rss_mb():.0f} MiB (release {'off' if args.no_release else 'on'}, cap {cap})")
        for r in range(args.rounds):
            with_them, refused = one_round(planner, args.browsers)
            for _ in range(min(args.browsers, cap)):
                released.acquire(timeout=300)
            print(
                f"round {r + 1}: {args.browsers} browsers ({refused} refused by the cap): RSS {with_them:.0f} MiB "
                f"with them, {rss_mb():.0f} MiB after they left"
            )
    finally:
        planner.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
