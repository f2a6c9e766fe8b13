"""``graspless map``: the stability of one finger painted over the object's faces (``graspless-map/1``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from app.cli.bounds import MAX_SAMPLES, SAMPLES
from app.cli.common import atomic_write, input_path, warn_skipped_keys
from app.cli.study_options import (
    OptionError,
    add_common,
    check_workers,
    fail,
    int_list,
    progress_bar,
    study_error_message,
    where,
)

HELP = "the best stability with one finger at many points of the surface (a stability map)"


def configure(p: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    p.add_argument("scenario", metavar="SCENARIO.json", help="a scenario file, or a preset by name (ex1-pinch)")
    p.add_argument("--finger", type=int, required=True, metavar="I", help="the finger to move (0-based)")
    p.add_argument(
        "--samples",
        type=SAMPLES,
        default=500,
        metavar="N",
        help=f"number of points (default 500; at most {MAX_SAMPLES})",
    )
    p.add_argument(
        "--allow-faces", metavar="0,3,...", help="faces the points may lie on (default: every face a fingertip reaches)"
    )
    p.add_argument("--plot", metavar="F.html|F.png", help="also write a 3D plot of the map (plotly)")
    add_common(p)


def run(args: argparse.Namespace) -> int:
    """Compute and write the map (and its plot); the exit status."""
    import solver
    from solver.studies.stability_map import check_finger, stability_map
    from solver.studies.surface_points import StudyError, reach_of, surface_points
    from solver.studies.where import MAP_POINT_SECONDS

    try:
        check_workers(args)
        if args.plot is not None and Path(args.plot).suffix.lower() not in (".html", ".png"):
            raise OptionError(f"--plot: must end in .html or .png, got {args.plot!r}")
        faces = int_list(args.allow_faces, "--allow-faces")
        scenario = solver.load_scenario(input_path(args.scenario))
        warn_skipped_keys(args.scenario, scenario.unknown_keys)
        check_finger(scenario, args.finger)
        reach = reach_of(scenario, args.margin)
        surface = surface_points(scenario.body, args.samples, args.margin, args.seed, faces, reach)  # before work
    except OptionError as exc:
        return fail("map", str(exc))
    except StudyError as exc:
        return fail("map", study_error_message(exc))
    except solver.ScenarioError as exc:
        return fail("map", f"{args.scenario}: {exc}")
    choice = where(args, args.samples, MAP_POINT_SECONDS)
    update, close = progress_bar(args.quiet, args.samples, "point", f"map on {choice.line}")
    try:
        with choice.executor() as ex:
            result = stability_map(
                scenario,
                args.finger,
                args.samples,
                args.margin,
                args.seed,
                allow_faces=faces,
                executor=ex,
                progress=update,
                surface=surface,
            )
    finally:
        close()
    data = result.to_dict()
    text = json.dumps(data, indent=1, allow_nan=False) + "\n"
    if args.plot is not None:
        from app.cli.map_plot import map_figure, write_figure

        write_figure(map_figure(data), Path(args.plot))
    atomic_write(Path(args.output), text)
    if not args.quiet:
        z = result.stability
        stable = int((z == z).sum())
        best = f", best z = {float(max(z[z == z])):.4g}" if stable else ""
        print(f"wrote {args.output}: {len(z)} points, {stable} stable{best} ({result.seconds:.2f} s)")
    return 0
