"""One BLAS thread while the solver plans: its products are small, and OpenBLAS's threads cost more than they give.

The method's matrices are a few dozen rows wide (a block's basis is 18 x 18, a tableau row 18 x 88 at 12
fingers), far below the size at which OpenBLAS's threads pay: each product waits for the other thread
to wake, and on a busy machine for a free core (docs/dev/performance.md, "One BLAS thread").
``one_thread()`` limits the BLAS libraries numpy loaded (threadpoolctl) to one thread while the
solver plans and restores their setting when the last caller leaves; nested and concurrent uses share
one limit.  With OpenBLAS's pthreads build the limit set so reaches the calls of the thread that set it
and of those started later, not threads already running: a program that plans on several threads sets
``OPENBLAS_NUM_THREADS=1`` before numpy loads, as the ``graspless`` command and planner do (``app``).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

_lock = threading.Lock()
_depth = 0
_controller: Any = None
_limiter: Any = None


def _reset_in_child() -> None:
    """Give a forked child a limit count of its own (the parent's lock may have been held at the fork)."""
    global _lock, _depth, _limiter
    _lock, _depth, _limiter = threading.Lock(), 0, None


os.register_at_fork(after_in_child=_reset_in_child)


def _new_controller() -> Any:
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _enter() -> None:
    global _depth, _controller, _limiter
    with _lock:
        if _depth == 0:
            if _controller is None:
                _controller = _new_controller()
            _limiter = _controller.limit(limits=1, user_api="blas")
        _depth += 1


def _leave() -> None:
    global _depth, _limiter
    with _lock:
        _depth -= 1
        if _depth == 0 and _limiter is not None:
            _limiter.restore_original_limits()
            _limiter = None


@contextmanager
def one_thread() -> Iterator[None]:
    """Run the block with the process's BLAS libraries limited to one thread (see the module docstring)."""
    _enter()
    try:
        yield
    finally:
        _leave()


def blas_threads() -> list[int]:
    """Return the thread count of each BLAS library numpy loaded, as threadpoolctl reports them."""
    from threadpoolctl import threadpool_info

    return [int(i["num_threads"]) for i in threadpool_info() if i.get("user_api") == "blas"]
