"""One BLAS thread while the solver plans: its products are small, and OpenBLAS's threads cost more than they give.

The method's matrices are a few dozen rows wide (a block's basis is 18 x 18, a tableau row 18 x 88 at 12
fingers), far below the size at which OpenBLAS's threads pay: each product waits for the other thread
to wake, and on a busy machine for a free core (docs/dev/performance.md, "One BLAS thread").
``one_thread()`` limits the BLAS libraries numpy loaded (threadpoolctl) to one thread while the
solver plans and restores their setting when the last caller leaves; nested and concurrent uses share
one limit.  With OpenBLAS's pthreads build the limit set so reaches the calls of the thread that set it
and of those started later, not threads already running: a program that plans on several threads sets
``OPENBLAS_NUM_THREADS=1`` before numpy loads, as the ``graspless`` command and planner do (``app``).

``for_fingers(n)`` is the limit a plan of ``n`` fingers takes: none below ``FROM_FINGERS`` (the products
are then too small for OpenBLAS to thread, and setting the limit costs about 20 µs of a 0.5 ms plan), and
none when every BLAS library already runs one thread (the command and the planner).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from typing import Any

_lock = threading.Lock()
_depth = 0
_controller: Any = None
_limiter: Any = None
#: whether every BLAS library ran one thread when the controller was made (then no limit is needed)
_single = False
#: Fewest fingers whose plans take the limit (docs/dev/performance.md, "One BLAS thread").
FROM_FINGERS = 6


def _reset_in_child() -> None:
    """Give a forked child a limit count of its own (the parent's lock may have been held at the fork)."""
    global _lock, _depth, _limiter
    _lock, _depth, _limiter = threading.Lock(), 0, None


os.register_at_fork(after_in_child=_reset_in_child)


def _new_controller() -> Any:
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _enter() -> None:
    global _depth, _controller, _limiter, _single
    with _lock:
        if _depth == 0:
            if _controller is None:
                _controller = _new_controller()
                _single = _all_single(_controller)
            if not _single:
                _limiter = _controller.limit(limits=1, user_api="blas")
        _depth += 1


def _all_single(controller: Any) -> bool:
    """Whether every BLAS library of ``controller`` runs one thread already."""
    libs = [c for c in getattr(controller, "lib_controllers", []) if getattr(c, "user_api", None) == "blas"]
    return bool(libs) and all(getattr(c, "num_threads", 0) == 1 for c in libs)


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


def for_fingers(n: int) -> AbstractContextManager[None]:
    """Return the limit a plan of ``n`` fingers runs under: ``one_thread()``, or none (module docstring)."""
    return one_thread() if n >= FROM_FINGERS else nullcontext()


def blas_threads() -> list[int]:
    """Return the thread count of each BLAS library numpy loaded, as threadpoolctl reports them."""
    from threadpoolctl import threadpool_info

    return [int(i["num_threads"]) for i in threadpool_info() if i.get("user_api") == "blas"]
