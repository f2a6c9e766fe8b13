"""One browser's drag pipeline: drag events -> newest pointer per finger -> ray cast -> sphere moved -> re-solve.

A drag event is handled on the server's event loop (which serves every
browser), so ``DragPipeline.on_event`` only records the pointer and returns:
the ray cast (O(faces): long for a big mesh) runs on the planner's pointer
threads (``process``), and the re-solve on the solver threads.

Floods: a browser sends a drag update about every 50 ms; updates beyond
``MAX_DRAG_RATE`` per second (a token bucket of ``DRAG_BURST``) are dropped at
once, before any arithmetic, and the rest are coalesced (the newest pointer
of each finger wins; at most one pointer job and one solve of a browser is
pending, and the planner's thread pools serve the browsers in turn).  An end
of a drag is never dropped.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import viser

from app.web.hosts import BrowserHost, CanRequest, HasUi, HasView
from app.web.inputs import finite_point
from app.web.metrics import Metrics, keep
from app.web.request import Request
from app.web.scene import DragCallback
from app.web.worker import LatestOnly
from solver import ScenarioError

log = logging.getLogger(__name__)

#: Drag updates per second and browser that are processed (the browser sends about 20).
MAX_DRAG_RATE = 60.0
#: Updates a browser may send at once before the rate applies.
DRAG_BURST = 30.0


class DragHost(BrowserHost, HasView, HasUi, CanRequest, Protocol):
    """What the drag pipeline uses of its browser's session: also its measurements."""

    @property
    def metrics(self) -> Metrics:
        """The browser's measurements (drag counts and latencies)."""
        ...


@dataclass(frozen=True)
class Pointer:
    """A drag event's pointer ray (world frame; None when unusable) and when it arrived."""

    origin: np.ndarray | None
    through: np.ndarray | None
    t0: float
    final: bool


class RateLimit:
    """A token bucket: ``allow()`` at most ``rate`` times per second after a burst of ``burst``."""

    def __init__(
        self, rate: float = MAX_DRAG_RATE, burst: float = DRAG_BURST, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.rate, self.burst, self.clock = rate, burst, clock
        self._tokens = burst
        self._t = clock()

    def allow(self) -> bool:
        """Whether one more event may pass now (takes a token)."""
        now = self.clock()
        self._tokens = min(self.burst, self._tokens + (now - self._t) * self.rate)
        self._t = now
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            return True
        return False


class DragPipeline:
    """The drag events of one browser's fingertips (see the module's docstring)."""

    def __init__(self, session: DragHost, executor: Executor) -> None:
        self.session = session
        self._pointers: dict[int, Pointer] = {}
        self._lock = threading.Lock()
        self.limit = RateLimit()
        #: fingers whose drag began on their sphere: they stay on their own face (``PlannerState.drag_ray``)
        self.grabbed: dict[int, bool] = {}
        self.worker: LatestOnly[bool] = LatestOnly(executor, self.process)
        #: asked at each press on a fingertip: True when it only brought the plan back on screen (a sweep's
        #: sample was shown), and that drag then moves nothing (its spheres stood where the sample put them)
        self.on_press: Callable[[], bool] = lambda: False
        self._presses_taken: set[int] = set()

    def callback(self, i: int) -> DragCallback:
        """Return the ``on_drag`` handler of finger ``i``'s sphere."""

        async def on_drag(event: viser.SceneNodeDragEvent[Any]) -> None:
            t0 = time.perf_counter()
            try:
                self.on_event(i, event, t0)
            except ScenarioError as exc:
                self.session.notify("Cannot move the finger", str(exc), "red")
            except Exception as exc:
                log.exception("drag failed")
                self.session.notify("Drag failed", f"{type(exc).__name__}: {exc}", "red")

        return on_drag

    def on_event(self, i: int, event: viser.SceneNodeDragEvent[Any], t0: float) -> None:
        """One drag event, on the server's event loop: record the pointer and return at once.

        Positions that are not finite or absurdly far are ignored like a
        pointer off the object (an end still re-solves).
        """
        s = self.session
        if s.closed:
            return
        if event.phase == "start":
            if self.on_press():
                self._presses_taken.add(i)
                return
            self._presses_taken.discard(i)
            s.ui.dragging = i
            s.ui.selected = i
            # pressed on the sphere (every drag in a browser): the finger stays on its own face
            origin, through = finite_point(event.client.camera.position), finite_point(event.end_position)
            self.grabbed[i] = origin is not None and through is not None and s.state.grabs(i, origin, through)
            return
        final = event.phase == "end"
        if i in self._presses_taken:
            if final:
                self._presses_taken.discard(i)
            return
        m = s.metrics
        m.drag_events += 1
        if not final and not self.limit.allow():
            m.dropped_drags += 1
            return
        origin = finite_point(event.client.camera.position)
        through = finite_point(event.end_position)
        if origin is None or through is None:
            m.ignored_drags += 1
        with self._lock:
            old = self._pointers.get(i)
            if (origin is None or through is None) and old is not None:
                origin, through, t0 = old.origin, old.through, old.t0  # keep the last usable position
            self._pointers[i] = Pointer(origin, through, t0, final or (old is not None and old.final))
        self.worker.submit(True)

    def process(self, _: bool) -> None:
        """Take the newest pointer of each dragged finger: cast it, move the sphere at once, request a re-solve."""
        with self._lock:
            items = sorted(self._pointers.items())
            self._pointers.clear()
        for i, ptr in items:
            if self.session.closed:
                return
            try:
                self._one(i, ptr)
            except ScenarioError as exc:
                self.session.notify("Cannot move the finger", str(exc), "red")
            except Exception as exc:
                log.exception("drag failed")
                self.session.notify("Drag failed", f"{type(exc).__name__}: {exc}", "red")

    def _one(self, i: int, ptr: Pointer) -> None:
        s = self.session
        hit_point = None
        if ptr.origin is not None and ptr.through is not None:
            hit = s.state.drag_ray(i, ptr.origin, ptr.through, stay=self.grabbed.get(i, False))
            if hit.hit:
                hit_point = hit.point
                with s.client.atomic():
                    moved = s.view.move_finger(i, hit.point, hit.normal, blocking=False)
                if moved:
                    s.client.flush()
                keep(s.metrics.move_latencies, time.perf_counter() - ptr.t0)
        if ptr.final and s.ui.dragging == i:
            s.ui.dragging = None
        if hit_point is not None or ptr.final:
            s.request(
                Request(
                    "drag-end" if ptr.final else "drag",
                    t_event=ptr.t0 if hit_point is not None else None,
                    notify=False,
                    final=ptr.final,
                )
            )
