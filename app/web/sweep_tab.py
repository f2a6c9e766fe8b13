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
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import plotly.graph_objects as go
import viser

from app.state.rotations import turned_about
from app.state.solving import Solved, solve_data
from app.web.fields import SWEEP_FINGER, Field, keep_typed
from app.web.guards import tab_action
from app.web.hosts import BrowserHost, HasView
from app.web.in_flight import put
from solver import Choice, GrasplessError, PlanStatus, SweepResult
from solver.io.scenario import rotation_matrix
from solver.studies import sweep_plot
from solver.studies.sweep import Sweep, SweepCancelled, read_sweep, sweep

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
#: The tab's typed numbers, checked in words (``app.web.fields``); the range by what varies.
SAMPLES = Field("Samples", lo=2, hi=MAX_TAB_SAMPLES, whole=True)
THRESHOLDS = Field("min z, min fraction", lo=0.0)
RANGES = {
    "tilt": Field("From, to [deg]", lo=-360.0, hi=360.0),
    "path": Field("From, to"),
    "mu": Field("From, to (finger \N{GREEK SMALL LETTER MU})", lo=0.0, hi=lambda lim: lim.max_mu),
    "f_max": Field("From, to (finger f_max [N])", lo=0.0, above=True, hi=lambda lim: lim.max_force),
    "gravity": Field("From, to (g [m/s²])", lo=0.0, hi=lambda lim: lim.max_gravity),
}


@dataclass(frozen=True)
class SweepChoice:
    """What the tab's inputs ask for: what varies, over which range, how many samples, the schedule's floors.

    ``lo``, ``hi``: degrees from the current pose (tilt) or the values (mu, f_max,
    g); ``finger``, ``start``, ``end``: the finger path's finger and marked points.
    """

    kind: str
    lo: float
    hi: float
    samples: int
    finger: int = 0
    start: list[float] | None = None
    end: list[float] | None = None
    min_stability: float = 0.0
    min_fraction: float = 0.8


def _tilt_vary(choice: SweepChoice, data: dict[str, Any], rotation: np.ndarray) -> list[dict[str, Any]]:
    """Return the poses of a tilt sweep: turned about the world direction of the tumble's axis."""
    w = np.asarray(data.get("motion", {}).get("angular", [0.0, 0.0, 0.0]), float)
    if np.linalg.norm(w) < 1e-12:
        raise ValueError("the tilt sweep tumbles about the floor edge: choose a tumble in the Motion tab")
    axis_world = rotation @ (w / np.linalg.norm(w))
    lo, hi, n = choice.lo, choice.hi, choice.samples
    turned = [turned_about(axis_world, lo + (hi - lo) * k / (n - 1), rotation) for k in range(n)]
    # the angle first: the plot's x axis is the first varied number
    return [
        {"key": "pose.rotation.angle_deg", "values": [ang for _, ang in turned]},
        {"key": "pose.rotation.axis", "values": [ax for ax, _ in turned]},
    ]


def build_vary(choice: SweepChoice, data: dict[str, Any], rotation: np.ndarray) -> list[dict[str, Any]]:
    """Return the ``vary`` entries of a sweep from the current scenario ``data`` (as read), posed by ``rotation``."""
    kind = choice.kind
    if kind == "tilt":
        return _tilt_vary(choice, data, rotation)
    if kind == "path":
        if choice.start is None or choice.end is None:
            raise ValueError("mark the finger path's start and end first (drag the finger there, press Mark)")
        return [{"key": f"fingers[{choice.finger}].point", "from": choice.start, "to": choice.end}]
    if kind in ("mu", "f_max"):
        n = len(data.get("fingers", []))
        return [{"key": f"fingers[{i}].{kind}", "from": choice.lo, "to": choice.hi} for i in range(n)]
    if kind == "gravity":
        return [{"key": "gravity", "from": choice.lo, "to": choice.hi}]
    raise ValueError(f"unknown kind of sweep {kind!r}")


def sweep_file(choice: SweepChoice, read: dict[str, Any], name: str) -> dict[str, Any]:
    """Return the ``graspless-sweep/1`` dict of ``choice`` from the scenario as read.  Raises ``ValueError``."""
    if not 2 <= choice.samples <= MAX_TAB_SAMPLES:
        raise ValueError(f"Samples: from 2 to {MAX_TAB_SAMPLES} in the planner, got {choice.samples}")
    rot = read["pose"]["rotation"]
    R0 = rotation_matrix(np.asarray(rot["axis"], float), float(rot["angle_deg"]))
    return {
        "format": "graspless-sweep/1",
        "name": f"{name or 'scenario'}: {KINDS[choice.kind]}",
        "scenario": read,
        "samples": choice.samples,
        "vary": build_vary(choice, read, R0),
        "schedule": {"min_stability": choice.min_stability, "min_fraction": choice.min_fraction},
    }


def with_schedule(solved: Solved, c: Choice | None) -> Solved:
    """Return ``solved`` with its plan's best replaced by the scheduled combination ``c`` (None: a gap)."""
    plan = solved.plan
    if c is None:
        plan = dataclasses.replace(plan, status=PlanStatus.NO_STABLE_MODE, best_index=None, equivalent=())
    else:
        idx = next(i for i, x in enumerate(plan.combinations) if x.modes == c.modes)
        best = Choice(c.modes, c.f_com, c.stability)
        plan = dataclasses.replace(plan, status=PlanStatus.STABLE, best=best, best_index=idx, equivalent=())
    _ = plan.nominal  # computed here, not while drawing
    return dataclasses.replace(solved, plan=plan)


class SweepHost(BrowserHost, HasView, Protocol):
    """What the Sweep tab uses of its browser's session."""


class SweepTab:
    """The widgets and the runs of one browser's Sweep tab (its handles are created in ``container``)."""

    def __init__(self, host: SweepHost, container: viser.GuiTabHandle) -> None:
        self.host = host
        self.client = host.client
        self._pool: ThreadPoolExecutor | None = None
        self._cancel = threading.Event()
        self._running = False
        self._lock = threading.Lock()
        self.result: SweepResult | None = None
        self._drawn: dict[int, Solved] = {}
        self._last_progress = 0.0
        self.start: list[float] | None = None
        self.end: list[float] | None = None
        with container:
            self._add_handles(self.client.gui)
        self.kind.on_update(self._guard(self._kind_changed))
        self.mark_start.on_click(self._guard(lambda: self._mark("start")))
        self.mark_end.on_click(self._guard(lambda: self._mark("end")))
        self.run.on_click(self._guard(self._start))
        self.cancel.on_click(self._guard(self._cancel.set))
        self.slider.on_update(self._guard(self._scrub))
        self.export.on_click(self._guard(self._export))

    def _add_handles(self, gui: viser.GuiApi) -> None:
        self.kind = gui.add_dropdown("Varies", list(KINDS.values()), initial_value=KINDS["tilt"])
        self.range = gui.add_vector2(
            "From, to",
            (0.0, 30.0),
            step=0.5,
            hint="tilt: degrees from the current pose; \N{GREEK SMALL LETTER MU}, f_max, g: the values",
        )
        self.finger = gui.add_number("Finger", 0, step=1, visible=False)
        self.mark_start = gui.add_button("Mark start (finger's point)", visible=False)
        self.mark_end = gui.add_button("Mark end (finger's point)", visible=False)
        self.samples = gui.add_number("Samples", 21, step=1)
        self.thresholds = gui.add_vector2(
            "min z, min fraction",
            (0.0, 0.8),
            step=0.05,
            hint="a scheduled combination reaches max(min z, fraction \N{MULTIPLICATION SIGN} best z)",
        )
        self.run = gui.add_button("Run sweep", icon=viser.Icon.PLAYER_PLAY)
        self.cancel = gui.add_button("Cancel", icon=viser.Icon.PLAYER_STOP, color="red", disabled=True)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.status = gui.add_html(
            '<div data-testid="sweep-status" data-state="idle">choose what varies and press Run</div>'
        )
        self.plot = gui.add_plotly(go.Figure(), aspect=1.1, visible=False)
        self.slider = gui.add_slider("Sample", min=0, max=1, step=1, initial_value=0, visible=False)
        self.sample_info = gui.add_html("", visible=False)
        self.export = gui.add_button("Export schedule", icon=viser.Icon.DOWNLOAD, disabled=True)
        keep_typed(self.range, self.finger, self.samples, self.thresholds)

    def _guard(self, action: Callable[[], Any]) -> Callable[[Any], None]:
        return tab_action(self.host, "Sweep", action)

    def _kind_changed(self) -> None:
        kind = LABEL_TO_KIND.get(self.kind.value, "tilt")
        for h in (self.finger, self.mark_start, self.mark_end):
            h.visible = kind == "path"
        self.range.visible = kind != "path"
        good = self.host.state.good
        if good is not None and kind in ("mu", "f_max", "gravity"):
            f = good.scenario.fingers
            now = {"mu": f[0].mu if f else 0.5, "f_max": f[0].f_max if f else 10.0, "gravity": good.scenario.gravity}
            put(self.range, (float(now[kind]), float(now[kind]) * 2.0 if now[kind] else 1.0))

    def _mark(self, which: str) -> None:
        good = self.host.state.good
        i = int(SWEEP_FINGER.check(self.finger.value))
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

    def _sweep_dict(self) -> tuple[dict[str, Any], Path | None]:
        _, _, base, _, _, _ = self.host.state.snapshot()
        good = self.host.state.good
        if good is None:
            raise ValueError("no valid scenario to sweep yet")
        kind = LABEL_TO_KIND.get(self.kind.value, "tilt")
        lo, hi = RANGES[kind].check_all(self.range.value, 2)
        zmin, frac = THRESHOLDS.check_all(self.thresholds.value, 2)
        choice = SweepChoice(
            kind,
            lo,
            hi,
            int(SAMPLES.check(self.samples.value)),
            int(SWEEP_FINGER.check(self.finger.value)),
            self.start,
            self.end,
            zmin,
            frac,
        )
        return sweep_file(choice, good.scenario.to_dict(), good.scenario.name), base

    def _start(self) -> None:
        with self._lock:
            if self._running:
                raise ValueError("a sweep is running: wait for it or press Cancel")
            d, base = self._sweep_dict()
            sw = read_sweep(d, base_dir=base)  # SweepError names the key
            self._running = True
        self._cancel.clear()
        self.run.disabled = True
        self.cancel.disabled = False
        put(self.progress, 0.0)
        self.progress.visible = True
        self._say("running", f"solving {sw.samples} samples…")
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-sweep")
        self._pool.submit(self._solve, sw)

    def _progress(self, done: int, total: int) -> None:
        now = time.monotonic()
        if now - self._last_progress >= PROGRESS_PERIOD or done == total:
            self._last_progress = now
            put(self.progress, 100.0 * done / total)
            self._say("running", f"solved {done} of {total} samples")

    def _solve(self, sw: Sweep) -> None:
        try:
            result = sweep(
                sw, progress=self._progress, chunk=4, cancelled=lambda: self._cancel.is_set() or self.host.closed
            )
        except SweepCancelled as exc:
            self._finish(None, f"cancelled: {exc}", "cancelled")
            return
        except Exception as exc:
            if not isinstance(exc, (ValueError, GrasplessError)):
                log.exception("sweep failed")
            self._finish(None, f"failed: {exc}", "failed")
            return
        self._finish(result, "", "done")

    def _finish(self, result: SweepResult | None, text: str, state: str) -> None:
        try:
            if self.host.closed:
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

    def _show(self, result: SweepResult) -> None:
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
        self.slider.max = len(result.samples) - 1
        put(self.slider, 0)
        self.slider.visible = True
        self.sample_info.visible = True
        self.export.disabled = False
        self._say(
            "done",
            f"{result.status}: {result.switches} switches (following the per-sample best: "
            f"{result.best_switches}); drag the Sample slider to scrub the scene",
        )

    # ---- scrubbing and export

    def _sample_solved(self, r: SweepResult, k: int) -> Solved:
        """Return sample k's scenario solved, with its plan's best replaced by the scheduled combination."""
        if k not in self._drawn:
            sw = r.sweep
            if len(self._drawn) > 64:
                self._drawn.clear()
            self._drawn[k] = with_schedule(solve_data(sw.scenario_data(k), sw.base_dir), r.scheduled[k])
        return self._drawn[k]

    def _scrub(self) -> None:
        r = self.result
        if r is None:
            return
        k = max(0, min(int(self.slider.value), len(r.samples) - 1))
        solved = self._sample_solved(r, k)
        c = r.scheduled[k]
        values = ", ".join(f"{key} = {_fmt(v)}" for key, v in r.sweep.values(k).items())
        sched = (
            "gap (no eligible combination)" if c is None else f"{sweep_plot.mode_label(c.modes)}, z = {c.stability:.4g}"
        )
        view = self.host.view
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


def attach(host: SweepHost, tabs: viser.GuiTabGroupHandle) -> SweepTab:
    """Add the Sweep tab to a browser's panel, as a tab of its tab group."""
    return SweepTab(host, tabs.add_tab("Sweep"))


__all__ = [
    "KINDS",
    "MAX_TAB_SAMPLES",
    "SweepChoice",
    "SweepHost",
    "SweepTab",
    "attach",
    "build_vary",
    "sweep_file",
    "with_schedule",
]
