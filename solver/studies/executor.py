"""The one executor of studies: Dask, a local cluster by default or an existing one by address.

Batches, maps, placements and long sweeps all hand their tasks to
:class:`Executor`; the tasks are module-level functions (Dask pickles them by
reference) of picklable arguments, so they run the same in this process, in a
``distributed.LocalCluster`` of processes, or on a cluster started with
``dask scheduler`` / ``dask worker ADDRESS``.

    with Executor(workers=2) as ex:
        for outcome in ex.map(solve_one, items, progress=bar_update, chunk_size=None):
            ...  # outcomes in completion order; outcome.index says which item

Failures, and what happens to them:

- ``fn`` raising for an item: that item's ``Outcome`` carries ``error``
  (``"ScenarioError: fingers[1].point: ..."``); the other items go on.  The
  exception is caught on the worker, so a deterministic bad input is not
  retried.
- a worker dying (killed, out of memory, its machine gone): the scheduler
  gives its unfinished tasks to the other workers, up to
  ``distributed.scheduler.allowed-failures`` times (default 3) per task; a
  task that fails as a whole (not inside ``fn``) is resubmitted ``retries``
  times (Dask's ``retries=``).  Only then do its items get an ``error``.
- a scheduler that cannot be reached within ``connect_timeout`` seconds (or
  has no worker by then), or a local cluster that does not start:
  ``ClusterError`` naming the setting.

``pool=True`` runs the tasks on ``workers`` local processes forked from this
one (the standard library's ``ProcessPoolExecutor`` with the ``fork`` start
method) instead of a Dask cluster: they start in milliseconds, with the
solver imported and whatever this process has built, where a local Dask
cluster takes seconds (``solver.studies.where`` chooses between them).  A pool
process dying ends its tasks with an ``error``; nothing is retried.

Many small tasks (a plan takes not much longer than a Dask task's
scheduling) go in chunks: ``chunk_size=N`` sends N items per Dask task,
``chunk_size=None`` picks a size from the number of items and of worker
threads (:func:`auto_chunk_size`).  Outcomes are still one per item.
"""

from __future__ import annotations

import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from solver.errors import ClusterError

T = TypeVar("T")
R = TypeVar("R")

#: Dask settings of the local cluster's workers: no statistical profiler (it samples the running task's
#: stack every 10 ms for a dashboard the local cluster does not start, taking CPU from the tasks).
LOCAL_WORKER_CONFIG: dict[str, object] = {"distributed.worker.profile.enabled": False}

#: Largest chunk ``auto_chunk_size`` picks (keeps the progress bar moving and the tail short).
MAX_AUTO_CHUNK = 64


@dataclass(frozen=True)
class Outcome(Generic[R]):
    """One item's result: ``value`` when ``fn`` returned, ``error`` (the message) when it raised.

    ``seconds``: the time ``fn`` took on the worker; ``worker``: the worker's
    address (``tcp://HOST:PORT``), ``pid:N`` in a forked local process, ``local``
    in this process, ``""`` when the task never ran to the end (its worker lost).
    """

    index: int
    value: R | None
    error: str | None
    seconds: float
    worker: str


def _where() -> str:
    """Return the address of the Dask worker running this code, or ``pid:N`` in a forked local process."""
    if "distributed" in sys.modules:  # a Dask worker has it; a forked process need not import it
        from distributed import get_worker

        try:
            return str(get_worker().address)
        except ValueError:
            pass
    return f"pid:{os.getpid()}"


def _run_one(fn: Callable[[T], R], index: int, item: T, where: str) -> Outcome[R]:
    start = time.perf_counter()
    try:
        value = fn(item)
    except Exception as exc:  # a bad input is a line in the results, never the end of the run
        return Outcome(index, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - start, where)
    return Outcome(index, value, None, time.perf_counter() - start, where)


def _run_chunk(fn: Callable[[T], R], chunk: Sequence[tuple[int, T]]) -> list[Outcome[R]]:
    """Run the Dask task: ``fn`` over one chunk of ``(index, item)`` pairs, one Outcome each."""
    where = _where()
    return [_run_one(fn, i, item, where) for i, item in chunk]


def chunked(items: Sequence[T], size: int) -> list[list[T]]:
    """``items`` cut in consecutive pieces of ``size`` (the last one may be shorter), in order."""
    if size < 1:
        raise ValueError(f"chunk_size: must be 1 or more, got {size}")
    return [list(items[k : k + size]) for k in range(0, len(items), size)]


def auto_chunk_size(n_items: int, n_threads: int) -> int:
    """Items per task for ``n_items`` small tasks on ``n_threads`` worker threads.

    With tasks of about the cost ``t`` of an item's scheduling overhead ``O``
    (plans and their scheduling are of one order), the wall time of ``n`` items
    in chunks of ``k`` on ``T`` threads is about ``(n t + (n / k) O) / T``
    plus a tail of half a chunk, ``k t / 2``; the best ``k`` is then
    ``sqrt(2 n O / (T t))`` ~ ``sqrt(2 n / T)``. Capped at ``MAX_AUTO_CHUNK``
    and so that every thread gets a chunk; at least 1.
    """
    if n_items <= 0:
        return 1
    threads = max(n_threads, 1)
    best = math.ceil(math.sqrt(2 * n_items / threads))
    return max(1, min(MAX_AUTO_CHUNK, best, n_items // threads))


class Executor:
    """Runs tasks on Dask: ``scheduler`` an address (``tcp://HOST:PORT``) or None for a local cluster.

    ``workers`` is the local cluster's number of worker processes (default: one
    per core); it is ignored with ``scheduler``. ``workers=0`` runs the tasks in
    this process, one after another, with no cluster (the same task code path).
    ``pool=True`` (with ``workers`` > 0): forked local processes instead of a local cluster.
    ``retries``: Dask's ``retries=`` for each submitted task;
    ``connect_timeout``: seconds to wait for the scheduler.
    """

    def __init__(
        self,
        scheduler: str | None = None,
        workers: int | None = None,
        *,
        pool: bool = False,
        retries: int = 2,
        connect_timeout: float = 10.0,
    ) -> None:
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
            raise ClusterError("workers", f"must be an integer 0 or more, got {workers!r}")
        if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
            raise ClusterError("scheduler", f"must be an address such as tcp://127.0.0.1:8786, got {scheduler!r}")
        if retries < 0:
            raise ClusterError("retries", f"must be 0 or more, got {retries}")
        self.scheduler = scheduler.strip() if scheduler is not None else None
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        self.retries = retries
        self.connect_timeout = connect_timeout
        self.pool = pool and self.scheduler is None and self.workers > 0
        self._client: Any = None
        self._cluster: Any = None
        self._pool: Any = None

    def __enter__(self) -> Executor:
        """Connect to the scheduler, or start the local cluster (none for ``workers=0``)."""
        if self.scheduler is not None:
            self._client = self._connect(self.scheduler)
        elif self.pool:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("fork"))
        elif self.workers > 0:
            import logging

            import dask.config
            from distributed import Client, LocalCluster

            try:
                with warnings.catch_warnings(), dask.config.set(LOCAL_WORKER_CONFIG):
                    # "Port 8787 is already in use": another cluster's, not ours
                    warnings.filterwarnings("ignore", message="Port .* is already in use")
                    self._cluster = LocalCluster(
                        n_workers=self.workers,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=logging.ERROR,
                    )
                self._client = Client(self._cluster)
            except Exception as exc:
                self.close()
                raise ClusterError(
                    "workers",
                    f"a local Dask cluster of {self.workers} worker(s) did not start: {type(exc).__name__}: {exc}",
                ) from None
        return self

    def _connect(self, address: str) -> Any:
        from distributed import Client

        try:
            client = Client(address, timeout=f"{self.connect_timeout}s")
        except Exception as exc:  # OSError / TimeoutError for no scheduler there, ValueError for a bad address
            raise ClusterError(
                "scheduler",
                f"cannot reach a Dask scheduler at {address!r} within {self.connect_timeout:g} s "
                f"({type(exc).__name__}: {exc}); start one with `dask scheduler` and workers with "
                f"`dask worker {address}`",
            ) from None
        try:
            client.wait_for_workers(1, timeout=self.connect_timeout)
        except Exception:  # TimeoutError: tasks would wait for ever
            client.close()
            raise ClusterError(
                "scheduler",
                f"the Dask scheduler at {address!r} has no workers "
                f"(none came within {self.connect_timeout:g} s); start some with "
                f"`dask worker {address}`",
            ) from None
        return client

    def __exit__(self, *exc: object) -> None:
        """Close the executor (``close``)."""
        self.close()

    def close(self) -> None:
        """Close the client and the local cluster, quietly (an existing cluster keeps running)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is None and self._cluster is None:
            return  # this process or a pool: no Dask, so no logging to quieten (nor to import)
        import logging

        log = logging.getLogger("distributed")
        level = log.level
        if self._cluster is not None:
            log.setLevel(logging.ERROR)  # the local cluster's own silencing ends before its closing messages
        try:
            if self._client is not None:
                self._client.close()
                self._client = None
            if self._cluster is not None:
                self._cluster.close()
                self._cluster = None
        finally:
            log.setLevel(level)

    @property
    def description(self) -> str:
        """Where the work runs, in words."""
        if self.scheduler is not None:
            return f"Dask cluster at {self.scheduler}"
        if self.pool:
            return f"{self.workers} local process(es)"
        return f"local Dask cluster, {self.workers} worker(s)" if self.workers else "this process"

    @property
    def distributed(self) -> bool:
        """Whether the tasks go to other processes (a Dask cluster, or forked ones; False: this process)."""
        return self._client is not None or self._pool is not None

    @property
    def forked(self) -> bool:
        """Whether the tasks go to processes forked from this one (they inherit what it has built)."""
        return self._pool is not None

    @property
    def threads(self) -> int:
        """Worker threads the tasks can use now (1 in this process)."""
        if self._pool is not None:
            return self.workers
        if self._client is None:
            return 1
        return max(1, sum(self._client.nthreads().values()))

    def preload(self, *modules: str) -> None:
        """Import ``modules`` on every worker now (so the first tasks do not pay for the imports)."""
        import importlib

        for name in modules:
            if self._client is None:  # in this process, and before the pool forks its processes
                importlib.import_module(name)
            else:
                self._client.run(importlib.import_module, name)

    def map(
        self,
        fn: Callable[[T], R],
        items: Iterable[T],
        progress: Callable[[int, int], None] | None = None,
        chunk_size: int | None = 1,
    ) -> Iterator[Outcome[R]]:
        """``fn`` over ``items``, one Outcome per item, yielded in completion order.

        ``progress(done, total)`` is called after each yielded Outcome.
        ``chunk_size``: items per Dask task (None: :func:`auto_chunk_size`).
        Stopping the iteration early cancels the tasks not yet done.
        """
        todo = list(enumerate(items))
        total = len(todo)
        if self._pool is not None:
            size = auto_chunk_size(total, self.threads) if chunk_size is None else chunk_size
            yield from self._map_pool(fn, chunked(todo, size), total, progress)
            return
        if self._client is None:
            for done, (i, item) in enumerate(todo, start=1):
                yield _run_one(fn, i, item, "local")
                if progress is not None:
                    progress(done, total)
            return
        size = auto_chunk_size(total, self.threads) if chunk_size is None else chunk_size
        yield from self._map_cluster(fn, chunked(todo, size), total, progress)

    def _map_pool(
        self,
        fn: Callable[[T], R],
        chunks: list[list[tuple[int, T]]],
        total: int,
        progress: Callable[[int, int], None] | None,
    ) -> Iterator[Outcome[R]]:
        from concurrent.futures import as_completed

        futures = {self._pool.submit(_run_chunk, fn, chunk): k for k, chunk in enumerate(chunks)}
        done = 0
        try:
            for fut in as_completed(futures):
                chunk = chunks[futures[fut]]
                try:
                    outcomes: list[Outcome[R]] = fut.result()
                except Exception as exc:  # BrokenProcessPool: a process died (killed, out of memory)
                    message = f"{type(exc).__name__}: {exc}"
                    outcomes = [Outcome(i, None, message, 0.0, "") for i, _ in chunk]
                for o in outcomes:
                    done += 1
                    yield o
                    if progress is not None:
                        progress(done, total)
        finally:
            for fut in futures:
                fut.cancel()

    def _map_cluster(
        self,
        fn: Callable[[T], R],
        chunks: list[list[tuple[int, T]]],
        total: int,
        progress: Callable[[int, int], None] | None,
    ) -> Iterator[Outcome[R]]:
        from distributed import as_completed

        futures = self._client.map(_run_chunk, [fn] * len(chunks), chunks, pure=False, retries=self.retries)
        which = {f.key: k for k, f in enumerate(futures)}
        done = 0
        try:
            for fut in as_completed(futures):
                chunk = chunks[which[fut.key]]
                try:
                    outcomes: list[Outcome[R]] = fut.result()
                except Exception as exc:  # the task failed as a whole: its worker lost too often, retries spent
                    message = f"{type(exc).__name__}: {exc}"
                    outcomes = [Outcome(i, None, message, 0.0, "") for i, _ in chunk]
                fut.release()
                for o in outcomes:
                    done += 1
                    yield o
                    if progress is not None:
                        progress(done, total)
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                self._client.cancel(pending)
