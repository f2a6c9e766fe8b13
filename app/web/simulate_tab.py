"""The planner's "Simulate" tab: the plan on screen executed in MuJoCo, its rollout played in the 3-D view.

"Simulate" runs ``solver.simulate`` on the plan on screen (its exported plan
file, so exactly the modes and commands shown) on this browser's own thread
(newest request only: ``LatestOnly``), never on the event loop or the solver
threads the drags use.  A progress bar and a status line follow the runs;
then the outcome (success by the check's rule, the failure's reason, z and
the certified bracket beside the simulated thresholds of the disturbance
study, the other combinations' runs when asked) and the rollout, played
under ``/simulation`` (``app.web.sim_playback``) with a time slider and
Play / Pause.  A new drag or edit cancels a running simulation (at its next
check) or takes a shown one off the scene: the plan is back.

The app builds no matrix here: every number comes from the frozen
``Simulation`` the solver returns.
"""

from __future__ import annotations

import html
import json
import logging
import math
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol

import viser

import solver
from app.state.files import plan_file
from app.state.solving import Solved
from app.web import scene_parts as P
from app.web import view as V
from app.web.guards import tab_action
from app.web.hosts import BrowserHost, HasView
from app.web.in_flight import put
from app.web.sim_outcome import frame_html, outcome_html
from app.web.sim_playback import RolloutFrames, SimulationView
from app.web.worker import LatestOnly

log = logging.getLogger(__name__)

#: The study's directions by default (a few: each direction of a study costs several runs of its bisection).
DEFAULT_DIRECTIONS = 4
#: Most directions the tab runs (the CLI takes more).
MAX_TAB_DIRECTIONS = 26
DEFAULT_SECONDS = 1.0
#: Longest motion the tab runs [s].
MAX_TAB_SECONDS = 10.0


@dataclass(frozen=True)
class _Job:
    """One simulation asked for: its number, the plan it executes, the scenario's version then."""

    number: int
    solved: Solved
    plan_file: dict[str, Any]
    version: int
    options: solver.SimOptions


@dataclass(frozen=True, eq=False)
class Shown:
    """The simulation on screen: its result, the plan it executed and its frames."""

    result: solver.Simulation
    solved: Solved
    frames: RolloutFrames


class SimulateHost(BrowserHost, HasView, Protocol):
    """What the Simulate tab uses of its browser's session."""


class SimulateTab:
    """The widgets, the runs and the playback of one browser's Simulate tab (handles created in ``container``)."""

    def __init__(self, host: SimulateHost, container: viser.GuiTabHandle) -> None:
        self.host = host
        self.client = host.client
        self._lock = threading.RLock()
        self._pool: ThreadPoolExecutor | None = None
        self._worker: LatestOnly[_Job] | None = None
        self._number = 0  # of the newest simulation asked for; a run whose number is older gives up
        self._running: _Job | None = None
        self.shown: Shown | None = None
        self.result: solver.Simulation | None = None
        self.frame = 0
        self.sim_view = SimulationView(host.view)
        self._play_stop = threading.Event()
        self._player: threading.Thread | None = None
        with container:
            self._add_handles(self.client.gui)
        self.run.on_click(self._guard(self.start))
        self.cancel.on_click(self._guard(lambda: self.discard("cancelled", "cancelled")))
        self.slider.on_update(self._guard(self._scrub))
        self.play.on_click(self._guard(self._play))
        self.pause.on_click(self._guard(self._pause))
        self.back.on_click(self._guard(lambda: self.discard("back to the plan")))

    def _add_handles(self, gui: viser.GuiApi) -> None:
        self.directions = gui.add_number(
            "Disturbance directions",
            DEFAULT_DIRECTIONS,
            min=0,
            max=MAX_TAB_DIRECTIONS,
            step=1,
            hint="directions of the disturbance study (0: none); each threshold is found by bisection",
        )
        self.seconds = gui.add_number(
            "Motion [s]", DEFAULT_SECONDS, min=0.1, max=MAX_TAB_SECONDS, step=0.1, hint="seconds of desired motion"
        )
        self.compare = gui.add_checkbox(
            "Run every combination",
            initial_value=False,
            hint="also execute every combination, position fingers 1 mm off (what problem (8) guards against)",
        )
        self.run = gui.add_button("Simulate", icon=viser.Icon.PLAYER_PLAY, hint="execute the plan on screen in MuJoCo")
        self.cancel = gui.add_button("Cancel", icon=viser.Icon.PLAYER_STOP, color="red", disabled=True)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.status = gui.add_html(_status_html("idle", "press Simulate to execute the plan on screen in MuJoCo"))
        self.outcome = gui.add_html("", visible=False)
        self.frame_info = gui.add_html("", visible=False)
        self.slider = gui.add_slider("Time [s]", min=0.0, max=1.0, step=0.02, initial_value=0.0, visible=False)
        self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, visible=False)
        self.pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, visible=False)
        self.back = gui.add_button("Back to the plan", icon=viser.Icon.ARROW_BACK, visible=False)

    def _guard(self, action: Callable[[], Any]) -> Callable[[Any], None]:
        return tab_action(self.host, "Simulate", action)

    def _say(self, state: str, text: str) -> None:
        self.status.content = _status_html(state, text)

    # ---- running

    def _options(self) -> solver.SimOptions:
        n, t = float(self.directions.value), float(self.seconds.value)
        if not (math.isfinite(n) and n == int(n) and 0 <= n <= MAX_TAB_DIRECTIONS):
            raise ValueError(f"Disturbance directions: a whole number from 0 to {MAX_TAB_DIRECTIONS}, got {n:g}")
        if not (math.isfinite(t) and 0.1 <= t <= MAX_TAB_SECONDS):
            raise ValueError(f"Motion [s]: from 0.1 to {MAX_TAB_SECONDS:g} s in the planner, got {t:g}")
        return solver.SimOptions(disturbances=int(n), seconds=t, compare=bool(self.compare.value))

    def start(self) -> None:
        """Execute the plan on screen (a running simulation is superseded)."""
        good = self.host.state.good
        if good is None:
            raise ValueError("no valid plan on screen to simulate yet")
        if not good.plan.stable:
            raise ValueError("the plan on screen has no stable combination: there is nothing to execute")
        options = self._options()
        _, content = plan_file(good)  # the plan on screen as "Export plan" writes it
        with self._lock:
            self._number += 1
            job = _Job(self._number, good, json.loads(content), self.host.state.version, options)
            if self._worker is None:
                self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-simulate")
                self._worker = LatestOnly(self._pool, self._simulate)
            self._clear_shown()
            self.result = None
            with self.client.atomic():
                self.cancel.disabled = False
                put(self.progress, 0.0)
                self.progress.visible = True
                self._say("running", "preparing: the plan's analysis and the MuJoCo scene…")
            self._worker.submit(job)

    def stale(self, job: _Job) -> bool:
        """Whether ``job`` should stop: a newer one was asked for, the scenario changed, the browser left."""
        return job.number != self._number or self.host.closed or self.host.state.version != job.version

    def _simulate(self, job: _Job) -> None:
        if self.stale(job):
            return
        self._running = job

        def progress(done: int, total: int) -> None:
            if not self.stale(job):
                with self.client.atomic():
                    put(self.progress, 100.0 * done / max(total, 1))
                    self._say("running", f"ran {done} of {total} runs in MuJoCo…")

        try:
            # the scenario as the plan file carries it (a mesh inlined): the plan belongs to it key by key
            scenario = solver.load_scenario(job.plan_file["scenario"])
            sim = solver.simulate(
                scenario,
                plan_file=job.plan_file,
                options=job.options,
                progress=progress,
                cancel=lambda: self.stale(job),
            )
        except Exception as exc:
            if not isinstance(exc, (ValueError, solver.GrasplessError)):
                log.exception("simulation failed")
            self._finish(job, None, f"failed: {exc}")
            return
        finally:
            self._running = None
        self._finish(job, sim, "")

    def _finish(self, job: _Job, sim: solver.Simulation | None, text: str) -> None:
        with self._lock:
            if job.number != self._number or self.host.closed:
                return  # superseded or discarded: ``start`` or ``discard`` has said so
            if self.stale(job):  # an edit came during the run (its plan may not be drawn: a refused edit)
                self._stopped("discarded", "discarded: the scenario changed during the simulation")
                return
            try:
                run = None if sim is None else sim.executed
                with self.client.atomic():
                    self.progress.visible = False
                    self.cancel.disabled = True
                    if sim is None or run is None or sim.status is not solver.SimStatus.COMPLETE:
                        self._say("failed" if sim is None else "cancelled", text or "cancelled")
                        return
                    self.result = sim
                    self._show(sim, job.solved)
                self.client.flush()
            except Exception:
                log.exception("showing the simulation failed")
                self._say("failed", "the simulation could not be shown")

    def _show(self, sim: solver.Simulation, solved: Solved) -> None:
        run = sim.executed
        assert run is not None
        rollout = run.measures.rollout
        self.outcome.content = outcome_html(sim)
        self.outcome.visible = True
        verdict = "succeeded" if run.success else "failed"
        self._say("done", f"the plan {verdict} in MuJoCo ({sim.wall_seconds:.1f} s); drag Time to scrub, or Play")
        if rollout is None or rollout.frames == 0:
            return
        per_newton = P.metres_per_newton(solved, V.Sizes(solved.scenario.body.extent))
        frames = RolloutFrames(rollout, solved, per_newton)
        self.shown = Shown(sim, solved, frames)
        self.slider.min, self.slider.max = float(frames.times[0]), float(frames.times[-1])
        self.slider.step = float(frames.times[1] - frames.times[0]) if frames.frames > 1 else 0.02
        put(self.slider, float(frames.times[0]))
        for h in (self.frame_info, self.slider, self.play, self.back):
            h.visible = True
        self.pause.visible = False
        self._draw_frame(0)

    # ---- discarding

    def discard(self, why: str, state: str = "discarded") -> None:
        """Stop a running simulation and take a shown one off the scene (the plan is back); ``why`` is said."""
        with self._lock:
            busy = self._running is not None or (self._worker is not None and self._worker.busy())
            self._number += 1  # a running one stops at its next check, a finishing one is not shown
            if busy or self.shown is not None:
                self._stopped(state, why)

    def _stopped(self, state: str, why: str) -> None:
        self._clear_shown()
        with self.client.atomic():
            self.progress.visible = False
            self.cancel.disabled = True
            self._say(state, why)
        self.client.flush()

    def on_plan(self, solved: Solved) -> None:
        """After each plan drawn as the current one: a simulation of another plan is discarded."""
        with self._lock:
            mine = self.shown.solved if self.shown is not None else None
            running = self._running
        if running is not None and running.solved is not solved:
            self.discard("discarded: the scenario changed during the simulation")
        elif mine is not None and mine is not solved:
            self.discard("the scenario changed: back to the plan")

    def _clear_shown(self) -> None:
        self._stop_player()
        if self.shown is None and not self.sim_view.shown:
            return
        self.shown = None
        with self.client.atomic():
            self.sim_view.clear()
            for h in (self.frame_info, self.slider, self.play, self.pause, self.back):
                h.visible = False

    # ---- playback

    def _draw_frame(self, k: int) -> None:
        shown = self.shown
        if shown is None:
            return
        run = shown.result.executed
        assert run is not None
        with self.client.atomic():
            f = self.sim_view.draw(shown.frames, shown.solved, run.modes, k)
            self.frame = max(0, min(k, shown.frames.frames - 1))
            self.frame_info.content = frame_html(f)
        self.client.flush()

    def _scrub(self) -> None:
        with self._lock:
            if self.shown is not None:
                self._draw_frame(self.shown.frames.index_at(float(self.slider.value)))

    def _play(self) -> None:
        with self._lock:
            shown = self.shown
            if shown is None:
                raise ValueError("simulate first: there is no run to play")
            self._stop_player()
            if self.frame >= shown.frames.frames - 1:
                self.frame = 0
            self._play_stop = threading.Event()
            self.play.visible, self.pause.visible = False, True
            self._player = threading.Thread(
                target=self._playing, args=(shown, self._play_stop), name="graspless-playback", daemon=True
            )
            self._player.start()

    def _playing(self, shown: Shown, stop: threading.Event) -> None:
        """Advance one frame per frame interval of simulated time (real time) until the end or ``stop``."""
        times = shown.frames.times
        period = float(times[1] - times[0]) if len(times) > 1 else 0.02
        while not stop.wait(period):  # a frame period of the rollout, not an ordering of threads
            with self._lock:
                if stop.is_set() or self.shown is not shown or self.host.closed:
                    return
                k = self.frame + 1
                if k >= shown.frames.frames:
                    break
                put(self.slider, float(times[k]))
                self._draw_frame(k)
        with self._lock:
            if self.shown is shown and not stop.is_set():
                self.play.visible, self.pause.visible = True, False

    def _pause(self) -> None:
        with self._lock:
            self._stop_player()
            if self.shown is not None:
                self.play.visible, self.pause.visible = True, False

    def _stop_player(self) -> None:
        self._play_stop.set()

    @classmethod
    def attach(
        cls, host: SimulateHost, tabs: viser.GuiTabGroupHandle, listeners: list[Callable[[Solved], None]]
    ) -> SimulateTab:
        """Add the Simulate tab to a browser's panel; ``listeners``: the screen's (told of each plan drawn)."""
        tab = cls(host, tabs.add_tab("Simulate"))
        listeners.append(tab.on_plan)
        return tab

    def close(self) -> None:
        """Stop: a running simulation gives up at its next check, the playback stops, the thread ends."""
        with self._lock:
            self._number += 1  # every job asked for so far is stale now
        self._play_stop.set()
        if self._worker is not None and self._pool is not None:
            self._worker.close()
            self._pool.shutdown(wait=False, cancel_futures=True)

    def wait_idle(self, timeout: float = 120.0) -> bool:
        """Block until no simulation runs or waits (tests)."""
        return self._worker is None or self._worker.wait_idle(timeout)


def _status_html(state: str, text: str) -> str:
    return f'<div data-testid="sim-status" data-state="{state}" style="font-size:0.85em">{html.escape(text)}</div>'


__all__ = ["DEFAULT_DIRECTIONS", "MAX_TAB_DIRECTIONS", "MAX_TAB_SECONDS", "Shown", "SimulateHost", "SimulateTab"]
