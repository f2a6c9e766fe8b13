"""``graspless sweep``: a sweep file in, a schedule file (and a plot) out.

    graspless sweep assets/sweeps/ex2-tumble.json -o tumble.schedule.json --plot tumble.html

Bad input (the sweep, its scenario, a sample whose scenario breaks the
contract) is reported naming the key and the sample: exit status 2 and
nothing written.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from app.cli.bounds import WORKERS, workers_help
from app.cli.common import atomic_write, input_path, warn_skipped_keys

HELP = "solve a sweep along a manipulation and schedule the modes with the fewest switches"


def configure(s: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    s.add_argument("sweep", metavar="SWEEP.json", help="a graspless-sweep/1 file, or a preset by name (ex2-tumble)")
    s.add_argument(
        "-o", "--output", metavar="SCHEDULE.json", required=True, help="the graspless-schedule/1 file to write"
    )
    s.add_argument("--plot", metavar="FILE.html|FILE.png", help="also write the plot (plotly HTML, or PNG)")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no summary")
    s.add_argument("--scheduler", metavar="ADDRESS", help="run the samples on this Dask cluster (tcp://HOST:PORT)")
    s.add_argument(
        "--workers",
        type=WORKERS,
        metavar="N",
        help=workers_help("chosen from the size of the work"),
    )
    s.add_argument(
        "--warm",
        action="store_true",
        help="start each sample's LPs from its neighbour's along the path (faster; the same statuses, modes "
        "and stabilities to rounding, but where several commands are optimal another may be written)",
    )


def _write_plot(result: object, target: Path) -> None:
    from solver.studies import sweep_plot

    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        sweep_plot.write(result, tmp)  # type: ignore[arg-type]
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _option_problem(args: argparse.Namespace, plot: Path | None) -> str | None:
    """Say what is wrong with the options (nothing is read or written then); None if nothing."""
    if plot is not None and plot.suffix.lower() not in (".html", ".png"):
        return f"--plot {plot}: the file must end in .html or .png"
    if args.workers is not None and args.workers < 0:
        return f"--workers: must be 0 or more, got {args.workers}"
    for target in (Path(args.output), plot):
        if target is not None and target.is_dir():
            return f"{target}: is a directory, not a file"
    return None


def _solve(args: argparse.Namespace, sw: Any) -> Any:
    """Solve the sweep's samples (a tqdm bar on stderr unless quiet) in this process or on Dask."""
    from solver.studies.sweep import sweep
    from solver.studies.where import SWEEP_SAMPLE_SECONDS, choose

    choice = choose(sw.samples, SWEEP_SAMPLE_SECONDS, scheduler=args.scheduler, workers=args.workers)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=sw.samples, unit="sample", desc=f"sweep on {choice.line}", file=sys.stderr)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.update(done - bar.n)

    try:
        with choice.executor() as ex:
            return sweep(sw, executor=ex, progress=progress, warm=args.warm)
    finally:
        if bar is not None:
            bar.close()


def run(args: argparse.Namespace) -> int:
    """Solve the sweep and write its schedule (and plot); the exit status."""
    from solver.io.known_keys import unknown_keys
    from solver.studies.sweep import SweepError, read_sweep

    plot = Path(args.plot) if args.plot else None
    problem = _option_problem(args, plot)
    if problem is not None:
        print(f"graspless sweep: {problem}", file=sys.stderr)
        return 2
    try:
        sw = read_sweep(input_path(args.sweep, "sweep"))
        warn_skipped_keys(args.sweep, [f"scenario.{k}" for k in unknown_keys(sw.read)])
    except SweepError as exc:
        print(f"{args.sweep}: {exc}", file=sys.stderr)
        return 2
    try:
        result = _solve(args, sw)
    except SweepError as exc:
        print(f"{args.sweep}: {exc}", file=sys.stderr)
        return 2
    except (OSError, TimeoutError) as exc:  # the cluster cannot be reached or started
        print(f"graspless sweep: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    out = Path(args.output)
    atomic_write(out, result.to_json() + "\n")
    if plot is not None:
        _write_plot(result, plot)
    if not args.quiet:
        print(
            f"{sw.name or args.sweep}: {result.status}, {result.switches} switches "
            f"(following the per-sample best: {result.best_switches}); wrote {out}"
            + (f" and {plot}" if plot is not None else ""),
            file=sys.stderr,
        )
    return 0
