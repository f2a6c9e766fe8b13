"""The planner's "Sweep" tab: a sweep along a motion from the current scenario, its plot and a time slider.

What varies: the tilt (a tumble about the current floor edge: the object
rotated about the world direction of the scenario's angular velocity, from
the current pose), a finger's path (from a marked start point to a marked
end point: drag the finger there and press "Mark"), the fingers' mu, f_max,
or gravity; over a range, with a number of samples.  "Run" solves on this
tab's own thread (never on the event loop, never on the solver threads the
other browsers share), shows a progress bar and can be cancelled; then the
plot (``solver.studies.sweep_plot``) and a slider that scrubs the scene
through the samples, fingers coloured by the *scheduled* modes.  "Export
schedule" downloads the ``graspless-schedule/1`` file.

The app builds no matrix here: every number comes from ``solver.sweep``'s
frozen result; drawing goes through the session's ``SceneView``.
"""

from __future__ import annotations

import dataclasses
import html
import logging
import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import viser

log = logging.getLogger(__name__)

KINDS = {
    "tilt": "tilt angle [deg] (tumble about the floor edge)",
    "path": "finger path (marked start → end)",
    "mu": "finger μ",
    "f_max": "finger f_max [N]",
    "gravity": "gravity g [m/s²]",
}
LABEL_TO_KIND = {v: k for k, v in KINDS.items()}
#: Most samples the tab runs (the CLI takes up to 10,000).
MAX_TAB_SAMPLES = 400
#: Least time between two progress bar updates [s].
PROGRESS_PERIOD = 0.1


def rotation_about(axis_world: np.ndarray, deg: float, R0: np.ndarray) -> tuple[list[float], float]:
    """Axis and angle [deg] of Rot(axis_world, deg) @ R0 (Rodrigues; for the tilt's pose values)."""
    a = np.asarray(axis_world, float)
    a = a / np.linalg.norm(a)
    t = math.radians(deg)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    R = (np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K) @ R0
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    if angle < 1e-12:
        return [0.0, 0.0, 1.0], 0.0
    if abs(angle - math.pi) < 1e-6:
        w, v = np.linalg.eigh((R + R.T) / 2)
        axis = v[:, int(np.argmax(w))]
    else:
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * math.sin(angle))
    return [float(x) + 0.0 for x in axis], math.degrees(angle)


def build_vary(
    kind: str,
    data: dict[str, Any],
    rotation: np.ndarray,
    lo: float,
    hi: float,
    samples: int,
    finger: int,
    start: list[float] | None,
    end: list[float] | None,
) -> list[dict[str, Any]]:
    """The ``vary`` entries of a sweep of ``kind`` from the current scenario ``data`` (as read)."""
    if kind == "tilt":
        w = np.asarray(data.get("motion", {}).get("angular", [0.0, 0.0, 0.0]), float)
        if np.linalg.norm(w) < 1e-12:
            raise ValueError("the tilt sweep tumbles about the floor edge: choose a tumble in the Motion tab")
        axis_world = rotation @ (w / np.linalg.norm(w))
        axes, angles = [], []
        for k in range(samples):
            ax, ang = rotation_about(axis_world, lo + (hi - lo) * k / (samples - 1), rotation)
            axes.append(ax)
            angles.append(ang)
        # the angle first: the plot's x axis is the first varied number
        return [{"key": "pose.rotation.angle_deg", "values": angles}, {"key": "pose.rotation.axis", "values": axes}]
    if kind == "path":
        if start is None or end is None:
            raise ValueError("mark the finger path's start and end first (drag the finger there, press Mark)")
        return [{"key": f"fingers[{finger}].point", "from": start, "to": end}]
    if kind in ("mu", "f_max"):
        n = len(data.get("fingers", []))
        return [{"key": f"fingers[{i}].{kind}", "from": lo, "to": hi} for i in range(n)]
    if kind == "gravity":
        return [{"key": "gravity", "from": lo, "to": hi}]
    raise ValueError(f"unknown kind of sweep {kind!r}")


class SweepTab:
    """The widgets and the runs of one browser's Sweep tab."""

    def __init__(self, session: Any, container: Any) -> None:
        self.session = session
        self.client = session.client
        gui = self.client.gui
        self._pool: ThreadPoolExecutor | None = None
        self._cancel = threading.Event()
        self._running = False
        self._lock = threading.Lock()
        self.result: Any = None
        self._base: Any = None
        self._drawn: dict[int, Any] = {}
        self._last_progress = 0.0
        self.start: list[float] | None = None
        self.end: list[float] | None = None
        with container:
            self.kind = gui.add_dropdown("Varies", list(KINDS.values()), initial_value=KINDS["tilt"])
            self.range = gui.add_vector2(
                "From, to", (0.0, 30.0), step=0.5, hint="tilt: degrees from the current pose; μ, f_max, g: the values"
            )
            self.finger = gui.add_number("Finger", 0, min=0, max=11, step=1, visible=False)
            self.mark_start = gui.add_button("Mark start (finger's point)", visible=False)
            self.mark_end = gui.add_button("Mark end (finger's point)", visible=False)
            self.samples = gui.add_number("Samples", 21, min=2, max=MAX_TAB_SAMPLES, step=1)
            self.thresholds = gui.add_vector2(
                "min z, min fraction",
                (0.0, 0.8),
                step=0.05,
                hint="a scheduled combination reaches max(min z, fraction × best z)",
            )
            self.run = gui.add_button("Run sweep", icon=viser.Icon.PLAYER_PLAY)
            self.cancel = gui.add_button("Cancel", icon=viser.Icon.PLAYER_STOP, color="red", disabled=True)
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.status = gui.add_html(
                '<div data-testid="sweep-status" data-state="idle">choose what varies and press Run</div>'
            )
            self.plot = gui.add_plotly(_empty_figure(), aspect=1.1, visible=False)
            self.slider = gui.add_slider("Sample", min=0, max=1, step=1, initial_value=0, visible=False)
            self.sample_info = gui.add_html("", visible=False)
            self.export = gui.add_button("Export schedule", icon=viser.Icon.DOWNLOAD, disabled=True)
        self.kind.on_update(self._guard(self._kind_changed))
        self.mark_start.on_click(self._guard(lambda: self._mark("start")))
        self.mark_end.on_click(self._guard(lambda: self._mark("end")))
        self.run.on_click(self._guard(self._start))
        self.cancel.on_click(self._guard(self._cancel.set))
        self.slider.on_update(self._guard(self._scrub))
        self.export.on_click(self._guard(self._export))

    # ---- wiring helpers

    def _guard(self, action: Any) -> Any:
        def cb(event: Any) -> None:
            if getattr(event, "client", None) is None or self.session.closed:
                return
            try:
                action()
            except Exception as exc:  # a bad request never ends the planner
                if not isinstance(exc, (ValueError, self._errors())):
                    log.exception("sweep tab action failed")
                self.session.notify("Sweep", str(exc), "red")

        return cb

    @staticmethod
    def _errors() -> type[Exception]:
        from solver import GrasplessError

        return GrasplessError

    def _kind_changed(self) -> None:
        kind = LABEL_TO_KIND.get(self.kind.value, "tilt")
        for h in (self.finger, self.mark_start, self.mark_end):
            h.visible = kind == "path"
        self.range.visible = kind != "path"
        good = self.session.state.good
        if good is not None and kind in ("mu", "f_max", "gravity"):
            f = good.scenario.fingers
            now = {"mu": f[0].mu if f else 0.5, "f_max": f[0].f_max if f else 10.0, "gravity": good.scenario.gravity}
            self.range.value = (float(now[kind]), float(now[kind]) * 2.0 if now[kind] else 1.0)

    def _mark(self, which: str) -> None:
        good = self.session.state.good
        i = int(self.finger.value)
        if good is None or not 0 <= i < good.scenario.n:
            raise ValueError(f"Finger: no finger {i} in the scenario")
        p = [float(v) + 0.0 for v in good.scenario.fingers[i].point]
        setattr(self, which, p)
        self._say(
            "idle",
            f"path {which}: finger {i} at {_fmt(p)}"
            + (f"; start {_fmt(self.start)}" if which == "end" and self.start else ""),
        )

    def _say(self, state: str, text: str) -> None:
        self.status.content = (
            f'<div data-testid="sweep-status" data-state="{state}" style="font-size:0.85em">{html.escape(text)}</div>'
        )

    # ---- running

    def _sweep_dict(self) -> tuple[dict[str, Any], Any]:
        from solver.io.scenario import rotation_matrix

        _, data, base, _, _, _ = self.session.state.snapshot()
        good = self.session.state.good
        if good is None:
            raise ValueError("no valid scenario to sweep yet")
        read = good.scenario.to_dict()
        rot = read["pose"]["rotation"]
        R0 = rotation_matrix(np.asarray(rot["axis"], float), float(rot["angle_deg"]))
        samples = int(self.samples.value)
        if not 2 <= samples <= MAX_TAB_SAMPLES:
            raise ValueError(f"Samples: from 2 to {MAX_TAB_SAMPLES} in the planner, got {samples}")
        lo, hi = (float(v) for v in self.range.value)
        zmin, frac = (float(v) for v in self.thresholds.value)
        kind = LABEL_TO_KIND.get(self.kind.value, "tilt")
        vary = build_vary(kind, read, R0, lo, hi, samples, int(self.finger.value), self.start, self.end)
        return (
            {
                "format": "graspless-sweep/1",
                "name": f"{good.scenario.name or 'scenario'}: {KINDS[kind]}",
                "scenario": read,
                "samples": samples,
                "vary": vary,
                "schedule": {"min_stability": zmin, "min_fraction": frac},
            },
            base,
        )

    def _start(self) -> None:
        from solver.studies.sweep import read_sweep

        with self._lock:
            if self._running:
                raise ValueError("a sweep is running: wait for it or press Cancel")
            d, base = self._sweep_dict()
            sw = read_sweep(d, base_dir=base)  # SweepError names the key
            self._running = True
        self._cancel.clear()
        self.run.disabled = True
        self.cancel.disabled = False
        self.progress.value = 0.0
        self.progress.visible = True
        self._say("running", f"solving {sw.samples} samples…")
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-sweep")
        self._pool.submit(self._solve, sw, base)

    def _progress(self, done: int, total: int) -> None:
        now = time.monotonic()
        if now - self._last_progress >= PROGRESS_PERIOD or done == total:
            self._last_progress = now
            self.progress.value = 100.0 * done / total
            self._say("running", f"solved {done} of {total} samples")

    def _solve(self, sw: Any, base: Any) -> None:
        from solver.studies.sweep import SweepCancelled, sweep

        try:
            result = sweep(
                sw, progress=self._progress, chunk=4, cancelled=lambda: self._cancel.is_set() or self.session.closed
            )
        except SweepCancelled as exc:
            self._finish(None, f"cancelled: {exc}", "cancelled")
            return
        except Exception as exc:
            if not isinstance(exc, (ValueError, self._errors())):
                log.exception("sweep failed")
            self._finish(None, f"failed: {exc}", "failed")
            return
        self._finish(result, "", "done")

    def _finish(self, result: Any, text: str, state: str) -> None:
        try:
            if self.session.closed:
                return
            with self.client.atomic():
                self.progress.visible = False
                self.run.disabled = False
                self.cancel.disabled = True
                if result is None:
                    self._say(state, text)
                    return
                self._show(result)
            self.client.flush()
            self._scrub()
        except Exception:
            log.exception("showing the sweep failed")
        finally:
            with self._lock:
                self._running = False

    def _show(self, result: Any) -> None:
        from solver.studies import sweep_plot

        self.result = result
        self._drawn = {}
        fig = sweep_plot.figure(result)
        fig.update_layout(
            legend={"orientation": "h", "y": -0.25},
            title={"font": {"size": 12}},
            margin={"l": 40, "r": 10, "t": 40, "b": 40},
        )  # the panel is narrow
        self.plot.figure = fig
        self.plot.visible = True
        k_max = len(result.samples) - 1
        self.slider.max = k_max
        self.slider.value = 0
        self.slider.visible = True
        self.sample_info.visible = True
        self.export.disabled = False
        self._say(
            "done",
            f"{result.status}: {result.switches} switches (following the per-sample best: "
            f"{result.best_switches}); drag the Sample slider to scrub the scene",
        )

    # ---- scrubbing and export

    def _sample_solved(self, k: int) -> Any:
        """Sample k's scenario solved, with its plan's best replaced by the scheduled combination."""
        from app.state.planner_state import solve_data
        from solver import Choice, PlanStatus

        if k in self._drawn:
            return self._drawn[k]
        r = self.result
        sw = r.sweep
        solved = solve_data(sw.scenario_data(k), sw.base_dir)
        plan = solved.plan
        c = r.scheduled[k]
        if c is None:
            plan = dataclasses.replace(plan, status=PlanStatus.NO_STABLE_MODE, best_index=None, equivalent=())
        else:
            idx = next(i for i, x in enumerate(plan.combinations) if x.modes == c.modes)
            plan = dataclasses.replace(
                plan,
                status=PlanStatus.STABLE,
                best=Choice(c.modes, c.f_com, c.stability),
                best_index=idx,
                equivalent=(),
            )
        _ = plan.nominal  # computed here, not while drawing
        out = dataclasses.replace(solved, plan=plan)
        if len(self._drawn) > 64:
            self._drawn.clear()
        self._drawn[k] = out
        return out

    def _scrub(self) -> None:
        r = self.result
        if r is None:
            return
        k = max(0, min(int(self.slider.value), len(r.samples) - 1))
        solved = self._sample_solved(k)
        c = r.scheduled[k]
        from solver.studies.sweep_plot import mode_label

        values = ", ".join(f"{key} = {_fmt(v)}" for key, v in r.sweep.values(k).items())
        sched = "gap (no eligible combination)" if c is None else f"{mode_label(c.modes)}, z = {c.stability:.4g}"
        view = self.session.view
        with view.lock, self.client.atomic():
            view.draw(solved)
            self.sample_info.content = (
                f'<div data-testid="sweep-sample" data-k="{k}" style="font-size:0.82em">sample {k} '
                f"(t = {r.sweep.t(k):.3g}): {html.escape(values)}<br>scheduled: {html.escape(sched)}</div>"
            )
        self.client.flush()

    def _export(self) -> None:
        if self.result is None:
            raise ValueError("run a sweep first")
        self.client.send_file_download(
            "sweep.schedule.json", (self.result.to_json() + "\n").encode(), save_immediately=True
        )


def _fmt(v: Any) -> str:
    if isinstance(v, list):
        return "(" + ", ".join(f"{float(x):.3g}" for x in v) + ")"
    return f"{float(v):.4g}"


def _empty_figure() -> Any:
    import plotly.graph_objects as go

    return go.Figure()


def attach(session: Any) -> SweepTab:
    """Add the Sweep tab to a session's panel (a tab of its tab group when it has one, else a folder)."""
    gui = session.client.gui
    tabs = getattr(session.panel, "tabs", None)
    container = tabs.add_tab("Sweep") if tabs is not None else gui.add_folder("Sweep", expand_by_default=False)
    return SweepTab(session, container)
