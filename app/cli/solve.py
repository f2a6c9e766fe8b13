"""``graspless solve``: scenario files in, plan files out."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.common import atomic_write, bad_path_name, input_path, plan_name, warn_skipped_keys

if TYPE_CHECKING:
    from solver import Plan, Scenario

HELP = "determine the control modes of scenario files"


def configure(s: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    s.add_argument(
        "scenarios", nargs="+", metavar="SCENARIO.json", help="scenario files, or presets by name (ex1-pinch)"
    )
    s.add_argument("-o", "--output", metavar="OUT", help="plan file (one scenario) or folder for NAME.plan.json files")
    s.add_argument(
        "--exhaustive",
        action="store_true",
        help="solve every combination instead of pruning by the monotonicity properties",
    )
    s.add_argument(
        "--all-combinations",
        action="store_true",
        default=None,
        help="list every combination in the plan (default: all up to 10 fingers; above, the decided "
        "ones and a summary)",
    )
    s.add_argument("-q", "--quiet", action="store_true", help="no summary, only the plan JSON")
    a = s.add_argument_group("reading the plan")
    a.add_argument(
        "--analyse",
        "--analyze",
        action="store_true",
        help="add the f_com band, the bracket on the true stability, the limiting disturbance "
        "and the internal-force witnesses",
    )
    a.add_argument(
        "--band-fraction",
        type=float,
        default=0.1,
        metavar="B",
        help="the f_com band keeps z >= (1 - B) z* (default 0.1)",
    )
    a.add_argument(
        "--bracket-seconds",
        type=float,
        default=1.0,
        metavar="S",
        help="time budget of the stability bracket per plan (default 1 s)",
    )
    o = s.add_argument_group("objective")
    o.add_argument(
        "--objective",
        choices=("max-stability", "min-force"),
        default="max-stability",
        help="max-stability (the paper) or min-force: least total command at z >= --min-stability",
    )
    o.add_argument("--min-stability", type=float, metavar="Z", help="the stability floor of --objective min-force")


class _Stop(Exception):
    """Stop before anything (more) is written: print ``lines`` on stderr, exit with ``status``."""

    def __init__(self, status: int, *lines: str) -> None:
        super().__init__(*lines)
        self.status, self.lines = status, lines


def run(args: argparse.Namespace) -> int:
    """Solve the scenario files and write their plans (and summaries); the exit status."""
    try:
        paths, out = _paths(args)
        plans = _plans(args, _scenarios(paths))
        _write(args, paths, out, plans)
    except _Stop as stop:
        for line in stop.lines:
            print(line, file=sys.stderr)
        return stop.status
    return 0


def _paths(args: argparse.Namespace) -> tuple[list[Path], Path | None]:
    """Return the scenario paths and the output path, checked with the options."""
    problem = _check_options(args)
    if problem:
        raise _Stop(2, f"graspless solve: {problem}")
    paths = [input_path(p) for p in args.scenarios]
    out = Path(args.output) if args.output else None
    if len(paths) > 1 and out is None:
        raise _Stop(2, "graspless solve: with several scenarios, -o DIR names the folder for the plans")
    if len(paths) > 1 and out is not None and out.exists() and not out.is_dir():
        raise _Stop(2, f"graspless solve: -o {out}: not a directory")
    bad = [msg for msg in (bad_path_name(p) for p in [*paths, *([out] if out else [])]) if msg]
    if bad:
        raise _Stop(2, *(f"graspless solve: {msg}" for msg in bad))
    return paths, out


def _scenarios(paths: list[Path]) -> list[tuple[Path, Scenario]]:
    """Read and check every scenario before anything is solved or written (each bad one is reported)."""
    import solver
    from solver import ScenarioError

    scenarios, errors = [], []
    for p in paths:
        try:
            scenarios.append((p, solver.load_scenario(p)))
            warn_skipped_keys(p, scenarios[-1][1].unknown_keys)
        except ScenarioError as exc:
            errors.append(f"{p}: {exc}")
    if errors:
        raise _Stop(2, *errors)
    return scenarios


def _plans(args: argparse.Namespace, scenarios: list[tuple[Path, Scenario]]) -> list[Plan]:
    """Plan each scenario with the options; the first failure stops."""
    import solver
    from solver import GrasplessError, ScenarioError
    from solver.analysis.settings import AnalysisSettings

    settings = AnalysisSettings(band_fraction=args.band_fraction, bracket_seconds=args.bracket_seconds)
    plans = []
    for p, sc in scenarios:
        try:
            plans.append(
                solver.plan(
                    sc,
                    exhaustive=args.exhaustive,
                    analyse=args.analyse,
                    settings=settings,
                    objective=args.objective,
                    min_stability=args.min_stability,
                    all_combinations=args.all_combinations,
                )
            )
        except GrasplessError as exc:
            raise _Stop(2 if isinstance(exc, ScenarioError) else 1, f"{p}: {exc}") from None
    return plans


def _write(args: argparse.Namespace, paths: list[Path], out: Path | None, plans: list[Plan]) -> None:
    """Write the plans (stdout, a file or a folder), then the summaries."""
    from app.cli.summary import summary

    texts = [pl.to_json() + "\n" for pl in plans]
    report = sys.stderr if out is None else sys.stdout
    if len(paths) == 1:
        if out is None:
            sys.stdout.write(texts[0])
        else:
            target = out / plan_name(paths[0]) if out.is_dir() else out
            atomic_write(target, texts[0])
            print(f"wrote {target}", file=report)
    else:
        assert out is not None
        names = [plan_name(p) for p in paths]
        if len(set(names)) != len(names):
            raise _Stop(2, "graspless solve: two scenarios share a file name; their plans would overwrite")
        for name, text in zip(names, texts, strict=True):
            atomic_write(out / name, text)
        print(f"wrote {len(names)} plans to {out}/", file=report)
    if not args.quiet:
        for p, pl in zip(paths, plans, strict=True):
            print(summary(pl, str(p)), file=report)
            print(file=report)


def _check_options(args: argparse.Namespace) -> str | None:
    """Say why the analysis or objective options are off (naming the option); None if they are not."""
    import math

    if not (math.isfinite(args.band_fraction) and 0.0 <= args.band_fraction < 1.0):
        return f"--band-fraction: must be in [0, 1), got {args.band_fraction}"
    if not (math.isfinite(args.bracket_seconds) and args.bracket_seconds >= 0.0):
        return f"--bracket-seconds: must be a number of seconds >= 0, got {args.bracket_seconds}"
    if args.objective == "min-force":
        z = args.min_stability
        if z is None:
            return "--min-stability: --objective min-force needs a stability floor Z"
        if not (math.isfinite(z) and z >= 0.0):
            return f"--min-stability: must be a finite number >= 0, got {z}"
    elif args.min_stability is not None:
        return "--min-stability: only with --objective min-force"
    return None
