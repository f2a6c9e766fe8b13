"""The planner's "Sweep" tab: a sweep along a motion from the current scenario, its plot, a slider and playback.

What varies (``app.web.sweep_choice``): the tilt (a tumble about the current
floor edge, typed relative to the current pose), a finger's path (from a
marked start point to a marked end point: drag the finger there and press
"Mark"), the fingers' mu, f_max, or gravity; over a range, with a number of
samples.  The kind offered first fits the scenario's motion.  "Run" solves on
this tab's own thread (never on the event loop, never on the solver threads
the other browsers share), shows a progress bar and can be cancelled; then
the plot (``solver.studies.sweep_plot``, x in the words and frame typed, a
marker at the sample shown) and a slider that scrubs the scene through the
samples, fingers coloured by the *scheduled* modes.  While a sample is shown
the Plan box and the analysis show that sample, captioned; leaving the tab,
"Show the plan" or pressing a fingertip puts the plan being edited back.
Play / Pause steps through the samples (``app.web.sweep_player``); "Export
schedule" downloads the ``graspless-schedule/1`` file, "Export recording" a
``.viser`` file of the samples for viser's static viewer.  A sweep belongs to
its scenario: any change of the scenario clears it.

The app builds no matrix here: every number comes from ``solver.sweep``'s
frozen result; drawing goes through the session's ``Screen``.
"""

from __future__ import annotations

import html
import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import viser

from app.state.solving import Solved
from app.web.fields import SWEEP_FINGER, Field, keep_typed
from app.web.guards import tab_action
from app.web.in_flight import put
from app.web.sweep_choice import (
    KINDS,
    LABEL_TO_KIND,
    MAX_TAB_SAMPLES,
    RANGES,
    SweepChoice,
    build_vary,
    default_kind,
    has_tumble,
    sweep_file,
    with_schedule,
)
from app.web.sweep_viewer import SHOW_PLAN, SweepHost, SweepViewer
from solver import GrasplessError, SweepResult
from solver.studies.sweep import Sweep, SweepCancelled, read_sweep, sweep

log = logging.getLogger(__name__)

#: Least time between two progress bar updates [s].
PROGRESS_PERIOD = 0.1
#: The tab's typed numbers, checked in words (``app.web.fields``).
SAMPLES = Field("Samples", lo=2, hi=MAX_TAB_SAMPLES, whole=True)
THRESHOLDS = Field("min z, min fraction", lo=0.0)

# When the Sweep tab stops being the selected one, the page presses "Show the plan" (viser tells the
# server nothing of a tab change).  Run by an image's onerror: innerHTML runs no <script>.
_LEAVE_JS = (
    "if (!window.__grasplessSweepLeave) { window.__grasplessSweepLeave = true;"
    " new MutationObserver(function (ms) { ms.forEach(function (m) { var t = m.target;"
    " if (t.getAttribute('role') === 'tab' && t.textContent.trim() === 'Sweep'"
    " && t.getAttribute('aria-selected') === 'false') {"
    " var b = Array.from(document.querySelectorAll('button')).find(function (x) {"
    f" return x.textContent.trim() === '{SHOW_PLAN}'; }}); if (b) b.click(); }} }}); }})"
    ".observe(document.body, {subtree: true, attributes: true, attributeFilter: ['aria-selected']}); }"
)


class SweepTab:
    """The widgets and the runs of one browser's Sweep tab (its handles are created in ``container``)."""

    def __init__(self, host: SweepHost, container: viser.GuiTabHandle) -> None:
        self.host = host
        self.client = host.client
        self._pool: ThreadPoolExecutor | None = None
        self._cancel = threading.Event()
        self._running = False
        self._lock = threading.Lock()
        #: the scenario (as edited) the running sweep belongs to, and the last one seen
        self._run_for: dict[str, Any] | None = None
        self._seen: dict[str, Any] | None = None
        self._user_kind = False
        self._last_progress = 0.0
        self.start: list[float] | None = None
        self.end: list[float] | None = None
        with container:
            self._add_handles(self.client.gui)
            self.viewer = SweepViewer(host, self.client.gui, self._say, self._submit, lambda: self._running)
            self.client.gui.add_html(
                f'<img alt="" src="data:,x" style="display:none" onerror="{html.escape(_LEAVE_JS, quote=True)}">'
            )
        v = self.viewer  # its handles, by the names the tests and the page know
        self.plot, self.slider, self.sample_info, self.back = v.plot, v.slider, v.sample_info, v.back
        self.play, self.pause, self.export, self.export_recording = v.play, v.pause, v.export, v.export_recording
        self._wire()

    @property
    def result(self) -> SweepResult | None:
        """The sweep shown (None before a run, and once the scenario changed)."""
        return self.viewer.result

    def _add_handles(self, gui: viser.GuiApi) -> None:
        self.kind = gui.add_dropdown("Varies", list(KINDS.values()), initial_value=KINDS["tilt"])
        self.range = gui.add_vector2(
            "From, to",
            (0.0, 30.0),
            step=0.5,
            hint="tilt: degrees relative to the current pose (0 is the pose as it stands); "
            "\N{GREEK SMALL LETTER MU}, f_max, g: the values",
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
        keep_typed(self.range, self.finger, self.samples, self.thresholds)

    def _wire(self) -> None:
        self.kind.on_update(self._guard(self._kind_chosen))
        self.mark_start.on_click(self._guard(lambda: self._mark("start")))
        self.mark_end.on_click(self._guard(lambda: self._mark("end")))
        self.run.on_click(self._guard(self._start))
        self.cancel.on_click(self._guard(self._cancel.set))

    def _guard(self, action: Callable[[], Any]) -> Callable[[Any], None]:
        return tab_action(self.host, "Sweep", action)

    def _kind_chosen(self) -> None:
        self._user_kind = True
        self._kind_changed()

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
        elif kind == "tilt":
            put(self.range, (0.0, 30.0))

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

    # ---- the scenario changes

    def on_plan(self, solved: Solved) -> None:
        """After each plan drawn as the scenario being edited: the plan is on screen; a changed scenario's sweep goes.

        Also offers the kind of sweep that fits a new scenario's motion.
        """
        self.viewer.on_plan(solved)
        if solved.data != self._seen:
            self._seen = solved.data
            self._offer_kind(solved)

    def _offer_kind(self, solved: Solved) -> None:
        kind = LABEL_TO_KIND.get(self.kind.value, "tilt")
        motion = {"motion": {"angular": [float(w) for w in solved.scenario.angular]}}  # cheap: at every draw
        tumble = has_tumble(motion)
        if (kind == "tilt" and not tumble) or (not self._user_kind and kind != "tilt" and tumble):
            want = default_kind(motion)
            if want != kind:
                put(self.kind, KINDS[want])
                self._kind_changed()

    # ---- running

    def _choice(self) -> SweepChoice:
        kind = LABEL_TO_KIND.get(self.kind.value, "tilt")
        lo, hi = RANGES[kind].check_all(self.range.value, 2)
        zmin, frac = THRESHOLDS.check_all(self.thresholds.value, 2)
        return SweepChoice(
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

    def _start(self) -> None:
        with self._lock:
            if self._running:
                raise ValueError("a sweep is running: wait for it or press Cancel")
            _, _, base, _, _, _ = self.host.state.snapshot()
            good = self.host.state.good
            if good is None:
                raise ValueError("no valid scenario to sweep yet")
            choice = self._choice()
            d = sweep_file(choice, good.scenario.to_dict(), good.scenario.name)
            sw = read_sweep(d, base_dir=base)  # SweepError names the key
            self._running = True
            self._run_for = good.data
        self.viewer.player.stop()
        self._cancel.clear()
        self.run.disabled = True
        self.cancel.disabled = False
        put(self.progress, 0.0)
        self.progress.visible = True
        self._say("running", f"solving {sw.samples} samples…")
        self._submit(self._solve, sw, choice)

    def press(self) -> bool:
        """Take a press on a fingertip (event loop): with a sample shown, the plan comes back; True then."""
        return self.viewer.press()

    def _submit(self, job: Callable[..., None], *args: Any) -> None:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-sweep")
        self._pool.submit(job, *args)

    def _progress(self, done: int, total: int) -> None:
        now = time.monotonic()
        if now - self._last_progress >= PROGRESS_PERIOD or done == total:
            self._last_progress = now
            put(self.progress, 100.0 * done / total)
            self._say("running", f"solved {done} of {total} samples")

    def _solve(self, sw: Sweep, choice: SweepChoice) -> None:
        try:
            result = sweep(
                sw, progress=self._progress, chunk=4, cancelled=lambda: self._cancel.is_set() or self.host.closed
            )
        except SweepCancelled as exc:
            self._finish(None, choice, f"cancelled: {exc}", "cancelled")
            return
        except Exception as exc:
            if not isinstance(exc, (ValueError, GrasplessError)):
                log.exception("sweep failed")
            self._finish(None, choice, f"failed: {exc}", "failed")
            return
        self._finish(result, choice, "", "done")

    def _finish(self, result: SweepResult | None, choice: SweepChoice, text: str, state: str) -> None:
        try:
            if self.host.closed:
                return
            good = self.host.state.good
            if result is not None and (good is None or good.data != self._run_for):
                result, text, state = None, "discarded: the scenario changed during the sweep", "cancelled"
            with self.client.atomic():
                self.progress.visible = False
                self.run.disabled = False
                self.cancel.disabled = True
                if result is None:
                    self._say(state, text)
                    return
                self.viewer.set_result(result, choice, self._run_for)
                self._say(
                    "done",
                    f"{result.status}: {result.switches} switches (following the per-sample best: "
                    f"{result.best_switches}); drag the Sample slider or press Play to go through the samples",
                )
            self.client.flush()
            self.viewer.show(0)
        except Exception:
            log.exception("showing the sweep failed")
        finally:
            with self._lock:
                self._running = False

    def close(self) -> None:
        """Stop: a running sweep gives up at its next check, the playback stops, the threads end."""
        self._cancel.set()
        self.viewer.close()
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)


def _fmt(v: Any) -> str:
    if isinstance(v, list):
        return "(" + ", ".join(f"{float(x):.3g}" for x in v) + ")"
    return f"{float(v):.4g}"


def attach(host: SweepHost, tabs: viser.GuiTabGroupHandle, listeners: list[Callable[[Solved], None]]) -> SweepTab:
    """Add the Sweep tab to a browser's panel; ``listeners``: the screen's (told of each plan drawn)."""
    tab = SweepTab(host, tabs.add_tab("Sweep"))
    listeners.append(tab.on_plan)
    return tab


__all__ = [
    "KINDS",
    "MAX_TAB_SAMPLES",
    "SHOW_PLAN",
    "SweepChoice",
    "SweepHost",
    "SweepTab",
    "attach",
    "build_vary",
    "sweep_file",
    "with_schedule",
]
