"""The desired motion: the scenario's twist as a slow screw motion, and the run's timeline.

The scenario's twist (object frame) says how each point p moves,
v(p) = linear + angular x (p - about).  Held constant in the object frame it
is a screw: a rotation at |w| about the fixed axis through a' along w, plus a
slide v_par along it, with w = kappa angular, v = kappa linear, v_par the part
of v along w and a' = about - w x v_perp / |w|^2.  ``kappa`` scales the twist
so that the fastest vertex of the object's hull moves at ``speed * L`` per
second (quasi-static).  A point's position at screw parameter s [s] is

    p(s) = a' + Rot(w, s) (p - a') + v_par s        (object frame at s = 0)

and in the world x(s) = R0 p(s) + x0.

Timeline of a run (``Timeline``): from t = 0 the position fingers close their
standoff over ``approach`` and the force fingers' commands rise to f_com over
``force_ramp``, the object held in its starting pose until then; a disturbance rises from ``force_ramp`` to
``load_time`` and then stays; the motion starts at ``load_time``, its speed
rising from 0 over ``motion_ramp`` (a cosine ramp) and then constant, for
``seconds`` of motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.sim.scene import Scene
from solver.sim.settings import DEFAULT_SIM, SimSettings

FloatArray = NDArray[np.float64]


def smooth_ramp(x: FloatArray) -> FloatArray:
    """0 for x <= 0, 1 for x >= 1, (1 - cos(pi x)) / 2 between: a ramp with no jump in its slope."""
    c = np.clip(x, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * c)


@dataclass(frozen=True)
class Timeline:
    """The phases of a run [s] and its time step."""

    force_ramp: float
    approach: float
    load_time: float
    motion_ramp: float
    seconds: float
    timestep: float

    @property
    def steps(self) -> int:
        """Number of time steps of the whole run (load phase and motion)."""
        return round((self.load_time + self.seconds) / self.timestep)

    def times(self) -> FloatArray:
        """(K,) float: the time at the start of each step [s]."""
        return np.arange(self.steps, dtype=float) * self.timestep

    def force_level(self, t: FloatArray) -> FloatArray:
        """(K,) float in [0, 1]: the share of f_com the force fingers command at times ``t``."""
        return smooth_ramp(t / self.force_ramp)

    def approach_level(self, t: FloatArray) -> FloatArray:
        """(K,) float in [0, 1]: the share of the standoff the position fingers have closed at times ``t``."""
        return smooth_ramp(t / self.approach)

    def disturbance_level(self, t: FloatArray) -> FloatArray:
        """(K,) float in [0, 1]: the share of the disturbance applied at times ``t``."""
        return smooth_ramp((t - self.force_ramp) / (self.load_time - self.force_ramp))

    def speed_level(self, t: FloatArray) -> FloatArray:
        """(K,) float in [0, 1]: the desired speed's share of the full speed at times ``t``."""
        return smooth_ramp((t - self.load_time) / self.motion_ramp)

    def screw(self, t: FloatArray) -> FloatArray:
        """(K,) float: the screw parameter s(t) [s], the integral of ``speed_level``."""
        tau = np.clip(t - self.load_time, 0.0, None)
        T = self.motion_ramp
        inside = tau / 2.0 - T / (2.0 * math.pi) * np.sin(math.pi * np.minimum(tau, T) / T)
        return np.where(tau < T, inside, T / 2.0 + (tau - T))


def timeline(seconds: float, timestep: float, settings: SimSettings = DEFAULT_SIM) -> Timeline:
    """Lay out the timeline of a run with ``seconds`` of motion at ``timestep``."""
    ramp = min(settings.motion_ramp, seconds / 4.0)
    return Timeline(settings.force_ramp, settings.approach, settings.load_time, ramp, float(seconds), timestep)


@dataclass(frozen=True)
class Screw:
    """The desired motion as a screw (object frame at the start).

    kappa : float
        Scale of the scenario's twist (0 when it is zero: the object held still).
    w : (3,) float
        Angular velocity [rad/s]; ``axis_point`` (3,) a' [m]; ``v_par`` (3,) [m/s].
    speed : float
        The fastest hull vertex's speed [m/s].
    """

    kappa: float
    w: FloatArray
    axis_point: FloatArray
    v_par: FloatArray
    speed: float

    def rotations(self, s: FloatArray) -> FloatArray:
        """(K, 3, 3) float: Rot(w, s) for each screw parameter of ``s`` (K,)."""
        angle = float(np.linalg.norm(self.w))
        out = np.broadcast_to(np.eye(3), (len(s), 3, 3)).copy()
        if angle == 0.0:
            return out
        k = self.w / angle
        K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        th = angle * s
        return out + np.sin(th)[:, None, None] * K + (1.0 - np.cos(th))[:, None, None] * (K @ K)

    def points(self, p: FloatArray, s: FloatArray, rot: FloatArray | None = None) -> FloatArray:
        """(K, 3) float: object point ``p`` (3,) at screw parameters ``s`` (K,), in the starting object frame."""
        rot = self.rotations(s) if rot is None else rot
        return self.axis_point + np.einsum("kij,j->ki", rot, p - self.axis_point) + s[:, None] * self.v_par

    def velocities(self, p_s: FloatArray) -> FloatArray:
        """(K, 3) float: the unit-speed velocity of the points ``p_s`` (K, 3) (starting object frame)."""
        return np.cross(self.w, p_s - self.axis_point) + self.v_par


def screw_of(scene: Scene, settings: SimSettings = DEFAULT_SIM) -> Screw:
    """Scale the scenario's twist to ``settings.speed * L`` at the fastest hull vertex, as a screw."""
    lin, ang = scene.linear, scene.angular
    speeds = np.linalg.norm(lin + np.cross(ang, scene.hull - scene.about), axis=1)
    fastest = float(speeds.max()) if len(speeds) else 0.0
    zero = np.zeros(3)
    if not fastest > 0.0:
        return Screw(0.0, zero, zero, zero, 0.0)
    speed = settings.speed * scene.scales.length
    kappa = speed / fastest
    w, v = kappa * ang, kappa * lin
    wn = float(w @ w)
    if wn == 0.0:
        return Screw(kappa, zero, zero, v, speed)
    v_par = (v @ w) / wn * w
    axis_point = scene.about - np.cross(w, v - v_par) / wn
    return Screw(kappa, w, axis_point, v_par, speed)
