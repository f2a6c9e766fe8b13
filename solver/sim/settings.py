"""Every number the physics check chooses, in one frozen object (as ``Tolerances`` holds the solver's).

Lengths scale with the object's size L (its largest extent), forces with the
load scale F (the largest of the weight M g, the fingers' f_max and the
external wrench), times with sqrt(M L / F).  So a 2 m box of 1 kg under 10 N
(the paper's examples) and a 5 cm part of 20 g under 0.2 N get the same
simulation, only in other units; ``docs/guide/validation.md`` says why each value
was chosen and shows that the results do not hinge on the time step and the
contact softness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any


@dataclass(frozen=True)
class SimSettings:
    """The physics check's choices.

    Attributes
    ----------
    speed : float
        Speed of the fastest point of the object's hull along the desired
        motion, as a fraction of L per second (quasi-static: 0.02 L/s).
    motion_ramp : float
        Seconds over which the desired speed rises smoothly from 0 (a cosine
        ramp) at the start of the motion.
    force_ramp : float
        Seconds over which the force fingers' commands rise from 0 to f_com
        at the start of a run, the object held by a weld (then released).
    load_time : float
        Seconds of the load phase before the motion starts; a disturbance
        rises smoothly from ``force_ramp`` to ``load_time`` and then stays.
    step_scale : float
        The time step is ``step_scale * sqrt(M L / F)`` [s] to two digits (1 ms
        for the paper's examples), within ``[min_step, max_step]``.
    min_step, max_step : float
        Bounds of the time step [s].
    softness : float
        Contact time constant (MuJoCo's solref[0]) in time steps: 5 steps.
    step_factor, stiffness_factor : float
        The sensitivity table's variants: the time step times ``step_factor``,
        the contacts' time constant over ``stiffness_factor`` (both 1 by default;
        the fingertips' PD keeps the base time step's stiffness).
    damping_ratio : float
        MuJoCo's solref[1] of every contact.
    solimp : tuple of float
        MuJoCo's solimp of every contact (its default).
    cone : str
        MuJoCo's friction cone: ``pyramidal`` (4 edges along MuJoCo's own
        contact axes, condim 3) or ``elliptic`` (the circular Coulomb cone the
        scenario's s-edge cones are inscribed in).
    impratio : float
        MuJoCo's ratio of frictional to normal impedance: 5 keeps static
        contacts from creeping under MuJoCo's soft friction.
    tip_radius : float
        Radius of a fingertip sphere, fraction of L.
    tip_mass : float
        Mass of a fingertip, fraction of M (its weight is compensated).
    tip_frequency : float
        omega dt of a position finger's PD on the fingertip's own mass: its
        stiffness is ``tip_mass M (tip_frequency / dt)^2``.
    tip_damping : float
        Damping ratio of the fingertips' PD on the fingertip's mass.
    standoff : float
        A fingertip starts this fraction of L off the surface (the object
        settles on the floor first; fingers touching at the first step would
        share its weight by friction); position fingers reach the surface over
        ``approach`` seconds, before the force fingers (whose commands rise
        from 0) touch.
    approach : float
        Seconds over which the position fingers' targets close the standoff.
    tip_travel : float
        Each fingertip joint's range, +- this fraction of L from its start.
    tolerance : float
        Success: every hull vertex stays within this fraction of L of where the
        desired motion puts it (0.5 % of L).
    gap : float
        A fingertip farther than this fraction of L from the object is out of
        contact.
    lost_time : float
        A finger out of contact this many seconds in a row has lost contact.
    static_speed : float
        An environment contact point moving slower than this fraction of the
        desired speed counts as static, faster as sliding.
    control_rate : float
        Control intervals per second of simulated time: the targets are placed
        and the actuators' rates set at the start of each, MuJoCo steps the
        rest.
    record_rate : float
        Measures are taken this many times per second of simulated time.
    display_rate : float
        Frames of the rollout per second of simulated time.
    offset : float
        Calibration offset of the position fingers in the runs of the other
        combinations [m]: their targets 1 mm inside the surface.
    resolution : float
        The bisection of a threshold stops when its bracket is narrower than
        this fraction of its upper end.
    growth : float
        Factor by which the bisection's first bracket grows or shrinks.
    cap : float
        Largest disturbance tried, in multiples of F (a direction the plan
        holds up to it is reported at the cap, flagged).
    max_compared_fingers : int
        Every combination is executed for comparison up to this many fingers.
    bracket_seconds : float
        Time budget of the certified bracket on the true stability [s]: large, so
        that it converges (to 5 %) and the result does not depend on the machine.
    """

    speed: float = 0.02
    motion_ramp: float = 0.2
    force_ramp: float = 0.1
    load_time: float = 0.3
    step_scale: float = 2.236e-3
    min_step: float = 1e-4
    max_step: float = 2e-3
    softness: float = 5.0
    step_factor: float = 1.0
    stiffness_factor: float = 1.0
    damping_ratio: float = 1.0
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    cone: str = "pyramidal"
    impratio: float = 5.0
    tip_radius: float = 0.01
    tip_mass: float = 0.1
    tip_frequency: float = 0.5
    tip_damping: float = 1.0
    standoff: float = 5e-4
    approach: float = 0.025
    tip_travel: float = 2.0
    tolerance: float = 0.005
    gap: float = 1e-3
    lost_time: float = 0.05
    static_speed: float = 0.1
    control_rate: float = 200.0
    record_rate: float = 100.0
    display_rate: float = 50.0
    offset: float = 1e-3
    resolution: float = 0.02
    growth: float = 1.5
    cap: float = 10.0
    max_compared_fingers: int = 6
    bracket_seconds: float = 30.0

    def with_(self, **changes: Any) -> SimSettings:
        """Return a copy with some settings changed (``dataclasses.replace``)."""
        return replace(self, **changes)


DEFAULT_SIM = SimSettings()


@dataclass(frozen=True)
class Scales:
    """The scenario's scales and the values derived from them.

    length : float
        L, the object's largest extent [m].
    mass : float
        M [kg].
    force : float
        F, the load scale [N].
    timestep : float
        dt [s].
    """

    length: float
    mass: float
    force: float
    timestep: float

    @property
    def time(self) -> float:
        """sqrt(M L / F) [s]: the time scale of the object's dynamics under its loads."""
        return math.sqrt(self.mass * self.length / self.force)


def scales(length: float, mass: float, force: float, settings: SimSettings = DEFAULT_SIM) -> Scales:
    """Compute the scales of an object of size ``length`` [m] and ``mass`` [kg] under loads of about ``force`` [N]."""
    t = math.sqrt(mass * length / force)
    dt = min(max(settings.step_scale * t, settings.min_step), settings.max_step)
    return Scales(length, mass, force, float(f"{dt:.2g}"))  # two digits: 1 ms for the paper's examples
