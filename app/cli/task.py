"""``graspless task``: a manipulation task in, the planned manipulation (and a picture) out.

    graspless task assets/tasks/ex2-next-face.json -o ex2.manipulation.json --plot ex2.png

Bad input (the task, its scenario) is reported naming the key: exit status 2
and nothing written.  A task without a plan (unreachable, or the budget
spent first) is written with its reason and how close the search came, exit
status 1; a planned one, exit status 0.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from app.cli.bounds import MAX_WORKERS, WORKERS
from app.cli.common import atomic_write, warn_skipped_keys

HELP = "plan a whole manipulation from a start pose to a goal pose (slides, tumbles, pivots, regrasps)"


def configure(p: argparse.ArgumentParser) -> None:
    """Add the options of ``graspless task`` to its parser."""
    p.add_argument("task", metavar="TASK.json", help="a graspless-task/1 file")
    p.add_argument(
        "-o", "--output", metavar="MANIPULATION.json", required=True, help="the graspless-manipulation/1 file to write"
    )
    p.add_argument("--plot", metavar="FILE.html|FILE.png", help="also write the picture (plotly HTML, or PNG)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no summary")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the plans on this Dask cluster (tcp://HOST:PORT)")
    p.add_argument(
        "--workers",
        type=WORKERS,
        metavar="N",
        help=f"spread the plans over a local Dask cluster of N processes (default: this process)"
        f"; at most {MAX_WORKERS}",
    )


def _say(text: str) -> None:
    sys.stderr.write(text + "\n")


def _fail(message: str) -> int:
    _say(f"graspless task: {message}")
    return 2


def _check_options(args: argparse.Namespace) -> str | None:
    plot = Path(args.plot) if args.plot else None
    if plot is not None and plot.suffix.lower() not in (".html", ".png"):
        return f"--plot {plot}: the file must end in .html or .png"
    if args.workers is not None and args.workers < 0:
        return f"--workers: must be 0 or more, got {args.workers}"
    for target in (Path(args.output), plot):
        if target is not None and target.is_dir():
            return f"{target}: is a directory, not a file"
    return None


def _write_plot(result: Any, target: Path) -> None:
    from solver.task import plot

    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    try:
        plot.write(result, tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _summary(result: Any, out: Path, plot: Path | None) -> str:
    s = result.search
    spent = f"{s['solves']} plans, {s['candidates']} candidate sequences, {s['seconds']:.1f} s"
    wrote = f"wrote {out}" + (f" and {plot}" if plot is not None else "")
    if result.totals is None:
        return f"{result.task.name or 'task'}: {result.status}: {result.reason} ({spent}); {wrote}"
    t = result.totals
    return (
        f"{result.task.name or 'task'}: planned, {t.primitives} primitives, {t.regrasps} regrasps, "
        f"{t.switches} switches, least z {t.least_stability:.4g}, cost {t.cost:g} ({spent}); {wrote}"
    )


def run(args: argparse.Namespace) -> int:
    """Plan the task; write the manipulation file (and the picture)."""
    from solver.errors import ClusterError
    from solver.studies.executor import Executor
    from solver.task.search import plan_task
    from solver.task.task_file import TaskError, read_task

    problem = _check_options(args)
    if problem is not None:
        return _fail(problem)
    try:
        task = read_task(args.task)
    except TaskError as exc:
        _say(f"{args.task}: {exc}")
        return 2
    warn_skipped_keys(args.task, [f"scenario.{k}" for k in task.scenario.unknown_keys])
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        # a counter, not a bar: the search usually ends far inside its budget
        bar = tqdm(unit="plan", desc=f"task (budget {task.budget.solves} plans)", file=sys.stderr)

    def progress(done: int, _total: int) -> None:
        if bar is not None:
            bar.update(max(done - bar.n, 0))

    workers = 0 if args.scheduler is None and args.workers is None else args.workers
    try:
        with Executor(scheduler=args.scheduler, workers=workers) as ex:
            result = plan_task(task, executor=ex, progress=progress)
    except ClusterError as exc:  # the cluster cannot be reached or started
        return _fail(f"--{exc.key}: {exc.reason}")
    finally:
        if bar is not None:
            bar.close()
    out = Path(args.output)
    atomic_write(out, result.to_json() + "\n")
    plot = Path(args.plot) if args.plot else None
    if plot is not None:
        _write_plot(result, plot)
    if not args.quiet:
        _say(_summary(result, out, plot))
    return 0 if result.planned else 1
