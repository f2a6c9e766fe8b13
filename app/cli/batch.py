"""``graspless batch``: many scenario and sweep files solved on Dask, one result each plus summary.jsonl."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from app.cli.bounds import MAX_WORKERS, WORKERS
from app.cli.common import warn_skipped_keys

HELP = "solve many scenario / sweep files (or folders of them) on a local or existing Dask cluster"


def configure(s: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    s.add_argument(
        "inputs",
        nargs="+",
        metavar="INPUT",
        help="scenario files, sweep files, or folders of them (searched recursively)",
    )
    s.add_argument(
        "-o",
        "--output",
        metavar="OUTDIR",
        required=True,
        help="folder for NAME.plan.json / NAME.schedule.json and summary.jsonl",
    )
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask cluster's scheduler, e.g. tcp://127.0.0.1:8786 (default: a local one)",
    )
    s.add_argument(
        "--workers",
        type=WORKERS,
        metavar="N",
        help=f"worker processes of the local cluster (default: one per core; 0: in this process)"
        f"; at most {MAX_WORKERS}",
    )
    s.add_argument(
        "--chunk-size",
        type=int,
        metavar="K",
        help="inputs per Dask task (default: picked from the number of inputs and workers)",
    )
    s.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="how long to wait for the scheduler given by --scheduler (default 10)",
    )
    s.add_argument("--force", action="store_true", help="solve again inputs whose results are up to date")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")


def _check(args: argparse.Namespace) -> str | None:
    """Say what is wrong with the command line (nothing is solved or written then); None if nothing."""
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        return f"-o {out}: not a directory"
    if args.workers is not None and args.workers < 0:
        return f"--workers: must be 0 or more, got {args.workers}"
    if args.chunk_size is not None and args.chunk_size < 1:
        return f"--chunk-size: must be 1 or more, got {args.chunk_size}"
    if not args.timeout > 0:
        return f"--timeout: must be more than 0 seconds, got {args.timeout}"
    if args.scheduler is not None and args.workers is not None:
        return "--workers: the local cluster's size; with --scheduler the cluster has its own workers"
    return None


def _report(report: Any, description: str) -> None:
    """Print the failed inputs and the counts on stderr."""
    for line in report.lines:
        if line["error"] is not None:
            print(f"{line['input']}: {line['error']}", file=sys.stderr)
    print(
        f"{report.solved} solved, {report.skipped} up to date, {report.failed} failed "
        f"({description}); summary in {report.summary_path}",
        file=sys.stderr,
    )


#: How many files' skipped keys ``_warn_skipped_keys`` names one by one (then a count of the rest).
SKIPPED_FILES_SHOWN = 10


def _warn_skipped_keys(inputs: list[Any]) -> None:
    """Warn of the scenario files' keys this version does not know (the first files by name, then a count)."""
    from solver.io.known_keys import unknown_keys
    from solver.studies.batch import SCENARIO

    found = [(inp.path, keys) for inp in inputs if inp.kind == SCENARIO and (keys := unknown_keys(inp.data or {}))]
    for path, keys in found[:SKIPPED_FILES_SHOWN]:
        warn_skipped_keys(path, keys)
    if len(found) > SKIPPED_FILES_SHOWN:
        print(
            f"graspless: warning: {len(found) - SKIPPED_FILES_SHOWN} more files hold keys this version does not know",
            file=sys.stderr,
        )


def run(args: argparse.Namespace) -> int:
    """Solve the inputs on Dask; the exit status (2 if any failed)."""
    from tqdm import tqdm

    from solver.errors import ClusterError
    from solver.studies.batch import collect_inputs, run_batch
    from solver.studies.executor import Executor

    problem = _check(args)
    if problem is not None:
        print(f"graspless batch: {problem}", file=sys.stderr)
        return 2
    out = Path(args.output)
    inputs = collect_inputs(args.inputs, outdir=out)
    if not inputs:
        print("graspless batch: no scenario or sweep files among the inputs", file=sys.stderr)
        return 2
    _warn_skipped_keys(inputs)
    bar: Any = None

    def ready(n: int) -> None:
        nonlocal bar
        bar = tqdm(total=n, unit="input", disable=args.quiet, file=sys.stderr, desc="batch")

    def step(done: int, total: int) -> None:
        if bar is not None:
            bar.update(done - bar.n)

    try:
        with Executor(scheduler=args.scheduler, workers=args.workers, connect_timeout=args.timeout) as ex:
            report = run_batch(
                inputs, out, ex, force=args.force, progress=step, chunk_size=args.chunk_size, on_ready=ready
            )
    except ClusterError as exc:
        print(f"graspless batch: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"graspless batch: interrupted; the results so far and their summary are in {out}", file=sys.stderr)
        return 130
    finally:
        if bar is not None:
            bar.close()
    if not args.quiet:
        _report(report, ex.description)
    return 2 if report.failed else 0
