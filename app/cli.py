"""The ``graspless`` command: ``solve`` scenario files into plan files, ``serve`` the planner."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import solver
from solver import GrasplessError, ScenarioError
from solver.scenario import ASSETS_DIR

from .summary import summary

DEFAULT_SCENARIO = ASSETS_DIR / "scenarios" / "ex1-pinch.json"


def _atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and a rename: never half-written."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def plan_name(scenario_path: Path) -> str:
    """``NAME.plan.json`` for ``NAME.json``."""
    name = scenario_path.name
    stem = name[: -len(".json")] if name.endswith(".json") else scenario_path.stem
    return f"{stem}.plan.json"


def cmd_solve(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.scenarios]
    out = Path(args.output) if args.output else None
    if len(paths) > 1 and out is None:
        print("graspless solve: with several scenarios, -o DIR names the folder for the plans", file=sys.stderr)
        return 2
    if len(paths) > 1 and out is not None and out.exists() and not out.is_dir():
        print(f"graspless solve: -o {out}: not a directory", file=sys.stderr)
        return 2
    # Read and check every scenario before anything is solved or written.
    scenarios = []
    failed = False
    for p in paths:
        try:
            scenarios.append(solver.load_scenario(p))
        except ScenarioError as exc:
            print(f"{p}: {exc}", file=sys.stderr)
            failed = True
    if failed:
        return 2
    plans = []
    for p, sc in zip(paths, scenarios):
        try:
            plans.append(solver.plan(sc, exhaustive=args.exhaustive))
        except GrasplessError as exc:
            print(f"{p}: {exc}", file=sys.stderr)
            return 2 if isinstance(exc, ScenarioError) else 1
    texts = [pl.to_json() + "\n" for pl in plans]
    report = sys.stderr if out is None else sys.stdout
    if len(paths) == 1:
        if out is None:
            sys.stdout.write(texts[0])
        else:
            target = out / plan_name(paths[0]) if out.is_dir() else out
            _atomic_write(target, texts[0])
            print(f"wrote {target}", file=report)
    else:
        assert out is not None
        names = [plan_name(p) for p in paths]
        if len(set(names)) != len(names):
            print("graspless solve: two scenarios share a file name; their plans would overwrite", file=sys.stderr)
            return 2
        for name, text in zip(names, texts):
            _atomic_write(out / name, text)
        print(f"wrote {len(names)} plans to {out}/", file=report)
    if not args.quiet:
        for p, pl in zip(paths, plans):
            print(summary(pl, str(p)), file=report)
            print(file=report)
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from .server import serve

    scenario = Path(args.scenario) if args.scenario else DEFAULT_SCENARIO
    try:
        solver.load_scenario(scenario)
    except ScenarioError as exc:
        print(f"{scenario}: {exc}", file=sys.stderr)
        return 2
    return serve(scenario, host=args.host, port=args.port)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="graspless",
        description="Finger control modes for graspless manipulation (Maeda & Arai).",
    )
    ap.add_argument("--version", action="version", version=f"graspless {solver.__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("solve", help="determine the control modes of scenario files")
    s.add_argument("scenarios", nargs="+", metavar="SCENARIO.json")
    s.add_argument("-o", "--output", metavar="OUT",
                   help="plan file (one scenario) or folder for NAME.plan.json files")
    s.add_argument("--exhaustive", action="store_true",
                   help="solve every combination instead of pruning by the monotonicity properties")
    s.add_argument("-q", "--quiet", action="store_true", help="no summary, only the plan JSON")
    s.set_defaults(func=cmd_solve)
    v = sub.add_parser("serve", help="start the web planner")
    v.add_argument("scenario", nargs="?", metavar="SCENARIO.json",
                   help="scenario to open (default: the paper's Example 1 pinch)")
    v.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    v.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    v.set_defaults(func=cmd_serve)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
