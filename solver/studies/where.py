"""Where a study runs when the user does not say: chosen from the size of the work.

    choice = choose(items=500, seconds_per_item=MAP_POINT_SECONDS)
    with choice.executor() as ex:      # this process, forked local processes, or a local Dask cluster
        ...
    choice.reason                      # "about 1.2 s of work: 2 local processes pay for themselves"

The three places, and when each pays on a machine of ``cores`` cores:

- this process: no start-up at all; right for work of less than ``SMALL_SECONDS``
  (a second process would save less than it costs to start and to feed);
- local processes forked from this one (``Executor(pool=True)``): they start in a
  few milliseconds with everything already imported and built, so they pay from a
  fraction of a second of work on;
- a local Dask cluster (``Executor(workers=N)``): about 2 s to start its scheduler and
  worker processes (each imports the solver again), so only for work of
  ``LARGE_SECONDS`` or more, where it costs under a percent and its resilience (lost
  workers' tasks rerun, memory limits) is worth having;
- a Dask cluster at an address: whenever it is asked for (``scheduler``).

Where ``fork`` is not available (Windows, and macOS where forking a process with
threads is unsafe) the forked pool is replaced by this process for medium work.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass

from solver.studies.executor import Executor

#: Estimated seconds of one item's work in this process: a map point (most points of a map have no
#: equilibrium and cost far less than a stable one) and a sweep's sample (exhaustive search).
MAP_POINT_SECONDS = 0.0025
SWEEP_SAMPLE_SECONDS = 0.008
#: Below this much estimated work the study runs in this process.
SMALL_SECONDS = 0.25
#: From this much estimated work on, a local Dask cluster instead of forked processes.
LARGE_SECONDS = 300.0


@dataclass(frozen=True)
class Choice:
    """Where a study runs: ``kind`` ``"process"``, ``"pool"``, ``"cluster"`` (local) or ``"address"``.

    ``workers``: local processes (0 for this process); ``scheduler``: the address for ``"address"``;
    ``reason``: why, in words, for the progress line.
    """

    kind: str
    workers: int
    scheduler: str | None
    reason: str

    def executor(self) -> Executor:
        """Return the (not yet entered) ``Executor`` of this choice."""
        if self.kind == "address":
            return Executor(scheduler=self.scheduler)
        return Executor(workers=self.workers, pool=self.kind == "pool")

    @property
    def where(self) -> str:
        """Where, in a few words (``"2 local processes"``)."""
        if self.kind == "address":
            return f"Dask cluster at {self.scheduler}"
        if self.kind == "process":
            return "this process"
        noun = "process" if self.workers == 1 else "processes"
        return f"{self.workers} local {noun}" if self.kind == "pool" else f"local Dask cluster of {self.workers}"

    @property
    def line(self) -> str:
        """``where (reason)``: the progress line's words."""
        return f"{self.where} ({self.reason})"


def cores() -> int:
    """Return the number of cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def can_fork() -> bool:
    """Whether forked local processes are safe here (Linux and the like; not Windows nor macOS)."""
    import multiprocessing  # here: a study run in this process (``--workers 0``) needs none of it

    return "fork" in multiprocessing.get_all_start_methods() and sys.platform != "darwin"


def _seconds(value: float) -> str:
    return f"about {value:.2g} s of work" if value < 10 else f"about {value:.0f} s of work"


def choose(  # noqa: PLR0911 - one return per place, each with its reason
    items: int,
    seconds_per_item: float,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    n_cores: int | None = None,
    fork: bool | None = None,
) -> Choice:
    """Choose where ``items`` items of about ``seconds_per_item`` each run (see the module's docstring).

    ``scheduler`` (an address) and ``workers`` (0: this process; N: N local processes) are the user's
    options and win over the size of the work; with ``workers`` N the size still decides between
    forked processes and a local Dask cluster.  ``n_cores`` and ``fork`` default to this machine's.
    """
    if scheduler is not None:
        return Choice("address", 0, scheduler, "asked for")
    total = max(items, 0) * seconds_per_item
    n = cores() if n_cores is None else n_cores
    if workers == 0:
        return Choice("process", 0, None, "asked for")
    forks = can_fork() if fork is None else fork
    if workers is not None:
        if total >= LARGE_SECONDS or not forks:
            return Choice("cluster", workers, None, f"asked for; {_seconds(total)}")
        return Choice("pool", workers, None, f"asked for; {_seconds(total)}")
    if n < 2 or items < 2:
        return Choice("process", 0, None, f"{_seconds(total)}, one core")
    if total < SMALL_SECONDS:
        return Choice("process", 0, None, f"{_seconds(total)}: too little for other processes to pay")
    if total >= LARGE_SECONDS:
        return Choice("cluster", n, None, f"{_seconds(total)}: a Dask cluster's start-up is small beside it")
    if not forks:
        return Choice("process", 0, None, f"{_seconds(total)}: no fork here, and a Dask cluster takes seconds")
    return Choice("pool", min(n, items), None, f"{_seconds(total)}: processes forked from this one pay")
