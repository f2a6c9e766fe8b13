"""The Sweep tab's results: the plot with its marker, the Sample slider, playback, a sample on screen, the exports.

``SweepViewer`` holds one solved sweep and the scenario it belongs to.  A
sample is shown through the session's ``Screen.show_other`` (scene, Plan box
captioned "Sweep sample k of N (...)", analysis of the sample), marked on the
plot by a dotted vertical line; ``show_plan`` (the "Show the plan" button,
which the page presses when another tab is chosen), a press on a fingertip
(``press``) or a newly drawn plan put the plan being edited back.  Play /
Pause go through ``app.web.sweep_player``; "Export schedule" downloads the
``graspless-schedule/1`` file, "Export recording" a ``.viser`` file of the
samples in order.  A plan of another scenario drawn (``on_plan``) forgets the sweep.
"""

from __future__ import annotations

import html
import logging
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Protocol

import plotly.graph_objects as go
import viser

from app.state.analysis_state import CheapAnalysis
from app.state.solving import Solved, solve_data
from app.web.guards import tab_action
from app.web.hosts import BrowserHost, HasView
from app.web.in_flight import put
from app.web.screen import Screen
from app.web.sweep_choice import SweepChoice, sample_words, with_schedule, x_values
from app.web.sweep_player import SweepPlayer, record
from solver import GrasplessError, SweepResult
from solver.studies import sweep_plot

log = logging.getLogger(__name__)

#: The button that puts the plan back (the page clicks it when another tab is chosen).
SHOW_PLAN = "Show the plan"
#: Samples kept solved for scrubbing.
KEPT_SAMPLES = 64


class SweepHost(BrowserHost, HasView, Protocol):
    """What the Sweep tab uses of its browser's session: also its screen (to show a sample, and the plan)."""

    @property
    def screen(self) -> Screen:
        """What the browser sees of a solve."""
        ...


class SweepViewer:
    """One browser's sweep results on screen (see the module's docstring); handles created in the current container.

    ``host``: the tab's ``SweepHost``; ``say(state, text)`` writes the tab's status line;
    ``submit(job)`` runs a job on the tab's own thread; ``busy()``: a sweep is running.
    """

    def __init__(
        self,
        host: SweepHost,
        gui: viser.GuiApi,
        say: Callable[[str, str], None],
        submit: Callable[[Callable[[], None]], None],
        busy: Callable[[], bool],
    ) -> None:
        self.host, self.client, self._say, self._submit, self._busy = host, host.client, say, submit, busy
        self._shows = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-sweep-show")
        #: orders the drawing of samples and of the plan (re-entrant: a recording draws samples under it)
        self.lock = threading.RLock()
        self.result: SweepResult | None = None
        self.choice: SweepChoice | None = None
        #: the scenario (as edited) the result belongs to
        self.belongs_to: dict[str, Any] | None = None
        self._drawn: dict[int, tuple[Solved, CheapAnalysis | None]] = {}
        self._figure: Any = None
        #: the sample on screen (None: the plan being edited is)
        self.shown: int | None = None
        self.plot = gui.add_plotly(go.Figure(), aspect=1.1, visible=False)
        self.slider = gui.add_slider("Sample", min=0, max=1, step=1, initial_value=0, visible=False)
        self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, visible=False)
        self.pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, visible=False)
        self.back = gui.add_button(SHOW_PLAN, icon=viser.Icon.ARROW_BACK, visible=False)
        self.sample_info = gui.add_html("", visible=False)
        self.export = gui.add_button("Export schedule", icon=viser.Icon.DOWNLOAD, disabled=True)
        self.export_recording = gui.add_button(
            "Export recording",
            icon=viser.Icon.MOVIE,
            disabled=True,
            hint="downloads sweep.viser: the samples in order, for viser's static viewer",
        )
        self.player = SweepPlayer(
            lambda k: self.show(k, playing=True),
            lambda: int(self.slider.value),
            lambda: 0 if self.result is None else len(self.result.samples),
            lambda: self.host.closed,
            self._played,
        )

        def guard(action: Callable[[], Any]) -> Callable[[Any], None]:
            return tab_action(self.host, "Sweep", action)

        self.slider.on_update(guard(self._scrub))
        self.play.on_click(guard(self._play))
        self.pause.on_click(guard(self.player.stop))
        self.back.on_click(guard(self.show_plan))
        self.export.on_click(guard(self._export))
        self.export_recording.on_click(guard(self._export_recording))

    # ---- the results

    def set_result(self, result: SweepResult, choice: SweepChoice, belongs_to: dict[str, Any] | None) -> None:
        """Show a solved sweep's plot and slider, enable its exports (inside the caller's atomic update)."""
        with self.lock:
            self.result, self.choice, self.belongs_to = result, choice, belongs_to
            self._drawn = {}
            fig = sweep_plot.figure(result, x_values(choice))
            fig.update_layout(
                legend={"orientation": "h", "y": -0.25},
                title={"font": {"size": 12}},
                margin={"l": 40, "r": 10, "t": 40, "b": 40},
            )  # the panel is narrow
            self._figure = fig
            self.plot.figure = fig
            self.plot.visible = True
            self.slider.max = len(result.samples) - 1
            put(self.slider, 0)
            for h in (self.slider, self.sample_info, self.play):
                h.visible = True
            self.export.disabled = self.export_recording.disabled = False

    def on_plan(self, solved: Solved) -> None:
        """Take a plan drawn as the scenario being edited: it is on screen now; a sweep of another scenario goes."""
        self.player.stop()
        with self.lock:
            self._plan_back()
            if self.result is not None and solved.data != self.belongs_to:
                self._forget()
                self._say("idle", "the scenario changed: its sweep is cleared (press Run to sweep this one)")

    def _forget(self) -> None:
        """Forget the result: plot, slider, playback and exports go (the caller holds the lock)."""
        self.result, self.choice, self.belongs_to, self._figure = None, None, None, None
        self._drawn = {}
        with self.client.atomic():
            self.plot.figure = go.Figure()
            for h in (self.plot, self.slider, self.sample_info, self.play, self.pause, self.back):
                h.visible = False
            self.export.disabled = self.export_recording.disabled = True

    # ---- a sample on screen, and the plan back

    def _sample(self, r: SweepResult, k: int) -> tuple[Solved, CheapAnalysis | None]:
        """Return sample k solved, its plan's best replaced by the scheduled combination, and its analysis."""
        if k not in self._drawn:
            sw = r.sweep
            if len(self._drawn) > KEPT_SAMPLES:
                self._drawn.clear()
            solved = with_schedule(solve_data(sw.scenario_data(k), sw.base_dir), r.scheduled[k])
            self._drawn[k] = (solved, self.host.screen.analysis.cheap_of(solved) if solved.plan.stable else None)
        return self._drawn[k]

    def _scrub(self) -> None:
        self.player.stop()
        self.show(int(self.slider.value))

    def show(self, k: int, playing: bool = False) -> bool:
        """Show sample ``k`` (clamped): scene, Plan box and analysis, its line, the plot's marker; False if none."""
        with self.lock:
            r, choice = self.result, self.choice
            if r is None or choice is None or self.host.closed or (playing and self.player.paused.is_set()):
                return False
            n = len(r.samples)
            k = max(0, min(int(k), n - 1))
            solved, cheap = self._sample(r, k)
            words = sample_words(choice, r, k)
            caption = f"Sweep sample {k + 1} of {n} ({words}): not the plan being edited"
            self.host.screen.show_other(solved, caption, cheap)
            self.shown = k
            c = r.scheduled[k]
            sched = "gap (no eligible combination)" if c is None else f"{sweep_plot.mode_label(c.modes)}, z = "
            sched += "" if c is None else f"{c.stability:.4g}"
            with self.client.atomic():
                self.sample_info.content = (
                    f'<div data-testid="sweep-sample" data-k="{k}" style="font-size:0.82em">sample {k + 1} of {n} '
                    f"(t = {r.sweep.t(k):.3g}): {html.escape(words)}<br>scheduled: {html.escape(sched)}</div>"
                )
                if int(self.slider.value) != k:
                    put(self.slider, k)
                self.back.visible = True
                self.plot.figure = _marked(self._figure, x_values(choice)[0][k])
            self.client.flush()
            return True

    def show_plan(self) -> None:
        """Put the plan being edited back on screen (the Plan box, the analysis, the scene), if a sample is shown."""
        self.player.stop()
        with self.lock:
            self._plan_back()

    def _plan_back(self) -> None:
        """``show_plan`` without stopping the playback (the caller holds the lock)."""
        if self.shown is None or self.host.closed:
            return
        self.host.screen.show_plan()
        self._unmark()
        self.shown = None  # last: a waiter on it sees the plan fully back

    def _unmark(self) -> None:
        """Write the panel once the plan is back: no marker, no "Show the plan" (the caller holds the lock)."""
        with self.client.atomic():
            self.back.visible = False
            if self.result is not None and self._figure is not None:
                self.plot.figure = self._figure
                self.sample_info.content = (
                    '<div data-testid="sweep-sample" data-k="" style="font-size:0.82em">the plan being edited is '
                    "shown: move the Sample slider or press Play for the sweep's samples</div>"
                )

    def press(self) -> bool:
        """Take a press on a fingertip (event loop): with a sample shown, the plan comes back; True then."""
        if self.shown is None:
            return False
        self.player.paused.set()
        self._shows.submit(self.show_plan)
        return True

    # ---- playback and exports

    def _play(self) -> None:
        if self.result is None:
            raise ValueError("run a sweep first")
        with self.client.atomic():
            self.play.visible, self.pause.visible = False, True
        self.player.play()

    def _played(self) -> None:
        if not self.host.closed:
            with self.client.atomic():
                self.play.visible, self.pause.visible = self.result is not None, False

    def _export(self) -> None:
        if self.result is None:
            raise ValueError("run a sweep first")
        self.client.send_file_download(
            "sweep.schedule.json", (self.result.to_json() + "\n").encode(), save_immediately=True
        )

    def _export_recording(self) -> None:
        if self.result is None:
            raise ValueError("run a sweep first")
        if self._busy():
            raise ValueError("a sweep is running: wait for it or press Cancel")
        self.player.stop()
        self._say("running", "recording the samples…")
        self._submit(self._record)

    def _record(self) -> None:
        try:
            with self.lock:
                r, was = self.result, self.shown
                if r is None:
                    return
                data = record(self.client, self.show, len(r.samples), self.host.screen.renew)
                if was is None:
                    self._plan_back()
                else:
                    self.show(was)
            self.client.send_file_download("sweep.viser", data, save_immediately=True)
            self._say("done", f"recording: {len(r.samples)} samples, {len(data) / 1024:.0f} KB (sweep.viser)")
        except Exception as exc:
            if not isinstance(exc, (ValueError, GrasplessError)):
                log.exception("recording the sweep failed")
            self._say("failed", f"recording failed: {exc}")

    def close(self) -> None:
        """Stop the playback and the thread that puts the plan back."""
        self.player.paused.set()
        self._shows.shutdown(wait=False, cancel_futures=True)


def _marked(fig: Any, x: float) -> Any:
    """Return a copy of the sweep's figure with a marker (a dotted vertical line) at the sample shown, ``x``."""
    out = go.Figure(fig)
    out.add_vline(x=x, line={"color": "crimson", "width": 1.5, "dash": "dot"}, name="sample shown")
    return out


__all__ = ["KEPT_SAMPLES", "SHOW_PLAN", "SweepViewer"]
