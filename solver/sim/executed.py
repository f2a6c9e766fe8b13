"""The combinations a physics check executes, each with its commands and what the model says of it.

``executed_choice`` resolves the combination asked for: the plan's best, a
plan file's best (checked against the scenario, ``plan_check``) or the modes
given, with z at its commands, the certified bracket on its true stability
and its limiting disturbance (``solver.analysis``).  ``comparison_runs``
lists every combination of the scenario for the runs with the calibration
offset.  A force finger needs a command: the plan's, else problem (5)'s for
that combination, else half its f_max (said in ``f_com_source``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.formulation.lp import LPStatus
from solver.io.scenario import Scenario
from solver.methods import internal_force_possible, maximise_stability
from solver.modes import Mode, mask_of
from solver.planning import Plan
from solver.sim.controller import Command
from solver.sim.plan_check import parse_modes, plan_choice
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Executed:
    """A combination to execute, with its commands and what the model says of it.

    ``f_com`` per finger (None for position fingers), ``source``: where the commands came from,
    ``stability``: z at them (None where problem (5) has no solution), ``internal_force``: problem (8)'s
    answer; for the combination asked for, its ``bracket`` and ``limiting`` disturbance (the plan's
    convention: the wrench the contacts and known forces sum to at the limit).
    """

    modes: tuple[Mode, ...]
    f_com: tuple[float | None, ...]
    source: str
    stability: float | None
    internal_force: bool | None
    bracket: tuple[float, float] | None = None
    limiting: FloatArray | None = None

    def command(self, offset: float) -> Command:
        """Tell the fingers this combination, the position fingers' targets ``offset`` [m] inside the surface."""
        return Command(self.modes, tuple(0.0 if f is None else float(f) for f in self.f_com), offset)

    def limiting_applied(self, R_half: FloatArray) -> FloatArray | None:
        """Give the limiting disturbance as a unit-norm disturbance applied to the object (its negative, scaled)."""
        if self.limiting is None:
            return None
        size = float(np.linalg.norm(R_half @ self.limiting))
        return None if size == 0.0 else -self.limiting / size


def _commands(
    scenario: Scenario, modes: tuple[Mode, ...], given: Sequence[float | None] | None, planned: Plan, tol: Tolerances
) -> tuple[tuple[float | None, ...], str, float | None]:
    """(f_com, source, z at f_com) for ``modes``: the ``given`` commands, else problem (5)'s, else half f_max."""
    force = mask_of(modes)
    if given is not None and all(g is not None for g, f in zip(given, force, strict=True) if f):
        fixed = np.array([0.0 if g is None else float(g) for g in given])
        z = maximise_stability(planned.model, force, tol, f_com=fixed if force.any() else None).z
        commands = tuple(float(g) if f and g is not None else None for g, f in zip(given, force, strict=True))
        return commands, "plan", _finite(z)
    answer = maximise_stability(planned.model, force, tol)
    if answer.z is not None and math.isfinite(answer.z):
        return answer.f_com, "plan", answer.z
    half = tuple(0.5 * fg.f_max if f else None for fg, f in zip(scenario.fingers, force, strict=True))
    return half, "half f_max", _finite(answer.z)


def _finite(z: float | None) -> float | None:
    return None if z is None or not math.isfinite(z) else float(z)


def _internal_force(planned: Plan, modes: tuple[Mode, ...], tol: Tolerances) -> bool:
    for c in planned.combinations:
        if c.modes == modes:
            return bool(c.internal_force)
    return internal_force_possible(planned.model, mask_of(modes), tol).status is LPStatus.OPTIMAL


def _analysis(planned: Plan, ex: Executed, tol: Tolerances, bracket_seconds: float) -> Executed:
    """``ex`` with the bracket on its true stability and its limiting disturbance (when z > 0)."""
    from dataclasses import replace

    from solver.analysis import AnalysisSettings, limiting_disturbance, stability_bracket

    z = ex.stability
    if z is None or not z > tol.stable_z:
        return ex
    force = mask_of(ex.modes)
    f = np.array([0.0 if v is None else v for v in ex.f_com])
    br = stability_bracket(planned.model, force, f, z, tol, AnalysisSettings(bracket_seconds=bracket_seconds))
    found = limiting_disturbance(planned.model, force, f, z, tol)
    return replace(ex, bracket=(br.lower, br.upper), limiting=None if found is None else found[0])


def executed_choice(
    scenario: Scenario,
    planned: Plan,
    plan_file: Mapping[str, Any] | None,
    combination: Sequence[Mode | str] | str | None,
    tol: Tolerances = DEFAULT,
    bracket_seconds: float = 30.0,
) -> Executed:
    """Resolve the combination asked for, with its commands, z, bracket and limiting disturbance."""
    given: Sequence[float | None] | None
    if plan_file is not None:
        modes, given = plan_choice(plan_file, scenario)
    elif combination is not None:
        modes, given = parse_modes(combination, scenario.n, "combination"), None
    else:
        b = planned.best
        modes, given = b.modes, b.f_com
    f_com, source, z = _commands(scenario, modes, given, planned, tol)
    ex = Executed(modes, f_com, source, z, _internal_force(planned, modes, tol))
    return _analysis(planned, ex, tol, bracket_seconds)


def comparison_runs(scenario: Scenario, planned: Plan, tol: Tolerances = DEFAULT) -> list[Executed]:
    """Every combination of the scenario in search order, with its commands (admissible or not)."""
    out = []
    for c in planned.combinations:
        if c.stability is not None and math.isfinite(c.stability):
            out.append(Executed(c.modes, c.f_com, "plan", float(c.stability), bool(c.internal_force)))
            continue
        f_com, source, z = _commands(scenario, c.modes, None, planned, tol)
        out.append(Executed(c.modes, f_com, source, z, bool(c.internal_force)))
    return out
