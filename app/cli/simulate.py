"""``graspless simulate``: execute a plan in MuJoCo and measure it against z (``graspless-simulation/1``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from app.cli.bounds import MAX_SEED, MAX_WORKERS, SEED, WORKERS
from app.cli.common import atomic_write, warn_skipped_keys
from app.cli.study_options import OptionError, check_workers, fail, progress_bar

HELP = "execute a plan in MuJoCo: does it work, and how much disturbance does it take?"


def configure(p: argparse.ArgumentParser) -> None:
    """Add the command's options to ``p``."""
    p.add_argument("scenario", metavar="SCENARIO.json")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--plan", metavar="PLAN.json", help="execute this plan's best (default: plan first)")
    which.add_argument("--combination", metavar="F,P,...", help="execute these modes, one per finger (F or P)")
    p.add_argument(
        "--disturbances",
        type=int,
        default=0,
        metavar="N",
        help="directions of the disturbance study, each threshold found by bisection (default 0: none)",
    )
    p.add_argument("--seconds", type=float, default=1.0, metavar="T", help="seconds of motion (default 1)")
    p.add_argument(
        "--seed", type=SEED, default=0, metavar="S", help=f"seed of the study's directions (default 0; 0 to {MAX_SEED})"
    )
    p.add_argument(
        "--no-compare", action="store_true", help="do not run the other combinations (with 1 mm calibration offset)"
    )
    p.add_argument(
        "--cone",
        choices=("pyramidal", "elliptic"),
        default="pyramidal",
        help="MuJoCo's friction cones (default pyramidal; elliptic: the circular Coulomb cone)",
    )
    p.add_argument("--plot", metavar="F.html|F.png", help="also write a plot of the run (plotly)")
    p.add_argument("--scheduler", metavar="ADDR", help="run on an existing Dask cluster (tcp://HOST:PORT)")
    p.add_argument(
        "--workers",
        type=WORKERS,
        metavar="N",
        help=f"local worker processes (default: one per core with a study, else 0: in this process)"
        f"; at most {MAX_WORKERS}",
    )
    p.add_argument("-o", "--output", required=True, metavar="SIM.json", help="the result file")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")


def _read_plan(path: str) -> dict[str, Any]:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise OptionError(f"--plan: cannot read {path}: {exc}") from None
    if not isinstance(data, dict):
        raise OptionError(f"--plan: {path} does not hold a JSON object")
    return data


def _prepare(args: argparse.Namespace) -> Any:
    """Every check before anything runs (``OptionError``, ``ScenarioError``, ``SimulationError``)."""
    import solver
    from solver.sim.simulate import SimOptions, prepare

    check_workers(args)
    if args.plot is not None and Path(args.plot).suffix.lower() not in (".html", ".png"):
        raise OptionError(f"--plot: must end in .html or .png, got {args.plot!r}")
    scenario = solver.load_scenario(args.scenario)
    warn_skipped_keys(args.scenario, scenario.unknown_keys)
    plan_file = _read_plan(args.plan) if args.plan is not None else None
    options = SimOptions(args.disturbances, args.seconds, not args.no_compare, args.seed, Path(args.scenario).stem)
    settings = solver.SimSettings(cone=args.cone)
    return prepare(scenario, plan_file=plan_file, combination=args.combination, options=options, settings=settings)


def _option(key: str) -> str:
    """Name a ``SimulationError``'s key in the command line's terms (``--plan plan.best.modes``, ``--seconds``)."""
    if key.startswith("plan."):
        return f"--plan {key}"
    for option in ("combination", "disturbances", "seconds", "seed", "cone"):
        if key == option or key.startswith(f"{option}["):
            return f"--{key}"
    return key


def _summary(data: dict[str, Any], path: str) -> str:
    run = data["runs"][0]
    modes = "/".join(run["modes"]) or "no fingers"
    verdict = "success" if run["success"] else ("followed the plan" if run["followed"] else "failed")
    z = run["stability"]
    text = f"wrote {path}: {modes} {verdict}, z = {z:.4g}" if z is not None else f"wrote {path}: {modes} {verdict}"
    if run["failure"]:
        text += f" ({run['failure']['reason']} at {run['failure']['time']:.3g} s)"
    study = run["disturbance"]
    if study is not None:
        text += f"; simulated threshold min {study['min']:.4g}, median {study['median']:.4g} over {study['directions']}"
        if run["stability_bracket"] is not None:
            lo, hi = run["stability_bracket"]
            text += f" (bracket on the true stability [{lo:.4g}, {hi:.4g}])"
    others = data["runs"][1:]
    if others:
        ok = sum(1 for r in others if r["success"])
        text += f"; {len(others)} combinations with 1 mm offset: {ok} succeed"
    return text


def run(args: argparse.Namespace) -> int:
    """Check everything, run the check (on the executor), write the result (and the plot); the exit status."""
    import solver
    from solver.errors import ClusterError
    from solver.sim.simulate import execute
    from solver.studies.executor import Executor

    try:
        req = _prepare(args)
    except OptionError as exc:
        return fail("simulate", str(exc))
    except solver.ScenarioError as exc:
        return fail("simulate", f"{args.scenario}: {exc}")
    except solver.SimulationError as exc:
        return fail("simulate", f"{_option(exc.key)}: {exc.reason}")
    workers = args.workers if args.workers is not None else (None if args.disturbances > 0 else 0)
    update, close = progress_bar(args.quiet, req.jobs, "run")
    try:
        with Executor(scheduler=args.scheduler, workers=workers) as ex:
            if ex.distributed:
                ex.preload("solver.sim.study")
            sim = execute(req, ex, progress=update)
    except ClusterError as exc:
        return fail("simulate", f"--{exc.key}: {exc.reason}")
    finally:
        close()
    data = sim.to_dict()
    if args.plot is not None:
        from app.cli.map_plot import write_figure
        from app.cli.simulate_plot import simulation_figure

        write_figure(simulation_figure(data), Path(args.plot))
    atomic_write(Path(args.output), json.dumps(data, indent=1, allow_nan=False) + "\n")
    if not args.quiet:
        sys.stdout.write(_summary(data, args.output) + "\n")
    return 0
