"""Solving one browser's scenario off the event loop: the newest request only, accepted or reverted, drawn.

Each browser submits to a ``LatestOnly`` worker, which solves the newest state
only (requests that arrive during a solve are merged) and always solves the
last one.  A solve that the solver refuses puts the last good scenario back;
one that succeeds becomes the plan on screen (unless a newer one is there) and
an entry of the undo history (not in the middle of a drag).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from concurrent.futures import Executor
from typing import Protocol

import solver
from app.state.history import History, entry_of
from app.state.planner_state import PlannerState
from app.state.solving import Solved, no_stable_reason, solve_data
from app.web.analysis_view import AnalysisSession
from app.web.messages import STANDING
from app.web.metrics import Metrics, keep
from app.web.notifier import Notifier
from app.web.request import Request, merge_requests
from app.web.screen import PanelResync, Screen
from app.web.worker import LatestOnly
from solver import GrasplessError, PlanStatus

log = logging.getLogger(__name__)

#: A browser whose last solve took this long [s] solves on the planner's slow pool from then on,
#: so a heavy scenario in one browser never holds up the solver threads of the others.
SLOW_SOLVE_SECONDS = 0.5


class ReplanHost(Protocol):
    """What solving uses of its browser's session."""

    @property
    def state(self) -> PlannerState:
        """The browser's scenario being edited."""
        ...

    @property
    def history(self) -> History:
        """The browser's undo history (a successful solve of an edit is recorded)."""
        ...

    @property
    def closed(self) -> bool:
        """Whether the browser has left (nothing is drawn then)."""
        ...

    def show_history(self) -> None:
        """Grey out Undo / Redo or show them again, as the history now allows."""
        ...


class Replanner:
    """Solves one browser's newest request and hands the result to its ``Screen``."""

    def __init__(
        self,
        host: ReplanHost,
        screen: Screen,
        analysis: AnalysisSession,
        notifier: Notifier,
        resync: PanelResync,
        pools: tuple[Executor, Executor],
    ) -> None:
        self.host = host
        self.screen = screen
        self.analysis = analysis
        self.notifier = notifier
        self.resync = resync
        self.metrics: Metrics = screen.metrics
        self._fast, self._slow = pools
        #: wall time of the last load + plan [s] (routes the next solve: see ``pool``)
        self.last_solve_seconds = 0.0
        self.last_error: str | None = None
        self.worker: LatestOnly[Request] = LatestOnly(self._fast, self.run, merge_requests, route=self.pool)

    def pool(self) -> Executor:
        """Return the pool of the next solve: the slow one once solves take ``SLOW_SOLVE_SECONDS`` or more."""
        return self._slow if self.last_solve_seconds >= SLOW_SOLVE_SECONDS else self._fast

    def run(self, req: Request) -> None:
        """Solve the state's newest version for ``req`` (on a solver thread); draw the result."""
        h = self.host
        if h.closed:
            return
        t_start = time.perf_counter()
        version, data, base, hints, name, mesh = h.state.snapshot()
        try:
            solved = solve_data(data, base, hints, h.state.warm, self.analysis.plan_options())
            solved = dataclasses.replace(solved, name=name, uploaded_mesh=mesh)
        except GrasplessError as exc:
            self.last_solve_seconds = time.perf_counter() - t_start
            if not h.closed:
                self._failed(req, version, str(exc))
            return
        except Exception as exc:  # a bug in the numerics must not stop the planner
            log.exception("solve failed")
            if not h.closed:
                self._failed(req, version, f"internal error: {type(exc).__name__}: {exc}")
            return
        self.last_solve_seconds = time.perf_counter() - t_start
        if h.closed:
            return  # the browser left during the solve
        h.state.accept(version, solved)
        if h.state.good is not solved:
            return  # a newer result is on screen already
        self._show(solved, req, version, t_start)

    def _show(self, solved: Solved, req: Request, version: int, t_start: float) -> None:
        """Record and draw an accepted solve; notify about its plan."""
        h = self.host
        dragging = req.kind == "drag" and not req.final
        self.analysis.after_solve(solved, dragging=dragging)
        self.last_error = None
        if version == h.state.version and not dragging:  # one undo takes back a whole drag
            h.history.record(entry_of(h.state, load=req.kind == "load"))
            h.show_history()
        t_solved = time.perf_counter()
        try:
            self.screen.draw(solved, req, current=version == h.state.version)
        except Exception as exc:  # the viewer must survive a drawing bug
            log.exception("drawing failed")
            self.notifier.notify("Display error", f"{type(exc).__name__}: {exc}", "red")
            return
        if req.t_event is not None:
            keep(self.metrics.breakdown, (t_start - req.t_event, t_solved - t_start, time.perf_counter() - t_solved))
        if req.notify or req.final:
            self._report(solved)
        if solved.plan.stable and solved.plan.status is not PlanStatus.TIME_LIMIT:
            self.notifier.withdraw(*STANDING)  # the plan on screen no longer has that problem

    def _report(self, solved: Solved) -> None:
        """Notify a plan without a stable mode (or cut short by the LP time limit)."""
        if solved.plan.status is PlanStatus.TIME_LIMIT:
            self.notifier.notify(
                "Time limit",
                f"{no_stable_reason(solved.plan)} (each LP may take at most "
                f"{solver.DEFAULT.lp_time_limit:g} s); the plan is not shown as stable",
                "yellow",
            )
        elif not solved.plan.stable:
            self.notifier.notify("No stable mode", no_stable_reason(solved.plan), "yellow")

    def _failed(self, req: Request, version: int, message: str) -> None:
        self.last_error = message
        if req.notify or req.final:
            self.notifier.notify("Scenario rejected", f"{message}. The last valid scenario stays on screen.", "red")
        state = self.host.state
        if state.revert(version) and state.good is not None:
            self.screen.draw(
                state.good,
                dataclasses.replace(req, t_event=None, camera=False),
                current=True,
                note=f"last change rejected: {message}",
            )
            self.resync.resync_later()  # the field typed in keeps the refused text for a moment


__all__ = ["SLOW_SOLVE_SECONDS", "ReplanHost", "Replanner"]
