"""``graspless serve``: the web planner, until Ctrl-C (it prints its address)."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from pathlib import Path

from app.cli.bounds import MAX_PORT, PORT, Bounded
from app.cli.common import input_path, warn_skipped_keys
from app.web.admission import MAX_SESSIONS, MAX_SESSIONS_LIMIT, Admission

HELP = "start the web planner"


def configure(v: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    v.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO.json",
        help="scenario file or preset name to open (default: the paper's Example 1 pinch)",
    )
    v.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    v.add_argument("--port", type=PORT, default=8080, help=f"port (default 8080; 0 to {MAX_PORT}, 0: any free one)")
    v.add_argument(
        "--no-auth",
        action="store_true",
        help="no token even when listening beyond loopback (the Origin check stays, and browsers must reach the "
        "planner by an IP address, this machine's name or an --allow-host name; see docs/guide/security.md)",
    )
    v.add_argument(
        "--allow-host",
        action="append",
        default=[],
        metavar="NAME",
        help="with --no-auth: a host name browsers may reach the planner by (repeatable)",
    )
    v.add_argument(
        "--max-sessions",
        type=Bounded(1, MAX_SESSIONS_LIMIT, "browsers"),
        default=MAX_SESSIONS,
        metavar="N",
        help=f"browsers served at once; one more is told the planner is full (default {MAX_SESSIONS}; "
        f"at most {MAX_SESSIONS_LIMIT})",
    )


def run(args: argparse.Namespace) -> int:
    """Check the scenario, then serve it."""
    import solver
    from solver import ScenarioError
    from solver.io.scenario import ASSETS_DIR

    scenario = input_path(args.scenario) if args.scenario else ASSETS_DIR / "scenarios" / "ex1-pinch.json"
    try:
        warn_skipped_keys(scenario, solver.load_scenario(scenario).unknown_keys)
    except ScenarioError as exc:
        print(f"{scenario}: {exc}", file=sys.stderr)
        return 2
    return serve(
        scenario,
        host=args.host,
        port=args.port,
        auth=False if args.no_auth else None,
        admission=Admission(allowed_hosts=tuple(args.allow_host), max_sessions=args.max_sessions),
    )


def serve(
    scenario_path: Path,
    host: str = "127.0.0.1",
    port: int = 8080,
    *,
    auth: bool | None = None,
    admission: Admission | None = None,
) -> int:
    """Start the planner, print its address (with the token, if one is needed) and block until Ctrl-C."""
    from app.web.server import Planner
    from solver import ScenarioError

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        planner = Planner(scenario_path, host=host, port=port, auth=auth, admission=admission or Admission())
    except ScenarioError as exc:
        print(f"{scenario_path}: {exc}")
        return 2
    except OSError as exc:
        print(f"graspless serve: cannot listen on {host}:{port}: {exc}")
        return 1
    print(f"graspless planner: {planner.url}  (scenario {scenario_path}; Ctrl-C to stop)", flush=True)
    stop = threading.Event()

    def on_signal(signum: int, frame: object) -> None:
        del signum, frame
        stop.set()

    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
    try:
        while not stop.wait(0.5):
            pass
        print("\nstopping", flush=True)
    except KeyboardInterrupt:
        print("\nstopping", flush=True)
    finally:
        planner.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
