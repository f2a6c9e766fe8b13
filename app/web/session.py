"""One browser's planner session: its state, scene, panel, solver and measurements, wired together.

``ClientSession`` builds the parts and connects them; each part has one job:

- ``PlannerState`` (``app.state``): the scenario being edited and its last good plan;
- ``SceneView`` and ``Panel`` + ``PanelWriter``: the scene and the panel, drawn by ``Screen``;
- ``Wiring`` + ``Actions`` + ``Presets``: what the panel's handles do (the action table);
- ``Replanner``: solving off the event loop, newest request only;
- ``DragPipeline``: drag events -> ray casts -> re-solves;
- ``MessageGuard``: the checks in front of viser's GUI and upload handlers;
- the analysis, the Sweep tab, the Task tab, the Map folder (map and placements);
- ``Notifier``, ``Metrics``, ``UiState``, ``History``, ``InputsInFlight``.

The session is what those parts know of each other: each takes a narrow
protocol of it (``...Host``), never the session's class.
"""

from __future__ import annotations

import shutil
import threading
import time
from typing import TYPE_CHECKING

import viser

from app.state.history import History
from app.state.planner_state import PlannerState
from app.state.uploads import preset_paths
from app.web import sweep_tab, task_tab
from app.web.actions import Actions
from app.web.analysis_view import AnalysisSession
from app.web.debounce import Debouncer
from app.web.dialogs import Dialogs
from app.web.drag import DragPipeline
from app.web.face_choice import FaceChoice
from app.web.in_flight import InputsInFlight
from app.web.map_layer import MapLayer
from app.web.metrics import Metrics
from app.web.notifier import NoteColor, Notifier
from app.web.panel import Panel
from app.web.panel_writer import PanelWriter
from app.web.placements import Placements
from app.web.presets import Presets
from app.web.replan import Replanner
from app.web.request import Request
from app.web.scene import SceneView
from app.web.screen import PanelResync, Screen
from app.web.simulate_tab import SimulateTab
from app.web.ui_state import UiState
from app.web.uploads import MessageGuard
from app.web.wiring import Wiring
from solver import Plan
from solver.analysis import PlanAnalysis

if TYPE_CHECKING:
    from app.web.server import Planner


class ClientSession:
    """Everything of one browser, wired together (see the module's docstring)."""

    def __init__(self, planner: Planner, client: viser.ClientHandle) -> None:
        self.planner = planner
        self.client = client
        self._closed = False
        #: this browser's upload folder (inside the planner's), deleted by ``close``
        self.upload_dir = planner.new_upload_dir(client.client_id)
        self.metrics = Metrics()
        self.ui = UiState()
        self.history = History()
        self._history_lock = threading.Lock()
        self.in_flight = InputsInFlight()
        self.drag = DragPipeline(self, planner.pointer_executor)
        try:
            self.state = PlannerState.from_file(planner.scenario_path, upload_dir=self.upload_dir)
            self.view = SceneView(client, self.drag.callback)
            self.panel = Panel(client.gui, list(preset_paths()), self.state.name)
        except BaseException:
            shutil.rmtree(self.upload_dir, ignore_errors=True)
            raise
        self.notifier = Notifier(client, self.panel.message_log)
        self._wire_panel(planner)
        self.guard = MessageGuard(client, planner.upload_budget, lambda t, b: self.notify(t, b, "red"))
        self.guard.install()
        self.sweep_tab = sweep_tab.attach(self, self.panel.tabs, self.screen.listeners)
        self.drag.on_press = self.sweep_tab.press  # a press on a fingertip while a sample is shown: the plan
        self.simulate_tab = SimulateTab.attach(self, self.panel.tabs, self.screen.listeners)
        self.task_tab = task_tab.attach(self, self.panel.tabs)
        with client.gui.add_folder("Map", expand_by_default=False):
            self.map_layer = MapLayer(self, self.panel.finger)
            self.placements = Placements(self, self.map_layer.progress)
            self.faces = FaceChoice(self, self._faces_changed)
        self.map_layer.faces = self.placements.faces = lambda: self.faces.allowed
        self.screen.listeners.append(self.map_layer.on_plan)
        self.screen.listeners.append(self.faces.on_plan)
        self.request(Request("load", camera=True, preset_label=self.state.name))

    def _wire_panel(self, planner: Planner) -> None:
        """Build the panel's writer, the action table, the analysis, the screen and the solver."""
        loop = planner.server.get_event_loop()
        #: typed numbers are applied once their input has not changed for a moment (app.web.debounce)
        self.inputs = Debouncer(loop, planner.input_delay)
        self.writer = PanelWriter(self.panel, self.in_flight)
        self.resync = PanelResync(self, self.writer, loop, planner.pointer_executor)
        self.dialogs = Dialogs(self.client.gui)
        wiring = Wiring(self, self.in_flight, self.inputs, self.resync)
        self.presets = Presets(self, self.panel, self.dialogs, wiring, self.in_flight)
        self.actions = Actions(self, self.panel, wiring, self.writer, self.presets, self.dialogs)
        self.actions.wire()
        order = float(self.panel.combinations.order) + 0.5  # the analysis folder: after the table
        self.analysis = AnalysisSession(self, planner.analysis_executor, wiring, self.panel.results, order)
        self.screen: Screen = Screen(self, self.view, self.writer, self.analysis, self.metrics)
        pools = (planner.executor, planner.slow_executor)
        self.replanner = Replanner(self, self.screen, self.analysis, self.notifier, self.resync, pools)
        self.worker = self.replanner.worker

    def _faces_changed(self) -> None:
        """Another choice of faces: the map (if shown) follows it."""
        good = self.state.good
        if good is not None:
            self.map_layer.on_plan(good)

    # ---- what the tests and the benchmarks read (kept in ``metrics`` and ``notifier``)

    @property
    def latencies(self) -> list[float]:
        """Drag event received -> scene with the re-solved plan sent [s], per drawn drag update."""
        return self.metrics.latencies

    @property
    def move_latencies(self) -> list[float]:
        """Drag event received -> fingertip sphere moved [s]."""
        return self.metrics.move_latencies

    @property
    def notifications(self) -> list[tuple[str, str]]:
        """Every notification shown, (title, body), oldest first."""
        return self.notifier.sent

    @property
    def draws(self) -> int:
        """Scenes drawn."""
        return self.metrics.draws

    @property
    def drag_events(self) -> int:
        """Drag updates and ends received."""
        return self.metrics.drag_events

    @property
    def ignored_drags(self) -> int:
        """Drag updates ignored (positions not finite or absurdly far)."""
        return self.metrics.ignored_drags

    # ---- what the parts use

    @property
    def closed(self) -> bool:
        """Whether the browser has left (nothing is solved or drawn for it then)."""
        return self._closed

    def plan_analysis(self, plan: Plan) -> PlanAnalysis | None:
        """Return what the analysis folder has computed of ``plan`` (None: nothing, or another plan's)."""
        return self.analysis.state.plan_analysis(plan)

    def request(self, req: Request) -> None:
        """Solve the state again, for ``req`` (merged with a pending one)."""
        self.worker.submit(req)

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        """Show a notification (and keep it in the panel's message log)."""
        self.notifier.notify(title, body, color)

    def show_history(self) -> None:
        """Grey out Undo / Redo when there is nothing to undo / redo (a value still being typed can be undone)."""
        with self._history_lock:  # read and shown together: a slower thread never shows an older state
            self.writer.show_history(self.history.can_undo or self.inputs.waiting() > 0, self.history.can_redo)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until no typed value, drag event or solve is pending (the pointer jobs request solves)."""
        deadline = time.monotonic() + timeout
        return (
            self.inputs.wait_idle(timeout)
            and self.drag.worker.wait_idle(max(0.0, deadline - time.monotonic()))
            and self.worker.wait_idle(max(0.0, deadline - time.monotonic()))
        )

    # ---- lifetime

    def close(self, timeout: float = 5.0) -> None:
        """Stop solving, wait up to ``timeout`` s for a running solve, delete the upload folder."""
        self.begin_close()
        self.finish_close(timeout)

    def begin_close(self) -> None:
        """Stop taking requests: pending work of this browser is dropped."""
        self._closed = True
        self.notifier.closed = True
        self.map_layer.close()
        self.placements.close()
        self.simulate_tab.close()
        self.sweep_tab.close()
        self.inputs.close()
        self.drag.worker.close()
        self.worker.close()
        self.analysis.close()
        self.guard.close()

    def finish_close(self, timeout: float = 5.0) -> None:
        """Wait up to ``timeout`` s for running jobs, then delete the browser's files."""
        deadline = time.monotonic() + timeout
        self.drag.worker.wait_idle(max(0.0, timeout))
        self.worker.wait_idle(max(0.0, deadline - time.monotonic()))
        self.state.close()
        shutil.rmtree(self.upload_dir, ignore_errors=True)


__all__ = ["ClientSession"]
