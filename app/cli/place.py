"""``graspless place``: where to put fingers for the best stability (``graspless-placement/1``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from app.cli.bounds import BUDGET, MAX_BUDGET
from app.cli.common import atomic_write, input_path, warn_skipped_keys
from app.cli.study_options import (
    OptionError,
    add_common,
    check_workers,
    fail,
    int_list,
    progress_bar,
    study_error_message,
)

HELP = "search finger placements for the largest stability within a budget of solves"


def configure(p: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    p.add_argument("scenario", metavar="SCENARIO.json", help="a scenario file, or a preset by name (ex1-pinch)")
    p.add_argument("--fingers", metavar="0,1", help="the fingers to place (default: all)")
    p.add_argument(
        "--budget", type=BUDGET, default=2000, metavar="N", help=f"most solves (default 2000; at most {MAX_BUDGET})"
    )
    p.add_argument("--allow-faces", metavar="0,3,...", help="faces the fingers may go on (default: all)")
    add_common(p, workers="a local Dask cluster, one per core")


def run(args: argparse.Namespace) -> int:
    """Search and write the placements; the exit status."""
    import solver
    from solver.studies.executor import Executor
    from solver.studies.placement import _check, place
    from solver.studies.surface_points import StudyError, candidates, reach_of

    try:
        check_workers(args)
        fingers = int_list(args.fingers, "--fingers")
        faces = int_list(args.allow_faces, "--allow-faces")
        scenario = solver.load_scenario(input_path(args.scenario))
        warn_skipped_keys(args.scenario, scenario.unknown_keys)
        _check(scenario, fingers, args.budget)
        import numpy as np

        from solver.studies.surface_points import default_margin

        margin = default_margin(scenario.body) if args.margin is None else args.margin
        if not margin >= 0.0:
            raise StudyError("margin", f"must be 0 or more, got {args.margin}")
        reach = reach_of(scenario, margin)
        candidates(scenario.body, 64, margin, np.random.default_rng(0), faces, reach)  # room on the faces?
    except OptionError as exc:
        return fail("place", str(exc))
    except StudyError as exc:
        return fail("place", study_error_message(exc))
    except solver.ScenarioError as exc:
        return fail("place", f"{args.scenario}: {exc}")
    update, close = progress_bar(args.quiet, args.budget, "solve")
    try:
        with Executor(scheduler=args.scheduler, workers=args.workers) as ex:
            result = place(
                scenario, fingers, args.budget, faces, args.seed, margin=args.margin, executor=ex, progress=update
            )
    finally:
        close()
    atomic_write(Path(args.output), json.dumps(result.to_dict(), indent=1, allow_nan=False) + "\n")
    if not args.quiet:
        best = result.best
        what = f"best z = {best.result.stability:.4g} on faces {list(best.faces)}" if best else "nothing stable found"
        print(f"wrote {args.output}: {len(result.placements)} placements, {result.solves} solves, {what}")
    return 0
