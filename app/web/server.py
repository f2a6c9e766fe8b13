"""The web planner: a viser server with one independent planner per browser.

``Planner`` owns the viser server and a small thread pool for solving;
every browser that connects gets a ``ClientSession`` with its own
``PlannerState``, scene (``client.scene``) and panel (``client.gui``), so two
browsers never see or move each other's fingers.

Solving never runs on the event loop: each session submits to a
``LatestOnly`` worker, which solves the newest state only (drag updates that
arrive during a solve are coalesced) and always solves the last one.  Each
drag update's latency, from receiving the event to having sent the re-solved
scene, is kept in ``ClientSession.latencies``.

    python -m app serve assets/scenarios/ex1-pinch.json --port 8080
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Coroutine
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import viser

import solver
from app.state.planner_state import (
    MAX_UPLOAD_BYTES,
    MESH_TYPES,
    FloorEdge,
    PlannerState,
    Solved,
    classify_motion,
    floor_edges,
    no_stable_reason,
    preset_paths,
    solve_data,
    surface_normal_hint,
    upload_limit_error,
)
from app.web.history import History, entry_of, restore
from app.web.inputs import INPUT_DELAY, Debouncer
from app.web.messages import STANDING
from app.web.panel import LABEL_TO_MOTION, SENSES, SHAPES, TYPING_GRACE, Panel, put
from app.web.scene import SceneView
from app.web.worker import LatestOnly
from solver import GrasplessError, PlanStatus, ScenarioError
from solver.io.scenario import ASSETS_DIR
from solver.mechanics.geometry import MAX_COORDINATE

log = logging.getLogger(__name__)

#: Latency samples (and notifications) kept per browser (the oldest fifth is dropped beyond this).
MAX_SAMPLES = 5000
#: A browser whose last solve took this long [s] solves on the planner's slow pool from then on,
#: so a heavy scenario in one browser never holds up the solver threads of the others.
SLOW_SOLVE_SECONDS = 0.5
#: Longest notification text (the solver's messages are shorter; a guard against huge reprs).
MAX_NOTE_CHARS = 600
#: Uploads one browser may have in flight at once (each is buffered in memory until complete).
MAX_ACTIVE_UPLOADS = 2
#: Largest magnitude of a number typed into the panel (beyond every limit of the solver).
MAX_INPUT = 1e15
#: Drag pointer and camera coordinates beyond this [m] are ignored (as are NaN and infinities).
MAX_POINTER = 1e9

NoteColor = Literal["red", "yellow", "blue", "green"]

DEFAULT_SCENARIO = ASSETS_DIR / "scenarios" / "ex1-pinch.json"


@dataclass(frozen=True)
class Request:
    """What a solve is for.  ``t_event``: perf_counter() when the drag event arrived."""

    kind: str  # "load" | "edit" | "drag" | "drag-end"
    t_event: float | None = None
    notify: bool = True
    final: bool = False
    camera: bool = False
    preset_label: str | None = None


@dataclass(frozen=True)
class Pointer:
    """A drag event's pointer ray (world frame; None when unusable) and when it arrived."""

    origin: np.ndarray | None
    through: np.ndarray | None
    t0: float
    final: bool


def merge_requests(old: Request, new: Request) -> Request:
    """A pending request overwritten by a newer one keeps the older one's duties."""
    return Request(
        kind=new.kind if new.t_event is not None or old.t_event is None else old.kind,
        t_event=new.t_event if new.t_event is not None else old.t_event,
        notify=old.notify or new.notify,
        final=old.final or new.final,
        camera=old.camera or new.camera,
        preset_label=new.preset_label or old.preset_label,
    )


def _finite_point(p: Any) -> np.ndarray | None:
    """``p`` as a (3,) float array if it is three finite coordinates within ``MAX_POINTER``, else None."""
    try:
        a = np.asarray(p, dtype=float).reshape(3)
    except (TypeError, ValueError):
        return None
    if not (np.all(np.isfinite(a)) and float(np.max(np.abs(a))) <= MAX_POINTER):
        return None
    return a


def numbers(value: Any, key: str, n: int) -> tuple[float, ...]:
    """``n`` finite numbers of magnitude at most ``MAX_INPUT`` from a panel input, else ``ScenarioError``.

    The solver checks the ranges; this keeps NaN, infinities and overflow out of the app's own arithmetic.
    """
    try:
        vals = tuple(float(v) for v in (value if isinstance(value, (tuple, list)) else (value,)))
    except (TypeError, ValueError, OverflowError):
        raise ScenarioError(key, "must be numbers") from None
    if len(vals) != n:
        raise ScenarioError(key, f"must be {n} numbers, got {len(vals)}")
    if not all(math.isfinite(v) and abs(v) <= MAX_INPUT for v in vals):
        shown = ", ".join(f"{v:g}" for v in vals)
        raise ScenarioError(key, f"must be finite numbers of magnitude at most {MAX_INPUT:g}, got {shown}")
    return vals


def number(value: Any, key: str) -> float:
    return numbers(value, key, 1)[0]


def whole(value: Any, key: str) -> int:
    """An integer panel input (huge ones are left to the solver's limits, as long as they are integers)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    if isinstance(value, float) and math.isfinite(value) and value == int(value):
        return int(value)
    raise ScenarioError(key, f"must be a whole number, got {value!r}"[:200])


def percentile(values: list[float], q: float) -> float:
    if not values:
        return math.nan
    return float(np.percentile(np.asarray(values), q))


class ClientSession:
    """Everything of one browser: state, scene, panel, solver worker, latencies."""

    def __init__(self, planner: Planner, client: viser.ClientHandle) -> None:
        self.planner = planner
        self.client = client
        #: this browser's upload folder (inside the planner's), deleted by ``close``
        self.upload_dir = planner.new_upload_dir(client.client_id)
        try:
            self.state = PlannerState.from_file(planner.scenario_path, upload_dir=self.upload_dir)
            self.view = SceneView(client, self._drag_callback)
            self.panel = Panel(client.gui, list(preset_paths()), self.state.name)
        except BaseException:
            shutil.rmtree(self.upload_dir, ignore_errors=True)
            raise
        self.worker: LatestOnly[Request] = LatestOnly(planner.executor, self._run, merge_requests,
                                                      route=self._executor_for_next_solve)
        #: the newest pointer of each dragged finger, waiting for ``pointer_worker`` (see ``_on_drag``)
        self._pointers: dict[int, Pointer] = {}
        self._pointer_lock = threading.Lock()
        #: fingers whose drag began on their sphere: they stay on their own face (``PlannerState.drag_ray``)
        self._grabbed: dict[int, bool] = {}
        self.pointer_worker: LatestOnly[bool] = LatestOnly(planner.pointer_executor, self._process_pointers)
        #: undo / redo (app.web.history)
        self.history = History()
        #: typed numbers are applied once their input has not changed for a moment (app.web.inputs)
        self.inputs = Debouncer(planner.server._event_loop, planner.input_delay)
        self.dragging: int | None = None
        self.selected = 0
        self.edges: list[FloorEdge] = []
        #: drag event received -> scene with the re-solved plan sent [s], one per drawn drag update
        self.latencies: list[float] = []
        #: drag event received -> fingertip sphere moved on the surface [s]
        self.move_latencies: list[float] = []
        #: per drawn drag update: (wait before the solve started, load + plan, draw + send) [s]
        self.breakdown: list[tuple[float, float, float]] = []
        self.notifications: list[tuple[str, str]] = []
        #: drag updates and ends received (on the event loop), and those ignored because their
        #: positions were not finite or absurdly far
        self.drag_events = 0
        self.ignored_drags = 0
        #: wall time of the last load + plan [s] (routes the next solve: see ``_executor_for_next_solve``)
        self.last_solve_seconds = 0.0
        self.draws = 0
        self.last_error: str | None = None
        self._last_mesh: tuple[str, bytes] | None = None
        self._last_note: tuple[str, str, float] = ("", "", 0.0)
        self._closed = False
        self._wire()
        self._guard_transfers()
        self.request(Request("load", camera=True, preset_label=self.state.name))

    # ---- lifetime

    def close(self, timeout: float = 5.0) -> None:
        """Stop solving, wait up to ``timeout`` s for a running solve, delete the upload folder."""
        self.begin_close()
        self.finish_close(timeout)

    def begin_close(self) -> None:
        self._closed = True
        self.inputs.close()
        self.pointer_worker.close()
        self.worker.close()

    def finish_close(self, timeout: float = 5.0) -> None:
        deadline = time.monotonic() + timeout
        self.pointer_worker.wait_idle(max(0.0, timeout))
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
        return (self.inputs.wait_idle(timeout)
                and self.pointer_worker.wait_idle(max(0.0, deadline - time.monotonic()))
                and self.worker.wait_idle(max(0.0, deadline - time.monotonic())))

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
        self.notifications.append((title, body))
        if len(self.notifications) > MAX_SAMPLES:
            del self.notifications[: MAX_SAMPLES // 5]
        if self._closed:
            return
        try:  # errors stay until dismissed; every message is also in the panel's log (app.web.messages)
            self.panel.log_message(title, body, color)
            self.panel.messages.show(self.client, title, body, color)
        except Exception:
            log.exception("notification failed")

    # ---- uploads: refuse a transfer that is too big while it comes in, not after

    def _guard_transfers(self) -> None:
        """Stop viser buffering an upload that announces, or grows beyond, ``MAX_UPLOAD_BYTES``.

        viser collects every part of an upload in memory before ``on_upload``
        fires, with no limit of its own.  These handlers run right after
        viser's own for the same message and drop the transfer, so its
        further parts are ignored.  (The size is checked again in the upload
        callbacks, which is what counts should viser's internals change.)
        """
        conn = getattr(self.client, "_websock_connection", None)
        states = getattr(self.client.gui, "_current_file_upload_states", None)
        if conn is None or not isinstance(states, dict):
            log.warning("viser internals changed: uploads are only size-checked once complete")
            return

        def too_big(filename: str, size: int) -> None:
            what = "mesh file" if Path(filename).suffix.lower().lstrip(".") in MESH_TYPES else "file"
            self.notify("Upload refused", f"{filename[:80]!r}: {upload_limit_error('file', what, size).reason}",
                        "red")

        def on_start(client_id: int, message: Any) -> None:
            size, parts = int(message.size_bytes), int(message.part_count)
            if size > MAX_UPLOAD_BYTES or parts > MAX_UPLOAD_BYTES // 1024 + 1 or size < 0 or parts < 0:
                if states.pop(message.transfer_uuid, None) is not None:
                    too_big(str(message.filename), max(size, 0))
                return
            active = [k for k, st in list(states.items()) if st.get("client_id") == client_id]
            if len(active) > MAX_ACTIVE_UPLOADS and states.pop(message.transfer_uuid, None) is not None:
                self.notify("Upload refused", f"more than {MAX_ACTIVE_UPLOADS} uploads at once", "red")

        def on_part(client_id: int, message: Any) -> None:
            st = states.get(message.transfer_uuid)
            if st is not None and int(st.get("transferred_bytes", 0)) > MAX_UPLOAD_BYTES:
                if states.pop(message.transfer_uuid, None) is not None:
                    too_big(str(st.get("filename", "")), int(st["transferred_bytes"]))

        from viser import _messages

        conn.register_handler(_messages.FileTransferStartUpload, on_start)
        conn.register_handler(_messages.FileTransferPart, on_part)

    # ---- solving

    def _run(self, req: Request) -> None:
        if self._closed:
            return
        t_start = time.perf_counter()
        version, data, base, hints, name, mesh = self.state.snapshot()
        try:
            solved = dataclasses.replace(solve_data(data, base, hints, self.state.warm), name=name,
                                         uploaded_mesh=mesh)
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
            self.breakdown.append((t_start - req.t_event, t_solved - t_start, time.perf_counter() - t_solved))
            if len(self.breakdown) > MAX_SAMPLES:
                del self.breakdown[: MAX_SAMPLES // 5]
        if req.notify or req.final:
            if solved.plan.status is PlanStatus.TIME_LIMIT:
                self.notify("Time limit", f"{no_stable_reason(solved.plan)} (each LP may take at most "
                                          f"{solver.DEFAULT.lp_time_limit:g} s); the plan is not shown as stable",
                            "yellow")
            elif not solved.plan.stable:
                self.notify("No stable mode", no_stable_reason(solved.plan), "yellow")
        if solved.plan.stable and solved.plan.status is not PlanStatus.TIME_LIMIT:
            self.panel.messages.withdraw(*STANDING)  # the plan on screen no longer has that problem

    def _failed(self, req: Request, version: int, message: str) -> None:
        self.last_error = message
        if req.notify or req.final:
            self.notify("Scenario rejected", f"{message}. The last valid scenario stays on screen.", "red")
        if self.state.revert(version) and self.state.good is not None:
            self._draw(self.state.good, dataclasses.replace(req, t_event=None, camera=False), current=True,
                       note=f"last change rejected: {message}")
            self._resync_later()  # the field typed in keeps the refused text for a moment, then the good value

    def _draw(self, solved: Solved, req: Request, *, current: bool, note: str = "") -> None:
        self.edges = floor_edges(solved.scenario, solved.pose)
        motion = classify_motion(solved.scenario, solved.pose, self.edges)
        if not note and self.latencies:
            note = (f"drag: last update {self.latencies[-1] * 1e3:.0f} ms, "
                    f"p95 {self.drag_latency_p95() * 1e3:.0f} ms over {len(self.latencies)}")
        with self.view.lock, self.client.atomic():
            self.view.draw(solved, dragging=self.dragging)
            self.panel.show(solved, note)
            if current:
                self.panel.sync(solved, self.edges, motion, self.selected)
            if req.preset_label:
                self.panel.set_preset_label(req.preset_label)
            if req.camera:
                self.view.set_camera(solved)
        self.client.flush()
        self.draws += 1
        if req.t_event is not None:
            self.latencies.append(time.perf_counter() - req.t_event)
            if len(self.latencies) > MAX_SAMPLES:
                del self.latencies[: MAX_SAMPLES // 5]

    def drag_latency_p95(self) -> float:
        """95th percentile of the drag latency [s] (event received -> re-solved scene sent)."""
        return percentile(self.latencies, 95.0)

    # ---- dragging

    def _drag_callback(self, i: int) -> Callable[[viser.SceneNodeDragEvent[Any]], Coroutine[Any, Any, None]]:
        async def on_drag(event: viser.SceneNodeDragEvent[Any]) -> None:
            t0 = time.perf_counter()
            try:
                self._on_drag(i, event, t0)
            except ScenarioError as exc:
                self.notify("Cannot move the finger", str(exc), "red")
            except Exception as exc:
                log.exception("drag failed")
                self.notify("Drag failed", f"{type(exc).__name__}: {exc}", "red")

        return on_drag

    def _on_drag(self, i: int, event: viser.SceneNodeDragEvent[Any], t0: float) -> None:
        """One drag event, on the server's event loop: record the pointer and return at once.

        The ray cast (O(faces): ~90 ms for 170 000 triangles) runs in ``_process_pointers`` on the
        planner's pointer threads, so a detailed mesh in one browser never stalls the event loop
        that serves every browser.  Positions that are not finite or absurdly far are ignored like a
        pointer off the object (an end still re-solves).
        """
        if self._closed:
            return
        if event.phase == "start":
            self.dragging = i
            self.selected = i
            # pressed on the sphere (every drag in a browser): the finger stays on its own face
            origin, through = _finite_point(event.client.camera.position), _finite_point(event.end_position)
            self._grabbed[i] = origin is not None and through is not None and self.state.grabs(i, origin, through)
            return
        self.drag_events += 1
        final = event.phase == "end"
        origin = _finite_point(event.client.camera.position)
        through = _finite_point(event.end_position)
        if origin is None or through is None:
            self.ignored_drags += 1
        with self._pointer_lock:
            old = self._pointers.get(i)
            if (origin is None or through is None) and old is not None:
                origin, through, t0 = old.origin, old.through, old.t0  # keep the last usable position
            self._pointers[i] = Pointer(origin, through, t0, final or (old is not None and old.final))
        self.pointer_worker.submit(True)

    def _process_pointers(self, _: bool) -> None:
        """The newest pointer of each dragged finger: cast it, move the sphere at once, request a re-solve."""
        with self._pointer_lock:
            items = sorted(self._pointers.items())
            self._pointers.clear()
        for i, ptr in items:
            if self._closed:
                return
            try:
                hit_point = None
                if ptr.origin is not None and ptr.through is not None:
                    hit = self.state.drag_ray(i, ptr.origin, ptr.through, stay=self._grabbed.get(i, False))
                    if hit.hit:
                        hit_point = hit.point
                        with self.client.atomic():
                            moved = self.view.move_finger(i, hit.point, hit.normal, blocking=False)
                        if moved:
                            self.client.flush()
                        self.move_latencies.append(time.perf_counter() - ptr.t0)
                        if len(self.move_latencies) > MAX_SAMPLES:
                            del self.move_latencies[: MAX_SAMPLES // 5]
                if ptr.final and self.dragging == i:
                    self.dragging = None
                if hit_point is not None or ptr.final:
                    self.request(Request("drag-end" if ptr.final else "drag",
                                         t_event=ptr.t0 if hit_point is not None else None,
                                         notify=False, final=ptr.final))
            except ScenarioError as exc:
                self.notify("Cannot move the finger", str(exc), "red")
            except Exception as exc:
                log.exception("drag failed")
                self.notify("Drag failed", f"{type(exc).__name__}: {exc}", "red")

    # ---- the panel's actions

    def _wire(self) -> None:
        p = self.panel
        on = functools.partial(self._on, debounce=True)  # typed values: applied once the typing stops
        pick = self._on  # menus: applied at once
        pick(p.preset, self._choose_preset)
        pick(p.shape, self._choose_shape)
        on(p.box, lambda: self.state.set_shape({"box": list(numbers(p.box.value, "object.shape.box", 3))}))
        on(p.pyramid_base, self._set_pyramid)
        on(p.pyramid_height, self._set_pyramid)
        on(p.mass, lambda: self.state.set_mass(number(p.mass.value, "object.mass")))
        on(p.tilt_axis, self._set_tilt)
        on(p.tilt_angle, self._set_tilt)
        for menu in (p.motion, p.edge, p.sense):
            pick(menu, functools.partial(self._set_motion, menu))
        for vec in (p.slide, p.linear, p.angular, p.about):
            on(vec, functools.partial(self._set_motion, vec))
        on(p.env_mu, lambda: self.state.set_env_mu(number(p.env_mu.value, "environment.floor.mu")))
        on(p.finger_mu, lambda: self.state.set_finger_defaults(mu=number(p.finger_mu.value, "finger_defaults.mu")))
        on(p.f_max, lambda: self.state.set_finger_defaults(f_max=number(p.f_max.value, "finger_defaults.f_max")))
        on(p.cone_edges, lambda: self.state.set_model(cone_edges=whole(p.cone_edges.value, "model.cone_edges")))
        on(p.gravity, lambda: self.state.set_gravity(number(p.gravity.value, "gravity")))
        pick(p.finger, self._select_finger)
        on(p.finger_point, self._type_finger_point)
        pick(p.add_finger, self._add_finger, button=True)
        pick(p.remove_finger, self._remove_finger, button=True)
        pick(p.export_plan, self._export_plan, button=True)
        pick(p.save_scenario, self._save_scenario, button=True)
        pick(p.reset_view, self._reset_view, button=True)
        p.on_undo = lambda: self._safe(self._undo)
        p.on_redo = lambda: self._safe(functools.partial(self._undo, redo=True))
        p.upload_scenario.on_upload(self._guard(self._upload_scenario))
        p.upload_mesh.on_upload(self._guard(self._upload_mesh))

    def _guard(self, action: Callable[[], Any], handle: Any = None) -> Callable[[Any], None]:
        def cb(event: Any) -> None:
            if getattr(event, "client", None) is None or self._closed:
                return  # set by the program (panel sync), not by the user
            self._safe(action, handle)
        return cb

    def _on(self, handle: Any, action: Callable[[], Any], *, button: bool = False, debounce: bool = False) -> None:
        if button:
            handle.on_click(self._guard(action))
            return
        if debounce:
            async def typed(event: Any) -> None:
                # On the event loop: hold the input (panel syncs keep off it) until its value is applied.
                if getattr(event, "client", None) is None or self._closed:
                    return
                self.panel.hold(handle)
                self.panel.typing(handle)
                if not self.inputs.touch(id(handle), lambda: self._safe(action, handle)):
                    self.panel.release(handle)  # held once already, by the value it replaces

            handle.on_update(typed)
            return

        async def hold(event: Any) -> None:
            # On the event loop, right after viser stored the browser's value and before it hands the
            # callback below to a thread: until that callback has read the value, panel syncs keep off.
            if getattr(event, "client", None) is not None and not self._closed:
                self.panel.hold(handle)

        handle.on_update(hold)
        handle.on_update(self._guard(action, handle))

    def _safe(self, action: Callable[[], Any], handle: Any = None) -> None:
        """Run a panel action; an edit (returns a version) is solved; errors become notifications."""
        held = handle is not None and id(handle) in self.panel.held
        try:
            out = action()
            if held:
                held = False
                self.panel.release(handle)
            if isinstance(out, Request):
                self.request(out)
            elif isinstance(out, int) and not isinstance(out, bool):
                self.request(Request("edit"))
        except GrasplessError as exc:
            if held:
                held = False
                self.panel.release(handle)
            self.notify("Cannot apply this change", str(exc), "red")
            self._resync()
            self._resync_later()
        except Exception as exc:
            if held:
                held = False
                self.panel.release(handle)
            log.exception("panel action failed")
            self.notify("Something went wrong", f"{type(exc).__name__}: {exc}", "red")
            self._resync()
        finally:
            if held:
                self.panel.release(handle)

    def _resync_later(self) -> None:
        """``_resync`` once the typing grace is over (a field typed in just now is left alone until then)."""
        loop = self.planner.server._event_loop

        def later() -> None:
            if not self._closed:
                self.planner.pointer_executor.submit(self._resync)

        try:
            loop.call_soon_threadsafe(loop.call_later, TYPING_GRACE + 0.1, later)
        except RuntimeError:  # the server is stopping
            pass

    def _resync(self) -> None:
        if self._closed:
            return
        good = self.state.good
        if good is None:
            return
        try:
            with self.client.atomic():
                self.panel.sync(good, self.edges, classify_motion(good.scenario, good.pose, self.edges),
                                self.selected)
        except Exception:
            log.exception("panel sync failed")

    def _choose_preset(self) -> Request | None:
        stem = self.panel.preset.value
        if stem not in preset_paths():
            if stem in self.panel.preset.options:
                return None  # the "uploaded: ..." entry
            raise ScenarioError("preset", f"no preset named {str(stem)[:60]!r}")
        if self.history.dirty:  # ask first: the switch would discard edits (they stay undoable)
            good = self.state.good
            label = self._label_of(good.name) if good is not None else stem
            put(self.panel.preset, label)
            self.panel.confirm("Discard your edits?",
                               f"Loading **{stem}** replaces the scenario you have edited "
                               "(Undo brings it back).", f"Load {stem}",
                               lambda: self._safe(lambda: self._load_preset(stem)))
            return None
        return self._load_preset(stem)

    def _load_preset(self, stem: str) -> Request:
        self.selected = 0
        self.panel.custom_motion = False
        self.panel.forget_typing()
        self.state.load_preset(stem)
        return Request("load", camera=True, preset_label=stem)

    def _label_of(self, name: str) -> str:
        return name if name in preset_paths() else f"uploaded: {name}"

    def _undo(self, redo: bool = False) -> Request | None:
        entry = self.history.redo() if redo else self.history.undo()
        if entry is None:
            self.notify("Nothing to redo" if redo else "Nothing to undo", "no further edits recorded", "blue")
            return None
        restore(self.state, entry)
        self.panel.forget_typing()
        n = len(entry.data.get("fingers", []))
        self.selected = min(self.selected, max(n - 1, 0))
        return Request("undo", preset_label=self._label_of(entry.name), camera=entry.load)

    def _choose_shape(self) -> int | None:
        good = self.state.good
        if good is None:
            return None
        kind = self.panel.shape.value
        if kind not in SHAPES:
            raise ScenarioError("object.shape", f"no shape {str(kind)[:60]!r} (choose one of {', '.join(SHAPES)})")
        size = np.ptp(good.scenario.body.vertices, axis=0)
        current = good.data["object"]["shape"]
        if kind == "box" and "box" not in current:
            return self.state.set_shape({"box": [round(float(v), 4) for v in size]})
        if kind == "pyramid" and "pyramid" not in current:
            return self.state.set_shape({"pyramid": {"base": [round(float(size[0]), 4), round(float(size[1]), 4)],
                                                     "height": round(float(size[2]), 4)}})
        if kind == "mesh" and ("box" in current or "pyramid" in current):
            if self._last_mesh is None:
                raise ScenarioError("object.shape", "upload a mesh file first (STL, OBJ or PLY, button below)")
            return self.state.upload_mesh(*self._last_mesh)
        return None

    def _set_pyramid(self) -> int:
        p = self.panel
        return self.state.set_shape({"pyramid": {
            "base": list(numbers(p.pyramid_base.value, "object.shape.pyramid.base", 2)),
            "height": number(p.pyramid_height.value, "object.shape.pyramid.height")}})

    def _set_tilt(self) -> int:
        p = self.panel
        return self.state.set_tilt(numbers(p.tilt_axis.value, "pose.rotation.axis", 3),  # type: ignore[arg-type]
                                   number(p.tilt_angle.value, "pose.rotation.angle_deg"))

    def _set_motion(self, source: Any = None) -> int | None:
        p = self.panel
        if source is not None and hasattr(source, "options") and source.value not in source.options:
            raise ScenarioError("motion", f"{str(source.value)[:60]!r} is not one of the menu's options")
        inputs = {id(p.slide): "motion.linear", id(p.linear): "motion.linear", id(p.angular): "motion.angular",
                  id(p.about): "motion.about"}
        if id(source) in inputs:  # checked even when hidden (not used by this kind of motion)
            numbers(source.value, inputs[id(source)], 3)
        if p.motion.value not in LABEL_TO_MOTION:
            raise ScenarioError("motion", f"no motion {str(p.motion.value)[:60]!r}")
        if p.sense.value not in SENSES:
            raise ScenarioError("motion", f"no sense {str(p.sense.value)[:60]!r}")
        kind = LABEL_TO_MOTION[p.motion.value]
        if source is p.motion:  # a custom twist that happens to be a slide stays "custom twist" on screen
            p.custom_motion = kind == "custom"
        p.show_motion_inputs(kind)
        if kind == "slide":
            return self.state.set_slide(numbers(p.slide.value, "motion.linear", 3))  # type: ignore[arg-type]
        if kind == "still":
            return self.state.set_still()
        if kind == "tumble":
            labels = [e.label for e in self.edges]
            if not labels:
                raise ScenarioError("motion", "there is no floor edge to tumble about (the object touches "
                                              "the floor at fewer than two points)")
            if p.edge.value not in labels:
                raise ScenarioError("motion", f"no floor edge {str(p.edge.value)[:80]!r}")
            edge = self.edges[labels.index(p.edge.value)]
            # a new edge or kind: take the sense the solver accepts; the sense menu itself is obeyed
            return self.state.set_tumble(edge, 1 if p.sense.value == SENSES[0] else -1,
                                         auto=source is not p.sense)
        return self.state.set_motion(np.array(numbers(p.linear.value, "motion.linear", 3)),
                                     np.array(numbers(p.angular.value, "motion.angular", 3)),
                                     np.array(numbers(p.about.value, "motion.about", 3)))

    def _select_finger(self) -> None:
        value = str(self.panel.finger.value)
        n = len(self.state.data["fingers"])
        if not (value.isdecimal() and len(value) <= 3 and int(value) < n):
            raise ScenarioError("fingers", f"no finger {value[:20]!r} (there are {n})")
        self.selected = int(value)
        good = self.state.good
        if good is not None and self.selected < good.scenario.n:
            put(self.panel.finger_point, tuple(round(float(v), 6) for v in good.scenario.fingers[self.selected].point))

    def _type_finger_point(self) -> int:
        point = np.array(numbers(self.panel.finger_point.value, f"fingers[{self.selected}].point", 3))
        if float(np.max(np.abs(point))) > MAX_COORDINATE:
            raise ScenarioError(f"fingers[{self.selected}].point", f"must be within {MAX_COORDINATE:g} m")
        good = self.state.good
        hint = surface_normal_hint(good.scenario, point) if good is not None else None
        return self.state.move_finger(self.selected, point, None if hint is None else np.asarray(hint))

    def _add_finger(self) -> int:
        v = self.state.add_finger()
        self.selected = len(self.state.data["fingers"]) - 1
        return v

    def _remove_finger(self) -> int:
        v = self.state.remove_finger(self.selected)
        self.selected = max(0, self.selected - 1)
        return v

    def _export_plan(self) -> None:
        name, content = self.state.plan_file()
        self.client.send_file_download(name, content, save_immediately=True)

    def _save_scenario(self) -> None:
        name, content = self.state.scenario_file()
        self.client.send_file_download(name, content, save_immediately=True)

    def _reset_view(self) -> None:
        if self.state.good is not None:
            self.view.set_camera(self.state.good)

    def _upload_scenario(self) -> Request:
        f = self.panel.upload_scenario.value
        self.state.upload_scenario(str(f.name), bytes(f.content))  # size-checked before parsing
        self.selected = 0
        self.panel.custom_motion = False
        self.notify("Scenario uploaded", f"{str(f.name)[:80]!r} opened", "green")
        return Request("load", camera=True, preset_label=f"uploaded: {self.state.name}")

    def _upload_mesh(self) -> Request:
        f = self.panel.upload_mesh.value
        self.state.upload_mesh(str(f.name), bytes(f.content))  # size-checked before parsing
        self._last_mesh = (str(f.name), bytes(f.content))
        self.notify("Mesh uploaded", f"{str(f.name)[:80]!r} is the object now", "green")
        return Request("edit", camera=True)  # frame the new object (it may be far bigger or smaller)


class Planner:
    """The viser server of the planner.  ``Planner(path, port=0)`` for tests; ``stop()`` frees the port.

    ``workers`` threads solve for every browser; a browser whose solves have
    become slow (``SLOW_SOLVE_SECONDS``) moves to ``slow_workers`` threads of
    its own, so it cannot hold up the others.  Every browser's uploads go to
    its own folder inside ``upload_root`` (a temporary folder), deleted when
    the browser leaves; ``stop()`` deletes ``upload_root``.
    """

    def __init__(self, scenario_path: Path | str = DEFAULT_SCENARIO, host: str = "127.0.0.1", port: int = 8080,
                 *, workers: int = 2, slow_workers: int = 1, verbose: bool = False,
                 input_delay: float = INPUT_DELAY) -> None:
        self.scenario_path = Path(scenario_path)
        #: seconds a typed number waits for the next keystroke before it is applied (app.web.inputs)
        self.input_delay = input_delay
        PlannerState.from_file(self.scenario_path).close()  # raises ScenarioError before anything starts
        self.executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="graspless-solve")
        self.slow_executor = ThreadPoolExecutor(max_workers=slow_workers, thread_name_prefix="graspless-slow")
        #: ray casts of drag events (short jobs, kept apart from the solves)
        self.pointer_executor = ThreadPoolExecutor(max_workers=2, thread_name_prefix="graspless-pointer")
        self.sessions: dict[int, ClientSession] = {}
        self._lock = threading.Condition()
        self._stopped = False
        self.upload_root = Path(tempfile.mkdtemp(prefix="graspless-planner-"))
        try:
            self.server = viser.ViserServer(host=host, port=port, label="graspless planner", verbose=verbose)
        except BaseException:
            shutil.rmtree(self.upload_root, ignore_errors=True)
            raise
        self.server.gui.configure_theme(control_width="large", show_share_button=False,
                                        brand_color=(31, 119, 180))
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        host = self.server.get_host()
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else ("localhost" if host == "::" else host)
        return f"http://{shown}:{self.port}/"

    def new_upload_dir(self, client_id: int) -> Path:
        """A fresh upload folder for one browser, inside ``upload_root``."""
        return Path(tempfile.mkdtemp(prefix=f"client-{client_id}-", dir=self.upload_root))

    def _connect(self, client: viser.ClientHandle) -> None:
        if self._stopped or client.client_id not in self.server.get_clients():
            return  # stopping, or the browser left before its session could start
        try:
            session = ClientSession(self, client)
        except Exception as exc:
            if self._stopped:
                return  # stopping: the upload folders are gone
            log.exception("could not start a session")
            try:
                client.add_notification("The planner could not start", str(exc), color="red")
            except Exception:
                pass
            return
        with self._lock:
            # The browser may have left (or the planner stopped) while its session was being built:
            # viser forgets a client before it runs the disconnect callbacks, so this check and
            # _disconnect never both miss it.
            gone = self._stopped or client.client_id not in self.server.get_clients()
            if not gone:
                self.sessions[client.client_id] = session
                self._lock.notify_all()
        if gone:
            session.close()

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def wait_for_session(self, count: int = 1, timeout: float = 30.0) -> list[ClientSession]:
        """Block until ``count`` browsers are connected (tests)."""
        with self._lock:
            if not self._lock.wait_for(lambda: len(self.sessions) >= count, timeout):
                raise TimeoutError(f"{len(self.sessions)} of {count} browsers connected after {timeout} s")
            return list(self.sessions.values())

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the server; wait up to ``timeout`` s in all for running solves; delete every upload folder."""
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
            sessions = list(self.sessions.values())
            self.sessions.clear()
        deadline = time.monotonic() + timeout
        for s in sessions:
            s.begin_close()
        for s in sessions:
            s.finish_close(deadline - time.monotonic())
        self.server.stop()
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.slow_executor.shutdown(wait=False, cancel_futures=True)
        self.pointer_executor.shutdown(wait=False, cancel_futures=True)
        shutil.rmtree(self.upload_root, ignore_errors=True)

    def __enter__(self) -> Planner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def serve(scenario_path: Path, host: str = "127.0.0.1", port: int = 8080) -> int:
    """Start the planner, print its address and block until Ctrl-C."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        planner = Planner(scenario_path, host=host, port=port)
    except ScenarioError as exc:
        print(f"{scenario_path}: {exc}")
        return 2
    except OSError as exc:
        print(f"graspless serve: cannot listen on {host}:{port}: {exc}")
        return 1
    print(f"graspless planner: {planner.url}  (scenario {scenario_path}; Ctrl-C to stop)", flush=True)
    stop = threading.Event()

    def on_signal(signum: int, frame: object) -> None:
        del signum, frame
        stop.set()

    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
    try:
        while not stop.wait(0.5):
            pass
        print("\nstopping", flush=True)
    except KeyboardInterrupt:
        print("\nstopping", flush=True)
    finally:
        planner.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


__all__ = ["ClientSession", "Planner", "Request", "merge_requests", "serve"]
