"""One browser's planner session: its state, scene, panel, solver worker and measurements, wired together.

Solving never runs on the event loop: each session submits to a
``LatestOnly`` worker, which solves the newest state only (requests that
arrive during a solve are merged) and always solves the last one.  The rooms
it wires: ``app.web.actions`` (the panel's action table), ``app.web.drag``
(drag events -> ray casts -> re-solves), ``app.web.uploads`` (the checks in
front of viser's GUI and upload handlers), ``app.web.metrics``.
"""

from __future__ import annotations

import dataclasses
import logging
import shutil
import time
from collections.abc import Callable, Coroutine
from concurrent.futures import Executor
from typing import TYPE_CHECKING, Any, Literal

import viser

import solver
from app.state.planner_state import (
    FloorEdge,
    PlannerState,
    Solved,
    classify_motion,
    floor_edges,
    no_stable_reason,
    preset_paths,
    solve_data,
)
from app.web import sweep_tab
from app.web.actions import Actions
from app.web.analysis_view import AnalysisSession
from app.web.debounce import Debouncer
from app.web.drag import DragPipeline
from app.web.history import History, entry_of
from app.web.map_layer import attach_map_layer
from app.web.messages import STANDING
from app.web.metrics import MAX_SAMPLES, Metrics, keep
from app.web.panel import Panel
from app.web.request import Request, merge_requests
from app.web.scene import SceneView
from app.web.uploads import MessageGuard
from app.web.worker import LatestOnly
from solver import GrasplessError, PlanStatus

if TYPE_CHECKING:
    from app.web.server import Planner

log = logging.getLogger(__name__)

#: A browser whose last solve took this long [s] solves on the planner's slow pool from then on,
#: so a heavy scenario in one browser never holds up the solver threads of the others.
SLOW_SOLVE_SECONDS = 0.5
#: Longest notification text (the solver's messages are shorter; a guard against huge reprs).
MAX_NOTE_CHARS = 600

NoteColor = Literal["red", "yellow", "blue", "green"]


class ClientSession:
    """Everything of one browser: state, scene, panel, solver worker, drag pipeline, measurements."""

    def __init__(self, planner: Planner, client: viser.ClientHandle) -> None:
        self.planner = planner
        self.client = client
        #: this browser's upload folder (inside the planner's), deleted by ``close``
        self.upload_dir = planner.new_upload_dir(client.client_id)
        self.metrics = Metrics()
        self.drag = DragPipeline(self, planner.pointer_executor)
        try:
            self.state = PlannerState.from_file(planner.scenario_path, upload_dir=self.upload_dir)
            self.view = SceneView(client, self.drag.callback)
            self.panel = Panel(client.gui, list(preset_paths()), self.state.name)
        except BaseException:
            shutil.rmtree(self.upload_dir, ignore_errors=True)
            raise
        self.worker: LatestOnly[Request] = LatestOnly(
            planner.executor, self._run, merge_requests, route=self._executor_for_next_solve
        )
        self.dragging: int | None = None
        self.selected = 0
        self.edges: list[FloorEdge] = []
        self.notifications: list[tuple[str, str]] = []
        #: wall time of the last load + plan [s] (routes the next solve: see ``_executor_for_next_solve``)
        self.last_solve_seconds = 0.0
        self.last_error: str | None = None
        self._last_note: tuple[str, str, float] = ("", "", 0.0)
        self._closed = False
        #: undo / redo (app.web.history)
        self.history = History()
        #: typed numbers are applied once their input has not changed for a moment (app.web.debounce)
        self.inputs = Debouncer(planner.server._event_loop, planner.input_delay)
        self.actions = Actions(self)
        self.actions.wire()
        self.guard = MessageGuard(client, planner.upload_budget, lambda t, b: self.notify(t, b, "red"))
        self.guard.install()
        self.sweep_tab = sweep_tab.attach(self)
        self.map_layer = attach_map_layer(self)
        self.analysis = AnalysisSession(self, planner.analysis_executor)
        self.request(Request("load", camera=True, preset_label=self.state.name))

    # ---- what the tests and the benchmarks read (kept in ``metrics`` and ``drag``)

    @property
    def latencies(self) -> list[float]:
        return self.metrics.latencies

    @property
    def move_latencies(self) -> list[float]:
        return self.metrics.move_latencies

    @property
    def breakdown(self) -> list[tuple[float, float, float]]:
        return self.metrics.breakdown

    @property
    def drag_events(self) -> int:
        return self.metrics.drag_events

    @property
    def ignored_drags(self) -> int:
        return self.metrics.ignored_drags

    @property
    def draws(self) -> int:
        return self.metrics.draws

    @property
    def pointer_worker(self) -> LatestOnly[bool]:
        return self.drag.worker

    def drag_latency_p95(self) -> float:
        return self.metrics.drag_latency_p95()

    def _drag_callback(self, i: int) -> Callable[[viser.SceneNodeDragEvent[Any]], Coroutine[Any, Any, None]]:
        return self.drag.callback(i)

    # ---- lifetime

    def close(self, timeout: float = 5.0) -> None:
        """Stop solving, wait up to ``timeout`` s for a running solve, delete the upload folder."""
        self.begin_close()
        self.finish_close(timeout)

    def begin_close(self) -> None:
        self._closed = True
        self.inputs.close()
        self.drag.worker.close()
        self.worker.close()
        self.analysis.close()
        self.guard.close()

    def finish_close(self, timeout: float = 5.0) -> None:
        deadline = time.monotonic() + timeout
        self.drag.worker.wait_idle(max(0.0, timeout))
        self.worker.wait_idle(max(0.0, deadline - time.monotonic()))
        self.state.close()
        shutil.rmtree(self.upload_dir, ignore_errors=True)

    @property
    def closed(self) -> bool:
        return self._closed

    def request(self, req: Request) -> None:
        self.worker.submit(req)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until no drag event and no solve is pending (the pointer jobs first: they request solves)."""
        deadline = time.monotonic() + timeout
        return (
            self.inputs.wait_idle(timeout)
            and self.drag.worker.wait_idle(max(0.0, deadline - time.monotonic()))
            and self.worker.wait_idle(max(0.0, deadline - time.monotonic()))
        )

    def _executor_for_next_solve(self) -> Executor:
        """The planner's slow pool once this browser's solves take ``SLOW_SOLVE_SECONDS`` or more."""
        if self.last_solve_seconds >= SLOW_SOLVE_SECONDS:
            return self.planner.slow_executor
        return self.planner.executor

    # ---- notifications

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        if len(body) > MAX_NOTE_CHARS:
            body = body[: MAX_NOTE_CHARS - 3] + "..."
        now = time.monotonic()
        last = self._last_note
        if (title, body) == last[:2] and now - last[2] < 4.0:
            return
        self._last_note = (title, body, now)
        keep(self.notifications, (title, body))
        if self._closed:
            return
        try:  # errors stay until dismissed; every message is also in the panel's log (app.web.messages)
            self.panel.log_message(title, body, color)
            self.panel.messages.show(self.client, title, body, color)
        except Exception:
            log.exception("notification failed")

    # ---- solving and drawing

    def _run(self, req: Request) -> None:
        if self._closed:
            return
        t_start = time.perf_counter()
        version, data, base, hints, name, mesh = self.state.snapshot()
        try:
            solved = dataclasses.replace(
                solve_data(data, base, hints, self.state.warm, self.analysis.plan_options()),
                name=name,
                uploaded_mesh=mesh,
            )
        except GrasplessError as exc:
            self.last_solve_seconds = time.perf_counter() - t_start
            if not self._closed:
                self._failed(req, version, str(exc))
            return
        except Exception as exc:  # a bug in the numerics must not stop the planner
            log.exception("solve failed")
            if not self._closed:
                self._failed(req, version, f"internal error: {type(exc).__name__}: {exc}")
            return
        self.last_solve_seconds = time.perf_counter() - t_start
        if self._closed:
            return  # the browser left during the solve
        self.state.accept(version, solved)
        if self.state.good is not solved:
            return  # a newer result is on screen already
        self.analysis.after_solve(solved, dragging=req.kind == "drag" and not req.final)
        self.last_error = None
        if version == self.state.version and (req.kind != "drag" or req.final):
            self.history.record(entry_of(self.state, load=req.kind == "load"))
        t_solved = time.perf_counter()
        try:
            self._draw(solved, req, current=version == self.state.version)
        except Exception as exc:  # the viewer must survive a drawing bug
            log.exception("drawing failed")
            self.notify("Display error", f"{type(exc).__name__}: {exc}", "red")
            return
        if req.t_event is not None:
            keep(self.metrics.breakdown, (t_start - req.t_event, t_solved - t_start, time.perf_counter() - t_solved))
        if req.notify or req.final:
            if solved.plan.status is PlanStatus.TIME_LIMIT:
                self.notify(
                    "Time limit",
                    f"{no_stable_reason(solved.plan)} (each LP may take at most "
                    f"{solver.DEFAULT.lp_time_limit:g} s); the plan is not shown as stable",
                    "yellow",
                )
            elif not solved.plan.stable:
                self.notify("No stable mode", no_stable_reason(solved.plan), "yellow")
        if solved.plan.stable and solved.plan.status is not PlanStatus.TIME_LIMIT:
            self.panel.messages.withdraw(*STANDING)  # the plan on screen no longer has that problem

    def _failed(self, req: Request, version: int, message: str) -> None:
        self.last_error = message
        if req.notify or req.final:
            self.notify("Scenario rejected", f"{message}. The last valid scenario stays on screen.", "red")
        if self.state.revert(version) and self.state.good is not None:
            self._draw(
                self.state.good,
                dataclasses.replace(req, t_event=None, camera=False),
                current=True,
                note=f"last change rejected: {message}",
            )
            self.actions.resync_later()  # the field typed in keeps the refused text for a moment

    def _draw(self, solved: Solved, req: Request, *, current: bool, note: str = "") -> None:
        self.edges = floor_edges(solved.scenario, solved.pose)
        motion = classify_motion(solved.scenario, solved.pose, self.edges)
        if not note and self.latencies:
            note = (
                f"drag: last update {self.latencies[-1] * 1e3:.0f} ms, "
                f"p95 {self.metrics.drag_latency_p95() * 1e3:.0f} ms over {len(self.latencies)}"
            )
        with self.view.lock, self.client.atomic():
            self.view.draw(solved, dragging=self.dragging)
            self.panel.show(solved, note)
            if current:
                self.panel.sync(solved, self.edges, motion, self.selected)
            if req.preset_label:
                self.panel.set_preset_label(req.preset_label)
            if req.camera:
                self.view.set_camera(solved)
            self.analysis.draw(solved)
        self.client.flush()
        self.analysis.after_draw(solved, dragging=req.kind == "drag" and not req.final)
        self.metrics.draws += 1
        if req.t_event is not None:
            keep(self.metrics.latencies, time.perf_counter() - req.t_event)


__all__ = ["MAX_SAMPLES", "SLOW_SOLVE_SECONDS", "ClientSession", "NoteColor", "Request"]
