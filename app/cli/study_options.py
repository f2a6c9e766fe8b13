"""What ``graspless map`` and ``graspless place`` share: options, option errors, progress, the executor.

Light on purpose (``--help`` imports it): the solver, tqdm and Dask only inside the functions.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

from app.cli.bounds import MAX_SEED, SEED, WORKERS, workers_help

#: A study's option key (``StudyError.key``) -> the command-line option that sets it.
OPTION = {
    "finger": "--finger",
    "fingers": "--fingers",
    "samples": "--samples",
    "margin": "--margin",
    "budget": "--budget",
    "allow_faces": "--allow-faces",
    "workers": "--workers",
    "seed": "--seed",
}


class OptionError(ValueError):
    """A bad command-line option: the message names it."""


def add_common(p: argparse.ArgumentParser, workers: str = "chosen from the size of the work") -> None:
    """Add the options ``map`` and ``place`` share; ``workers``: what ``--workers`` defaults to, in words."""
    p.add_argument(
        "--margin",
        type=float,
        metavar="M",
        help="least distance of a point from its face's edges, metres (default: 2%% of the largest extent)",
    )
    p.add_argument(
        "--seed", type=SEED, default=0, metavar="S", help=f"seed of the point sampling (default 0; 0 to {MAX_SEED})"
    )
    p.add_argument("--scheduler", metavar="ADDR", help="run on an existing Dask cluster (tcp://HOST:PORT)")
    p.add_argument("--workers", type=WORKERS, metavar="N", help=workers_help(workers))
    p.add_argument("-o", "--output", required=True, metavar="FILE.json", help="the result file")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")


def int_list(text: str | None, option: str) -> list[int] | None:
    """``"0,1"`` -> [0, 1]; None stays None; anything else is an ``OptionError`` naming ``option``."""
    if text is None:
        return None
    try:
        return [int(t) for t in text.split(",") if t.strip() != ""]
    except ValueError:
        raise OptionError(f"{option}: must be comma-separated whole numbers, got {text!r}") from None


def fail(command: str, message: str) -> int:
    """Print ``graspless COMMAND: MESSAGE`` on stderr; the exit status 2."""
    print(f"graspless {command}: {message}", file=sys.stderr)
    return 2


def study_error_message(exc: Any) -> str:
    """Put a ``StudyError`` in the command line's terms (``--finger: ...``)."""
    return f"{OPTION.get(exc.key, exc.key)}: {exc.reason}"


def progress_bar(
    quiet: bool, total: int, unit: str, desc: str | None = None
) -> tuple[Callable[[int, int], None], Callable[[], None]]:
    """Open a tqdm bar on stderr (silent when ``quiet``): ``(update(done, total), close())``.

    ``desc``: the words before the bar (where the work runs and why).  Quiet: no bar, and no tqdm import.
    """
    if quiet:
        return (lambda _done, _total: None), (lambda: None)
    from tqdm import tqdm

    bar = tqdm(total=total, unit=unit, file=sys.stderr, desc=desc)

    def update(done: int, _total: int) -> None:
        bar.update(max(done - bar.n, 0))

    return update, bar.close


def check_workers(args: argparse.Namespace) -> None:
    """Refuse a negative ``--workers`` (``OptionError``)."""
    if args.workers is not None and args.workers < 0:
        raise OptionError(f"--workers: must be 0 or more, got {args.workers}")


def where(args: argparse.Namespace, items: int, seconds_per_item: float) -> Any:
    """Choose where the study runs from ``--scheduler``, ``--workers`` and the size of the work.

    Returns a ``solver.studies.where.Choice`` (its ``line`` goes before the progress bar).
    """
    from solver.studies.where import choose

    return choose(items, seconds_per_item, scheduler=args.scheduler, workers=args.workers)
