"""What one browser sees of a solve: the scene and the panel, drawn from frozen results in one atomic update.

``Screen.draw`` writes a ``Solved`` (and the analysis of its plan) into the
scene and the panel inside ``client.atomic()``, flushes, then tells the
listeners (the map layer) and records the drag latency.  ``show_other`` draws a plan that is
not the one being edited (a sweep's sample, captioned in the Plan box) and
``show_plan`` puts the plan being edited back.  ``PanelResync`` puts
the panel back to the scenario on screen after a refused edit.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from concurrent.futures import Executor
from typing import Protocol

from app.state.analysis_state import CheapAnalysis
from app.state.motion import classify_motion, floor_edges
from app.state.solving import Solved
from app.web.analysis_view import AnalysisSession
from app.web.camera import reset_view
from app.web.hosts import BrowserHost, HasUi
from app.web.in_flight import TYPING_GRACE
from app.web.metrics import Metrics, keep
from app.web.panel_writer import PanelWriter
from app.web.request import Request
from app.web.scene import SceneView

log = logging.getLogger(__name__)


class ScreenHost(BrowserHost, HasUi, Protocol):
    """What drawing uses of its browser's session."""


class PanelResync:
    """Puts one browser's panel back to the scenario on screen (after an edit the solver refused)."""

    def __init__(
        self, host: ScreenHost, writer: PanelWriter, loop: asyncio.AbstractEventLoop, executor: Executor
    ) -> None:
        self.host = host
        self.writer = writer
        self.loop = loop
        self.executor = executor

    def resync(self) -> None:
        """Write the scenario on screen into the panel's inputs now (fields being typed in are left alone)."""
        h = self.host
        good = h.state.good
        if h.closed or good is None:
            return
        try:
            with h.client.atomic():
                motion = classify_motion(good.scenario, good.pose, h.ui.edges)
                self.writer.sync(good, h.ui.edges, motion, h.ui.selected, h.ui.custom_motion)
        except Exception:
            log.exception("panel sync failed")

    def resync_later(self) -> None:
        """``resync`` once the typing grace is over (a field typed in just now is left alone until then)."""

        def later() -> None:
            if not self.host.closed:
                self.executor.submit(self.resync)

        try:
            self.loop.call_soon_threadsafe(self.loop.call_later, TYPING_GRACE + 0.1, later)
        except RuntimeError:  # the server is stopping
            pass


class Screen:
    """Draws one browser's solves: scene, panel, analysis (see the module's docstring)."""

    def __init__(
        self, host: ScreenHost, view: SceneView, writer: PanelWriter, analysis: AnalysisSession, metrics: Metrics
    ) -> None:
        self.host = host
        self.view = view
        self.writer = writer
        self.analysis = analysis
        self.metrics = metrics
        #: called with each plan drawn as the current scenario (after the draw, outside the atomic update)
        self.listeners: list[Callable[[Solved], None]] = []

    def _note(self) -> str:
        lat = self.metrics.latencies
        if not lat:
            return ""
        return (
            f"drag: last update {lat[-1] * 1e3:.0f} ms, "
            f"p95 {self.metrics.drag_latency_p95() * 1e3:.0f} ms over {len(lat)}"
        )

    def draw(self, solved: Solved, req: Request, *, current: bool, note: str = "") -> None:
        """Draw ``solved`` for ``req``; ``current``: it is the scenario being edited (its inputs are synced)."""
        h, ui = self.host, self.host.ui
        ui.edges = floor_edges(solved.scenario, solved.pose)
        motion = classify_motion(solved.scenario, solved.pose, ui.edges)
        note = note or self._note()
        with self.view.lock, h.client.atomic():
            self.view.draw(solved, dragging=ui.dragging)
            self.writer.show(solved, note)
            if current:
                self.writer.sync(solved, ui.edges, motion, ui.selected, ui.custom_motion)
            if req.preset_label:
                self.writer.set_preset_label(req.preset_label)
            if req.camera:
                reset_view(h.client.camera, solved)
            self.analysis.draw(solved)
        h.client.flush()
        self.analysis.after_draw(solved, dragging=req.kind == "drag" and not req.final)
        self.metrics.draws += 1
        if req.t_event is not None:
            keep(self.metrics.latencies, time.perf_counter() - req.t_event)
        if current:
            for listener in self.listeners:
                listener(solved)

    def show_other(self, solved: Solved, caption: str, cheap: CheapAnalysis | None) -> None:
        """Draw a plan that is not the scenario being edited (a sweep's sample): scene, Plan box, analysis.

        ``caption`` heads the Plan box (what is shown); ``cheap``: the analysis of that plan.
        The next ``draw`` or ``show_plan`` puts the plan being edited back.
        """
        h = self.host
        with self.view.lock, h.client.atomic():
            self.view.draw(solved)
            self.writer.show(solved, caption=caption)
            self.analysis.draw_other(solved, cheap)
        h.client.flush()

    def renew(self) -> None:
        """Create the scene's and the analysis layer's nodes anew at the next draw (a recording gets them all)."""
        with self.view.lock:
            self.view.retained.renew()
            self.analysis.layer.renew()

    def show_plan(self) -> None:
        """Draw the scenario being edited again, as it stands (after ``show_other``)."""
        h = self.host
        good = h.state.good
        if good is None or h.closed:
            return
        with self.view.lock, h.client.atomic():
            self.view.draw(good, dragging=h.ui.dragging)
            self.writer.show(good, self._note())
            self.analysis.draw(good)
        h.client.flush()


__all__ = ["PanelResync", "Screen", "ScreenHost"]
