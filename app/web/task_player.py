"""The Task tab's playback: a planned manipulation in the 3D view, sample by sample.

A timeline (``solver.task.plot.timeline``: z along the samples, each step
shaded and named, mode switches crossed), a "Sample" slider over every sample
in order, buttons "Previous step", "Play", "Pause", "Next step", and the
sample's details (step, primitive, each finger's scheduled mode and command,
a mode switch, a regrasp's lifted finger).  While the manipulation is shown
the planner's own object (``/object``) is hidden; "Show the manipulation"
off, or an edit of the scenario on screen (``on_plan``), brings it back.
Play runs on a thread of its own, one sample every ``PLAY_PERIOD`` seconds,
until the end or "Pause".
"""

from __future__ import annotations

import html
import logging
import threading
from collections.abc import Callable
from typing import Any, Protocol

import plotly.graph_objects as go
import viser

import solver
from app.web.guards import tab_action
from app.web.hosts import BrowserHost, HasView
from app.web.in_flight import put
from app.web.task_scene import Frame, TaskScene, finger_text
from solver.task import plot

log = logging.getLogger(__name__)

#: Seconds between two samples while playing.
PLAY_PERIOD = 0.25
BUTTONS = ("Previous step", "Play", "Pause", "Next step")


def frames_of(m: solver.Manipulation) -> list[Frame]:
    """Return every sample of a manipulation in order, with its step and whether a mode switches there."""
    out: list[Frame] = []
    prev = None
    for n, st in enumerate(m.steps):
        for j, s in enumerate(st.samples):
            out.append(
                Frame(n, st.kind, j, len(st.samples), s, dict(st.detail), prev is not None and plot.switched(prev, s))
            )
            prev = s
    return out


def frame_html(frames: list[Frame], k: int, steps: int) -> str:
    """Return the details of sample ``k``."""
    f = frames[k]
    s = f.sample
    fingers = ", ".join(finger_text(s, i) for i in range(len(s.fingers)))
    extra = ""
    if f.kind == "regrasp":
        extra = f"; F{f.detail['finger']} lifted from face {f.detail['from_face']} to face {f.detail['to_face']}"
    if f.switched:
        extra += "; a mode switch here"
    text = (
        f"sample {k + 1} of {len(frames)}, step {f.step + 1} of {steps}: {f.kind} ({f.index + 1} of {f.count}); "
        f"z = {s.stability:.4g}; {fingers}{extra}"
    )
    return (
        f'<div data-testid="task-sample" data-k="{k}" data-step="{f.step}" style="font-size:0.82em">'
        f"{html.escape(text)}</div>"
    )


class PlayerHost(BrowserHost, HasView, Protocol):
    """What the playback uses of its browser's session."""


class Player:
    """The playback handles (created in the caller's container) and the played sample."""

    def __init__(self, host: PlayerHost, scene: TaskScene, gui: viser.GuiApi) -> None:
        self.host = host
        self.client = host.client
        self.scene = scene
        self.manipulation: solver.Manipulation | None = None
        self.frames: list[Frame] = []
        #: the scenario on screen when the manipulation was shown: an edit of it brings the planner back
        self._over: dict[str, Any] | None = None
        self.index = 0
        self._pause = threading.Event()
        self._pause.set()
        self._thread: threading.Thread | None = None
        self._draw_lock = threading.Lock()
        self.timeline = gui.add_plotly(go.Figure(), aspect=1.6, visible=False)
        self.show = gui.add_checkbox("Show the manipulation", initial_value=False, visible=False)
        self.slider = gui.add_slider("Sample", min=0, max=1, step=1, initial_value=0, visible=False)
        self.buttons = gui.add_button_group("Playback", BUTTONS, visible=False)
        self.info = gui.add_html("", visible=False)
        self.slider.on_update(self._guard(lambda: self.go_to(int(self.slider.value))))
        self.buttons.on_click(self._guard(lambda: self._button(str(self.buttons.value))))
        self.show.on_update(self._guard(self._toggle))

    def _guard(self, action: Callable[[], Any]) -> Callable[[Any], None]:
        return tab_action(self.host, "Task", action)

    @property
    def playing(self) -> bool:
        """Whether "Play" is on."""
        return not self._pause.is_set()

    def load(self, m: solver.Manipulation) -> None:
        """Show a planned manipulation: its timeline, the slider, its first sample in the scene."""
        self.stop()
        fig = plot.timeline(m)
        good = self.host.state.good
        self._over = None if good is None else good.data
        with self.client.atomic():
            self.manipulation, self.frames, self.index = m, frames_of(m), 0
            self.timeline.figure = fig
            self.slider.max = max(len(self.frames) - 1, 1)
            put(self.slider, 0)
            put(self.show, True)
            for h in (self.timeline, self.show, self.slider, self.buttons, self.info):
                h.visible = True
        self.go_to(0)

    def go_to(self, k: int) -> None:
        """Show sample ``k`` (clamped) in the scene and its details."""
        m = self.manipulation
        if m is None or not self.frames:
            return
        k = max(0, min(int(k), len(self.frames) - 1))
        with self._draw_lock, self.host.view.lock, self.client.atomic():
            self.index = k
            self.info.content = frame_html(self.frames, k, len(m.steps))
            if self.slider.value != k:
                put(self.slider, k)
            if self.show.value:
                self._hide_planner(True)
                self.scene.play(m.task.body, self.frames[k])
        self.client.flush()

    def _hide_planner(self, hidden: bool) -> None:
        """Hide (or show again) the planner's own object (the caller holds the view's lock, then the atomic)."""
        node = self.host.view.retained.handle("/object")
        if node is not None:
            node.visible = not hidden

    def _toggle(self) -> None:
        if self.show.value:
            self.go_to(self.index)
            return
        self.stop()
        with self.host.view.lock, self.client.atomic():
            self.scene.stop_playing()
            self._hide_planner(False)

    def on_plan(self, solved: Any) -> None:
        """After each plan the planner draws: an edited scenario ends the playback (the planner's object is back)."""
        if self.manipulation is None or not self.show.value or solved.data == self._over:
            return
        self.stop()
        put(self.show, False)
        with self.host.view.lock, self.client.atomic():
            self.scene.stop_playing()
            self._hide_planner(False)

    def _button(self, which: str) -> None:
        if which == "Play":
            self.play()
        elif which == "Pause":
            self.stop()
        elif self.frames:
            step = self.frames[self.index].step + (1 if which == "Next step" else -1)
            here = self.frames[self.index]
            if which == "Previous step" and here.index > 0:
                step = here.step  # back to the start of this step first
            starts = [k for k, f in enumerate(self.frames) if f.index == 0]
            self.go_to(starts[max(0, min(step, len(starts) - 1))])

    def play(self) -> None:
        """Play from the sample shown (from the first when at the end), one sample every ``PLAY_PERIOD`` s."""
        if not self.frames or self.playing:
            return
        if not self.show.value:
            put(self.show, True)
        if self.index >= len(self.frames) - 1:
            self.go_to(0)
        self._pause.clear()
        self._thread = threading.Thread(target=self._run, name="graspless-task-play", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while not self._pause.wait(PLAY_PERIOD) and not self.host.closed:
                if self.index >= len(self.frames) - 1:
                    break
                self.go_to(self.index + 1)
        except Exception:
            log.exception("playing the manipulation failed")
        finally:
            self._pause.set()

    def stop(self) -> None:
        """Pause, and wait for the player's thread to end."""
        self._pause.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join()


__all__ = ["BUTTONS", "PLAY_PERIOD", "Player", "PlayerHost", "frame_html", "frames_of"]
