"""The jobs of a physics check, as the project's executor runs them, and the bisection of a threshold.

Every job is a frozen dataclass of plain numbers (picklable: a Dask worker
runs it as well as this process), handed to ``run_job``:

- ``RunJob``: one run of a combination (the executed one, or another with
  the calibration offset), with everything measured;
- ``ThresholdJob``: one direction e of the disturbance study, the largest
  magnitude m (in the norm of eq. (6)) for which the run with the constant
  disturbance m R^(-1/2) e still follows the plan.  It starts from the
  quasi-static model's own value in that direction (the radial LP at the
  plan's commands, when known; any start gives the same threshold as long
  as success falls with the magnitude), grows or shrinks it by ``growth``
  until a success and a failure bracket the threshold, then halves the
  bracket until it is narrower than ``resolution`` of its top.  A direction
  held up to ``cap`` F is reported at the cap, flagged.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.sim.controller import Command
from solver.sim.measures import RunMeasures
from solver.sim.run import Runner
from solver.sim.scene import Scene
from solver.sim.settings import DEFAULT_SIM, SimSettings

FloatArray = NDArray[np.float64]

#: Smallest magnitude tried, in multiples of the load scale F: below, the threshold is 0.
FLOOR = 1e-3


@dataclass(frozen=True, eq=False)
class RunJob:
    """One run: ``disturbance`` (6,) [N, N m] or None; ``rollout`` keeps frames (and goes on after a failure)."""

    scene: Scene
    command: Command
    seconds: float
    settings: SimSettings = DEFAULT_SIM
    disturbance: FloatArray | None = None
    rollout: bool = False


@dataclass(frozen=True, eq=False)
class ThresholdJob:
    """One direction of the study.

    ``wrench`` (6,) is the unit-norm disturbance R^(-1/2) e; ``guess`` the model's threshold there (NaN when
    unknown).
    """

    scene: Scene
    command: Command
    seconds: float
    wrench: FloatArray
    guess: float
    settings: SimSettings = DEFAULT_SIM


@dataclass(frozen=True)
class Threshold:
    """The simulated threshold of one direction [N, the norm of eq. (6)].

    ``capped`` when held up to the cap; ``trials``: every (magnitude, followed) tried, in order;
    ``seconds``: wall time.
    """

    value: float
    capped: bool
    trials: tuple[tuple[float, bool], ...]
    seconds: float


def _bracket(trial: Callable[[float], bool], m: float, floor: float, cap: float, growth: float) -> tuple[float, float]:
    """Bracket the threshold: (lo, hi), a magnitude that follows and a larger one that fails.

    From ``m`` by factors ``growth``; hi = inf when everything up to ``cap`` follows, lo = hi = 0 when
    even ``floor`` fails.
    """
    if trial(m):
        lo = m
        while lo < cap:
            m = min(lo * growth, cap)
            if not trial(m):
                return lo, m
            lo = m
        return cap, np.inf
    hi = m
    while hi > floor:
        m = max(hi / growth, floor)
        if trial(m):
            return m, hi
        hi = m
    return 0.0, 0.0


def bisect(
    follows: Callable[[float], bool], guess: float, floor: float, cap: float, settings: SimSettings
) -> Threshold:
    """Find the largest magnitude in [0, cap] for which ``follows`` holds (see the module docstring)."""
    t0 = time.perf_counter()
    trials: list[tuple[float, bool]] = []

    def trial(m: float) -> bool:
        ok = follows(m)
        trials.append((m, ok))
        return ok

    start = guess if np.isfinite(guess) and guess > floor else 0.1 * cap / settings.cap
    lo, hi = _bracket(trial, min(start, cap), floor, cap, settings.growth)
    if not np.isfinite(hi):
        return Threshold(cap, True, tuple(trials), time.perf_counter() - t0)
    while hi - lo > settings.resolution * hi:
        mid = 0.5 * (lo + hi)
        if trial(mid):
            lo = mid
        else:
            hi = mid
    return Threshold(lo, False, tuple(trials), time.perf_counter() - t0)


def threshold(job: ThresholdJob, cancel: Callable[[], bool] | None = None) -> Threshold:
    """Find the simulated threshold of one direction (runs measured lean: only what the rule needs)."""
    runner = Runner(job.scene, job.command, job.seconds, job.settings)
    F = job.scene.scales.force

    def follows(m: float) -> bool:
        return runner.run(m * job.wrench, lean=True, cancel=cancel).followed

    return bisect(follows, job.guess, FLOOR * F, job.settings.cap * F, job.settings)


def run_one(job: RunJob, cancel: Callable[[], bool] | None = None) -> RunMeasures:
    """Make one run, everything measured."""
    runner = Runner(job.scene, job.command, job.seconds, job.settings)
    return runner.run(job.disturbance, rollout=job.rollout, stop_at_failure=not job.rollout, cancel=cancel)


def run_job(job: RunJob | ThresholdJob, cancel: Callable[[], bool] | None = None) -> RunMeasures | Threshold:
    """Do the executor's task: a run or a threshold (``cancel`` only in this process: it is not sent to workers)."""
    if isinstance(job, ThresholdJob):
        return threshold(job, cancel)
    return run_one(job, cancel)
