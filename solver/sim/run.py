"""One run in MuJoCo: the scene built for a combination, stepped along the timeline, measured.

``Runner`` compiles the model once and runs it as often as asked (the
bisection of a threshold runs one model at many magnitudes): each run starts
from the model's initial state, sets the targets and controls of the
``Schedule`` at the start of every control interval (MuJoCo steps the
interval alone), releases the weld that holds the object at the end of the
force ramp, sets the disturbance's direction as its actuator's gear
(object frame, at the centre of mass), and hands the state to the
``Recorder`` ``record_rate`` times per simulated second.  MuJoCo does the
physics; nothing here adds a force of its own but the controller's commands
and the applied wrenches.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from solver.sim.controller import Command, schedule
from solver.sim.measures import Recorder, RunMeasures
from solver.sim.mjcf import Physics, compile_model, model_xml, physics_of
from solver.sim.motion import screw_of, timeline
from solver.sim.scene import Scene
from solver.sim.settings import DEFAULT_SIM, SimSettings

FloatArray = NDArray[np.float64]

#: Control intervals between two looks at the cancel check.
CANCEL_EVERY = 20


class Cancelled(Exception):
    """The caller's cancel check said stop (caught by ``simulate``, which returns what it has)."""


class Runner:
    """Runs of one scene under one command (the model compiled once)."""

    def __init__(
        self,
        scene: Scene,
        command: Command,
        seconds: float,
        settings: SimSettings = DEFAULT_SIM,
    ) -> None:
        import mujoco

        self._mj = mujoco
        self.scene, self.command, self.settings = scene, command, settings
        self.physics: Physics = physics_of(scene, settings)
        xml = model_xml(scene, command.modes, self.physics, settings, settings.cone)
        self.model = compile_model(xml)
        self.data = mujoco.MjData(self.model)
        dt = self.physics.timestep
        self.line = timeline(seconds, dt, settings)
        self.screw = screw_of(scene, settings)
        chunk = max(1, round(1.0 / (settings.control_rate * dt)))
        self.sched = schedule(scene, command, self.physics, self.line, self.screw, chunk)
        self.record_every = max(1, round(settings.control_rate / settings.record_rate))
        self.disturbance = self.model.actuator("disturbance").id
        self.disturbance_act = int(self.model.actuator_actadr[self.disturbance])
        self.hold = self.model.equality("hold").id

    def run(
        self,
        disturbance: FloatArray | None = None,
        *,
        rollout: bool = False,
        lean: bool = False,
        stop_at_failure: bool = True,
        cancel: Callable[[], bool] | None = None,
    ) -> RunMeasures:
        """One run with the constant ``disturbance`` (6,) [N, N m] (object frame, about the centre of mass).

        ``lean``: measure only what the rule needs; ``rollout``: keep frames (and go on after a failure
        unless ``stop_at_failure``); ``cancel``: looked at every ``CANCEL_EVERY`` intervals (``Cancelled``).
        """
        mj, m, d, sc = self._mj, self.model, self.data, self.sched
        m.actuator_gear[self.disturbance] = np.zeros(6) if disturbance is None else disturbance
        mj.mj_resetData(m, d)
        rec = Recorder(m, d, self.scene, self.settings, self.physics, (sc, self.line, self.screw), rollout, lean)
        n3 = 3 * self.scene.n
        act, ctrl, mocap_pos, mocap_quat = d.act, d.ctrl, d.mocap_pos, d.mocap_quat  # views, made once
        span = sc.chunk * self.physics.timestep
        failed = False
        release = max(1, round(self.line.force_ramp / span))  # the interval at whose start the weld lets go
        for j in range(sc.intervals):
            if j == release:
                d.eq_active[self.hold] = 0
            mocap_pos[:] = sc.target_pos[j]
            mocap_quat[:] = sc.target_quat[j]
            act[:n3] = sc.act[j]
            ctrl[:n3] = sc.rate[j]
            act[self.disturbance_act] = sc.level[j]
            ctrl[self.disturbance] = (sc.level[j + 1] - sc.level[j]) / span
            if j == 0:
                mj.mj_forward(m, d)
                rec.take(0)
            mj.mj_step(m, d, sc.chunk)
            if (j + 1) % self.record_every == 0:
                failed = rec.take(j + 1) or failed
                if failed and stop_at_failure:
                    break
            if cancel is not None and (j + 1) % CANCEL_EVERY == 0 and cancel():
                raise Cancelled
        return rec.measures()
