"""Solving off the event loop, newest request only.

``LatestOnly`` runs one job at a time per browser on a shared thread pool.
While a job runs, further requests overwrite one pending slot, so a burst of
drag updates costs one solve for the newest position, never a queue; the
last request (e.g. the end of a drag) is always run.

``route`` (optional) picks the executor for each job when it is started, so a
browser whose solves have become slow can be moved to a pool of its own and
never hold up the others (``app.web.replan``).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from concurrent.futures import Executor
from typing import Generic, TypeVar

log = logging.getLogger(__name__)

R = TypeVar("R")


class LatestOnly(Generic[R]):
    """Run ``fn(request)`` on ``executor``, one at a time, coalescing to the newest request.

    ``merge(old, new)`` combines a pending request with a newer one (default:
    keep the newer); use it to keep flags such as "notify the user".
    """

    def __init__(
        self,
        executor: Executor,
        fn: Callable[[R], None],
        merge: Callable[[R, R], R] | None = None,
        route: Callable[[], Executor] | None = None,
    ) -> None:
        self._executor = executor
        self._route = route
        self._current: Executor = executor
        self._fn = fn
        self._merge = merge
        self._lock = threading.Lock()
        self._idle = threading.Condition(self._lock)
        self._pending: R | None = None
        self._has_pending = False
        self._running = False
        self._closed = False
        self.submitted = 0
        self.coalesced = 0
        self.ran = 0

    def submit(self, request: R) -> None:
        """Ask for ``fn(request)``: run at once, or merged into the one pending slot."""
        with self._lock:
            if self._closed:
                return
            self.submitted += 1
            if self._has_pending:
                self.coalesced += 1
                assert self._pending is not None
                request = self._merge(self._pending, request) if self._merge else request
            self._pending, self._has_pending = request, True
            if self._running:
                return
            self._running = True
        self._start()

    def _pick(self) -> Executor:
        if self._route is None:
            return self._executor
        try:
            return self._route()
        except Exception:
            log.exception("routing failed")
            return self._executor

    def _start(self) -> None:
        """Submit the drain loop (``_running`` is set); on a shut-down executor, give up quietly."""
        ex = self._pick()
        try:
            self._current = ex
            ex.submit(self._drain)
        except RuntimeError:  # executor shut down
            with self._lock:
                self._running = False
                self._pending, self._has_pending = None, False
                self._idle.notify_all()

    def _drain(self) -> None:
        while True:
            with self._lock:
                if not self._has_pending or self._closed:
                    self._running = False
                    self._pending, self._has_pending = None, False
                    self._idle.notify_all()
                    return
                req = self._pending
                self._pending, self._has_pending = None, False
            try:
                assert req is not None
                self._fn(req)
            except Exception:  # a job must never kill the worker
                log.exception("planner job failed")
            finally:
                with self._lock:
                    self.ran += 1
                    move = self._has_pending and not self._closed and self._route is not None
            if move and self._pick() is not self._current:
                self._start()  # the next job belongs to another pool: hand over (still _running)
                return

    def busy(self) -> bool:
        """Whether a job runs or waits."""
        with self._lock:
            return self._running or self._has_pending

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until no job runs or waits; False on timeout."""
        with self._idle:
            return self._idle.wait_for(lambda: not (self._running or self._has_pending), timeout)

    def close(self) -> None:
        """Drop the pending job and take no more (a running one finishes)."""
        with self._lock:
            self._closed = True
            self._pending, self._has_pending = None, False
            self._idle.notify_all()
