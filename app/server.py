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
import signal
import threading
import time
from collections.abc import Callable, Coroutine
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import viser

from solver import GrasplessError, ScenarioError

from .panel import LABEL_TO_MOTION, SENSES, Panel, put
from .scene import SceneView
from .state import (
    FloorEdge,
    PlannerState,
    Solved,
    classify_motion,
    floor_edges,
    no_stable_reason,
    preset_paths,
    solve_data,
    surface_normal_hint,
)
from .worker import LatestOnly

log = logging.getLogger(__name__)

#: Latency samples kept per browser (the oldest fifth is dropped beyond this).
MAX_SAMPLES = 5000

NoteColor = Literal["red", "yellow", "blue", "green"]

DEFAULT_SCENARIO = Path(__file__).resolve().parent.parent / "assets" / "scenarios" / "ex1-pinch.json"


@dataclass(frozen=True)
class Request:
    """What a solve is for.  ``t_event``: perf_counter() when the drag event arrived."""

    kind: str  # "load" | "edit" | "drag" | "drag-end"
    t_event: float | None = None
    notify: bool = True
    final: bool = False
    camera: bool = False
    preset_label: str | None = None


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


def percentile(values: list[float], q: float) -> float:
    if not values:
        return math.nan
    return float(np.percentile(np.asarray(values), q))


class ClientSession:
    """Everything of one browser: state, scene, panel, solver worker, latencies."""

    def __init__(self, planner: Planner, client: viser.ClientHandle) -> None:
        self.planner = planner
        self.client = client
        self.state = PlannerState.from_file(planner.scenario_path)
        self.view = SceneView(client, self._drag_callback)
        self.panel = Panel(client.gui, list(preset_paths()), self.state.name)
        self.worker: LatestOnly[Request] = LatestOnly(planner.executor, self._run, merge_requests)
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
        self.draws = 0
        self.last_error: str | None = None
        self._last_mesh: tuple[str, bytes] | None = None
        self._last_note: tuple[str, str, float] = ("", "", 0.0)
        self._closed = False
        self._wire()
        self.request(Request("load", camera=True, preset_label=self.state.name))

    # ---- lifetime

    def close(self) -> None:
        self._closed = True
        self.worker.close()
        self.worker.wait_idle(5.0)
        self.state.close()

    def request(self, req: Request) -> None:
        self.worker.submit(req)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        return self.worker.wait_idle(timeout)

    # ---- notifications

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        now = time.monotonic()
        last = self._last_note
        if (title, body) == last[:2] and now - last[2] < 4.0:
            return
        self._last_note = (title, body, now)
        self.notifications.append((title, body))
        try:
            self.client.add_notification(title, body, auto_close_seconds=8.0, color=color)
        except Exception:
            log.exception("notification failed")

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
            self._failed(req, version, str(exc))
            return
        except Exception as exc:  # a bug in the numerics must not stop the planner
            log.exception("solve failed")
            self._failed(req, version, f"internal error: {type(exc).__name__}: {exc}")
            return
        self.state.accept(version, solved)
        if self.state.good is not solved:
            return  # a newer result is on screen already
        self.last_error = None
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
        if not solved.plan.stable and (req.notify or req.final):
            self.notify("No stable mode", no_stable_reason(solved.plan), "yellow")

    def _failed(self, req: Request, version: int, message: str) -> None:
        self.last_error = message
        if req.notify or req.final:
            self.notify("Scenario rejected", f"{message}. The last valid scenario stays on screen.", "red")
        if self.state.revert(version) and self.state.good is not None:
            self._draw(self.state.good, dataclasses.replace(req, t_event=None, camera=False), current=True,
                       note=f"last change rejected: {message}")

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
        if event.phase == "start":
            self.dragging = i
            self.selected = i
            return
        final = event.phase == "end"
        hit = self.state.drag_ray(i, np.asarray(event.client.camera.position, dtype=float),
                                  np.asarray(event.end_position, dtype=float))
        if hit.hit:
            with self.client.atomic():
                moved = self.view.move_finger(i, hit.point, hit.normal)
            if moved:
                self.client.flush()
            self.move_latencies.append(time.perf_counter() - t0)
            if len(self.move_latencies) > MAX_SAMPLES:
                del self.move_latencies[: MAX_SAMPLES // 5]
        if final:
            self.dragging = None
        if hit.hit or final:
            self.request(Request("drag-end" if final else "drag", t_event=t0 if hit.hit else None,
                                 notify=False, final=final))

    # ---- the panel's actions

    def _wire(self) -> None:
        p = self.panel
        on = self._on
        on(p.preset, self._choose_preset)
        on(p.shape, self._choose_shape)
        on(p.box, lambda: self.state.set_shape({"box": [float(v) for v in p.box.value]}))
        on(p.pyramid_base, self._set_pyramid)
        on(p.pyramid_height, self._set_pyramid)
        on(p.mass, lambda: self.state.set_mass(float(p.mass.value)))
        on(p.tilt_axis, self._set_tilt)
        on(p.tilt_angle, self._set_tilt)
        for h in (p.motion, p.slide, p.edge, p.sense, p.linear, p.angular, p.about):
            on(h, functools.partial(self._set_motion, h))
        on(p.env_mu, lambda: self.state.set_env_mu(float(p.env_mu.value)))
        on(p.finger_mu, lambda: self.state.set_finger_defaults(mu=float(p.finger_mu.value)))
        on(p.f_max, lambda: self.state.set_finger_defaults(f_max=float(p.f_max.value)))
        on(p.cone_edges, lambda: self.state.set_model(cone_edges=int(p.cone_edges.value)))
        on(p.gravity, lambda: self.state.set_gravity(float(p.gravity.value)))
        on(p.finger, self._select_finger)
        on(p.finger_point, self._type_finger_point)
        on(p.add_finger, self._add_finger, button=True)
        on(p.remove_finger, self._remove_finger, button=True)
        on(p.export_plan, self._export_plan, button=True)
        on(p.save_scenario, self._save_scenario, button=True)
        on(p.reset_view, self._reset_view, button=True)
        p.upload_scenario.on_upload(self._guard(self._upload_scenario))
        p.upload_mesh.on_upload(self._guard(self._upload_mesh))

    def _guard(self, action: Callable[[], Any]) -> Callable[[Any], None]:
        def cb(event: Any) -> None:
            if getattr(event, "client", None) is None or self._closed:
                return  # set by the program (panel sync), not by the user
            self._safe(action)
        return cb

    def _on(self, handle: Any, action: Callable[[], Any], *, button: bool = False) -> None:
        cb = self._guard(action)
        if button:
            handle.on_click(cb)
        else:
            handle.on_update(cb)

    def _safe(self, action: Callable[[], Any]) -> None:
        """Run a panel action; an edit (returns a version) is solved; errors become notifications."""
        try:
            out = action()
            if isinstance(out, Request):
                self.request(out)
            elif isinstance(out, int) and not isinstance(out, bool):
                self.request(Request("edit"))
        except GrasplessError as exc:
            self.notify("Cannot apply this change", str(exc), "red")
            self._resync()
        except Exception as exc:
            log.exception("panel action failed")
            self.notify("Something went wrong", f"{type(exc).__name__}: {exc}", "red")
            self._resync()

    def _resync(self) -> None:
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
            return None  # the "uploaded" entry
        self.selected = 0
        self.state.load_preset(stem)
        return Request("load", camera=True, preset_label=stem)

    def _choose_shape(self) -> int | None:
        good = self.state.good
        if good is None:
            return None
        kind = self.panel.shape.value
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
        return self.state.set_shape({"pyramid": {"base": [float(v) for v in p.pyramid_base.value],
                                                 "height": float(p.pyramid_height.value)}})

    def _set_tilt(self) -> int:
        p = self.panel
        return self.state.set_tilt(tuple(float(v) for v in p.tilt_axis.value),  # type: ignore[arg-type]
                                   float(p.tilt_angle.value))

    def _set_motion(self, source: Any = None) -> int | None:
        p = self.panel
        kind = LABEL_TO_MOTION.get(p.motion.value, "slide")
        p.show_motion_inputs(kind)
        if kind == "slide":
            return self.state.set_slide(tuple(float(v) for v in p.slide.value))  # type: ignore[arg-type]
        if kind == "still":
            return self.state.set_still()
        if kind == "tumble":
            labels = [e.label for e in self.edges]
            if p.edge.value not in labels:
                raise ScenarioError("motion", "there is no floor edge to tumble about (the object touches "
                                              "the floor at fewer than two points)")
            edge = self.edges[labels.index(p.edge.value)]
            # a new edge or kind: take the sense the solver accepts; the sense menu itself is obeyed
            return self.state.set_tumble(edge, 1 if p.sense.value == SENSES[0] else -1,
                                         auto=source is not p.sense)
        return self.state.set_motion(np.asarray(p.linear.value, float), np.asarray(p.angular.value, float),
                                     np.asarray(p.about.value, float))

    def _select_finger(self) -> None:
        self.selected = int(self.panel.finger.value)
        good = self.state.good
        if good is not None and self.selected < good.scenario.n:
            put(self.panel.finger_point, tuple(round(float(v), 6) for v in good.scenario.fingers[self.selected].point))

    def _type_finger_point(self) -> int:
        point = np.asarray(self.panel.finger_point.value, dtype=float)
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
        self.selected = 0
        self.state.upload_scenario(f.name, f.content)
        return Request("load", camera=True, preset_label=f"uploaded: {self.state.name}")

    def _upload_mesh(self) -> int:
        f = self.panel.upload_mesh.value
        v = self.state.upload_mesh(f.name, f.content)
        self._last_mesh = (f.name, f.content)
        return v


class Planner:
    """The viser server of the planner.  ``Planner(path, port=0)`` for tests; ``stop()`` frees the port."""

    def __init__(self, scenario_path: Path | str = DEFAULT_SCENARIO, host: str = "127.0.0.1", port: int = 8080,
                 *, workers: int = 2, verbose: bool = False) -> None:
        self.scenario_path = Path(scenario_path)
        PlannerState.from_file(self.scenario_path).close()  # raises ScenarioError before anything starts
        self.executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="graspless-solve")
        self.sessions: dict[int, ClientSession] = {}
        self._lock = threading.Condition()
        self._stopped = False
        self.server = viser.ViserServer(host=host, port=port, label="graspless planner", verbose=verbose)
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

    def _connect(self, client: viser.ClientHandle) -> None:
        try:
            session = ClientSession(self, client)
        except Exception as exc:
            log.exception("could not start a session")
            try:
                client.add_notification("The planner could not start", str(exc), color="red")
            except Exception:
                pass
            return
        with self._lock:
            self.sessions[client.client_id] = session
            self._lock.notify_all()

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

    def stop(self) -> None:
        if self._stopped:
            return
        self._stopped = True
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for s in sessions:
            s.close()
        self.server.stop()
        self.executor.shutdown(wait=False, cancel_futures=True)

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
