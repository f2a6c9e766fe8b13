"""The one executor of studies: Dask, a local cluster by default or an existing one by address.

Batches, maps, placements and long sweeps all hand their tasks to
:class:`Executor`; the tasks are module-level functions (Dask pickles them by
reference) of picklable arguments, so they run the same in this process, in a
``distributed.LocalCluster`` of processes, or on a cluster started with
``dask scheduler`` / ``dask worker ADDRESS``.

    with Executor(workers=2) as ex:
        for outcome in ex.map(solve_one, items):
            ...  # outcomes in completion order; outcome.index says which item
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

T = TypeVar("T")
R = TypeVar("R")


@dataclass(frozen=True)
class Outcome(Generic[R]):
    """One task's result: ``value`` when it ran, ``error`` (the message) when it raised."""

    index: int
    value: R | None
    error: str | None
    seconds: float
    worker: str


def _timed(fn: Callable[[T], R], item: T) -> tuple[R, float, str]:
    """Run ``fn(item)`` and say how long it took and where (the worker's address, or ``local``)."""
    start = time.perf_counter()
    value = fn(item)
    try:
        from distributed import get_worker

        where = str(get_worker().address)
    except (ImportError, ValueError):
        where = "local"
    return value, time.perf_counter() - start, where


class Executor:
    """Runs tasks on Dask: ``scheduler`` an address (``tcp://HOST:PORT``) or None for a local cluster.

    ``workers`` is the local cluster's number of worker processes (default: one
    per core); it is ignored with ``scheduler``. ``workers=0`` runs the tasks in
    this process, one after another, with no cluster (the same task code path).
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        if workers is not None and workers < 0:
            raise ValueError(f"workers: must be 0 or more, got {workers}")
        self.scheduler = scheduler
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> Executor:
        if self.scheduler is not None:
            from distributed import Client

            self._client = Client(self.scheduler, timeout="20s")
        elif self.workers > 0:
            from distributed import Client, LocalCluster

            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    @property
    def description(self) -> str:
        if self.scheduler is not None:
            return f"Dask cluster at {self.scheduler}"
        return f"local Dask cluster, {self.workers} worker(s)" if self.workers else "this process"

    def map(self, fn: Callable[[T], R], items: Iterable[T],
            progress: Callable[[int, int], None] | None = None) -> Iterator[Outcome[R]]:
        """``fn`` over ``items``, yielded in completion order; a task that raises is an Outcome with ``error``."""
        todo = list(items)
        done = 0
        if self._client is None:
            for i, item in enumerate(todo):
                yield self._outcome_local(fn, i, item)
                done += 1
                if progress is not None:
                    progress(done, len(todo))
            return
        from distributed import as_completed

        futures = {self._client.submit(_timed, fn, item, pure=False): i for i, item in enumerate(todo)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                value, seconds, where = fut.result()
                yield Outcome(i, value, None, seconds, where)
            except Exception as exc:  # a bad input is a line in the results, never the end of the run
                yield Outcome(i, None, f"{type(exc).__name__}: {exc}", 0.0, "")
            done += 1
            if progress is not None:
                progress(done, len(todo))

    @staticmethod
    def _outcome_local(fn: Callable[[T], R], i: int, item: T) -> Outcome[R]:
        try:
            value, seconds, where = _timed(fn, item)
            return Outcome(i, value, None, seconds, where)
        except Exception as exc:
            return Outcome(i, None, f"{type(exc).__name__}: {exc}", 0.0, "local")
