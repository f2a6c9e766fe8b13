"""The hybrid controller of the fingers, as the tables MuJoCo's actuators follow, one row per control interval.

Each finger's target (its mocap body) is placed at the start of every control
interval (``control_rate`` per second) where the desired motion puts the
fingertip's centre, c_i(t) = X(t) (p_i - r n_i + offset n_i), turned with the
object so that its frame is (t1, t2, n) of the finger's face.  The actuators
(``mjcf``) measure the fingertip's offset x from the target along those axes
and are integrators: at each interval's start their activation a is set and
their control is the rate at which a moves through the interval, so that
MuJoCo steps the whole interval alone:

- a PD axis (tangent axes, and the normal of a position finger): a is the set
  point along the axis, the target's own motion through the interval plus
  the damping's feed-forward (kv / kp) v_axis, so that the force is
  kp (x_d - x) + kv (v_d - v): the PD with the desired velocity;
- the normal of a force finger: a = level(t) f_com + kv v_n, the commanded
  force f_com along the inward normal (the damping's feed-forward keeps it
  f_com while the target moves);
- the object's ``disturbance`` actuator: a is the disturbance's magnitude
  times its share ``level``.

``offset`` moves the position fingers' targets inside the surface (the
calibration offset of the other combinations' runs); a force finger's
target has none.  The targets start ``standoff`` off the surface and reach
their depth over ``approach`` (the fingers approach while the object
settles, the position fingers before the force fingers touch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.modes import Mode
from solver.sim.mjcf import Physics, quat_of, tip_frame
from solver.sim.motion import Screw, Timeline
from solver.sim.scene import Scene

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Command:
    """What the fingers are told: a mode each, f_com [N] per finger (0 for a position finger), offset [m]."""

    modes: tuple[Mode, ...]
    f_com: tuple[float, ...]
    offset: float = 0.0


@dataclass(frozen=True, eq=False)
class Schedule:
    """Per-interval tables of a run (J intervals of ``chunk`` steps, n fingers; B = J + 1 boundaries).

    target_pos : (B, n, 3) float; target_quat : (B, n, 4) float
        The targets' poses at each interval's start [m, world].
    act : (B, 3 n) float
        The fingers' actuators' activations at each interval's start.
    rate : (J, 3 n) float
        Their controls (activation rates) through each interval.
    object_rot : (B, 3, 3) float; object_pos : (B, 3) float
        The desired pose of the object frame (world) at each boundary.
    level : (B,) float
        The share of the disturbance applied at each boundary.
    """

    chunk: int
    target_pos: FloatArray
    target_quat: FloatArray
    act: FloatArray
    rate: FloatArray
    object_rot: FloatArray
    object_pos: FloatArray
    level: FloatArray

    @property
    def intervals(self) -> int:
        """Number of control intervals J."""
        return len(self.rate)


def _finger_tables(
    scene: Scene, i: int, command: Command, ph: Physics, line: Timeline, screw: Screw, t: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(target positions (B, 3), target frames (B, 3, 3), activations (B, 3), rates (J, 3)) of finger ``i``."""
    tip, mode = scene.tips[i], command.modes[i]
    s, u = line.screw(t), line.speed_level(t)
    rot_b = screw.rotations(s)
    R = np.einsum("ij,kjl->kil", scene.rotation, rot_b)  # R0 Rot(w, s)
    level = line.force_level(t)
    closed = line.approach_level(t)
    inside = command.offset if mode is Mode.POSITION else 0.0
    q = tip.point + (inside - ph.tip_radius) * tip.normal
    q_s = screw.points(q, s, rot_b)
    depth = (ph.standoff + inside) * (1.0 - closed)  # of the standoff, what is still to go
    pos = q_s @ scene.rotation.T + scene.position - depth[:, None] * (R @ tip.normal)
    frames = R @ tip_frame(tip.normal)
    v_body = np.einsum("kij,ki->kj", rot_b, u[:, None] * screw.velocities(q_s))  # Rot^T v
    v_axes = v_body @ tip_frame(tip.normal)  # F^T Rot^T v: the target's velocity along its own axes
    v_axes[:, 2] += (ph.standoff + inside) * np.gradient(closed, t)
    dt = np.diff(t)
    moved = np.einsum("kji,kj->ki", frames[:-1], np.diff(pos, axis=0))  # each interval's motion, its start's axes
    act = (ph.kv / ph.kp) * v_axes
    rate = (moved + act[1:] - act[:-1]) / dt[:, None]
    if mode is Mode.FORCE:
        act[:, 2] = level * command.f_com[i] + ph.kv * v_axes[:, 2]
        rate[:, 2] = np.diff(act[:, 2]) / dt
    return pos, frames, act, rate


def schedule(scene: Scene, command: Command, ph: Physics, line: Timeline, screw: Screw, chunk: int) -> Schedule:
    """Tabulate one run of ``scene`` under ``command`` along ``screw``, in intervals of ``chunk`` steps."""
    J = -(-line.steps // chunk)
    t = np.arange(J + 1, dtype=float) * (chunk * line.timestep)
    n = scene.n
    pos, quat = np.zeros((J + 1, n, 3)), np.zeros((J + 1, n, 4))
    act, rate = np.zeros((J + 1, 3 * n)), np.zeros((J, 3 * n))
    for i in range(n):
        p, frames, a, r = _finger_tables(scene, i, command, ph, line, screw, t)
        pos[:, i] = p
        quat[:, i] = np.array([quat_of(f) for f in frames])
        act[:, 3 * i : 3 * i + 3] = a
        rate[:, 3 * i : 3 * i + 3] = r
    s = line.screw(t)
    rot_b = screw.rotations(s)
    R = np.einsum("ij,kjl->kil", scene.rotation, rot_b)
    origin = screw.points(np.zeros(3), s, rot_b) @ scene.rotation.T + scene.position
    return Schedule(chunk, pos, quat, act, rate, R, origin, line.disturbance_level(t))
