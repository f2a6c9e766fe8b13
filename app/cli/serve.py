"""``graspless serve``: the web planner."""

from __future__ import annotations

import argparse
import sys

from app.cli.common import input_path

HELP = "start the web planner"


def configure(v: argparse.ArgumentParser) -> None:
    v.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO.json",
        help="scenario file or preset name to open (default: the paper's Example 1 pinch)",
    )
    v.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    v.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    v.add_argument(
        "--no-auth",
        action="store_true",
        help="no token even when listening beyond loopback (the Origin check stays; see docs/guide/security.md)",
    )


def run(args: argparse.Namespace) -> int:
    import solver
    from app.web.server import serve
    from solver import ScenarioError
    from solver.io.scenario import ASSETS_DIR

    scenario = input_path(args.scenario) if args.scenario else ASSETS_DIR / "scenarios" / "ex1-pinch.json"
    try:
        solver.load_scenario(scenario)
    except ScenarioError as exc:
        print(f"{scenario}: {exc}", file=sys.stderr)
        return 2
    return serve(scenario, host=args.host, port=args.port, auth=False if args.no_auth else None)
