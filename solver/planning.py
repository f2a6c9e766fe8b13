"""Plans: the outcome of a mode determination (Section III).

``plan(scenario)`` builds the model, runs the search and picks ``best`` and
its ``equivalent`` combinations by the spec's rule.  The nominal contact
forces of ``best`` (a QP, not part of the paper's determination) are
computed when first asked for: ``Plan.nominal``, the plan file, the
planner's arrows.  ``Plan.to_dict()`` is the ``graspless-plan/1`` file
(``solver.plan_writer``); ``read_plan`` reads one back (``solver.io.plan_file``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from solver.errors import ScenarioError
from solver.exact.warm import WarmStart
from solver.formulation.search import Combination, CombinationSummary, SearchStats
from solver.io.plan_file import PLAN_FORMAT, Choice, PlanStatus, read_plan
from solver.io.scenario import Scenario
from solver.mechanics.model import GraspModel, build_model
from solver.mechanics.reach import Unreachable, unreachable_fingers
from solver.methods import DEFAULT_METHOD, search
from solver.modes import Mode, mask_of
from solver.tolerances import DEFAULT, Tolerances

if TYPE_CHECKING:
    from solver.analysis import AnalysisSettings, PlanAnalysis
    from solver.backends.nominal import NominalForces

#: What a plan optimises: the paper's max-stability, or Section IV-D's least force at z >= Z.
ObjectiveKind = Literal["max-stability", "min-force"]


@dataclass(frozen=True)
class Objective:
    """The plan's objective; ``min_stability`` Z for ``min-force``."""

    kind: ObjectiveKind = "max-stability"
    min_stability: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Write the objective as in a plan file's ``objective`` key."""
        return {"kind": self.kind, **({"min_stability": self.min_stability} if self.kind == "min-force" else {})}


@dataclass(frozen=True, eq=False)
class Plan:
    """The result of ``plan(scenario)``.

    ``best_index`` is the position of ``best`` in ``combinations`` (None when
    the plan is not stable).  ``nominal``: the nominal contact forces of a
    stable plan's ``best`` (None otherwise), computed on first access.
    """

    scenario: Scenario
    model: GraspModel
    status: PlanStatus
    best: Choice
    best_index: int | None
    equivalent: tuple[Choice, ...]
    combinations: tuple[Combination, ...]
    stats: SearchStats
    exhaustive: bool
    tol: Tolerances = field(default=DEFAULT, repr=False)
    objective: Objective = field(default_factory=Objective)
    analysis: PlanAnalysis | None = None
    summary: CombinationSummary | None = None
    method: str = DEFAULT_METHOD

    @cached_property
    def nominal(self) -> NominalForces | None:
        """Nominal contact forces of ``best`` (``solver.nominal``), None unless a stable best exists."""
        if self.best_index is None:
            return None
        from solver.backends.nominal import nominal_forces  # here: studies' plans never ask for them

        b = self.combinations[self.best_index]
        f = np.array([np.nan if v is None else v for v in b.f_com], dtype=float)
        return nominal_forces(self.model, mask_of(b.modes), f, self.tol)

    @cached_property
    def unreachable(self) -> tuple[Unreachable, ...]:
        """The fingers no fingertip can reach (on a face against the environment, or nearer it than 2 %)."""
        return unreachable_fingers(self.scenario, tol=self.tol)

    @property
    def stable(self) -> bool:
        """Whether the plan found a stable combination of modes."""
        return self.status is PlanStatus.STABLE

    def to_dict(self) -> dict[str, Any]:
        """Return the plan file, ``graspless-plan/1`` (``solver.plan_writer``)."""
        from solver.plan_writer import plan_to_dict  # here: studies write their own files, not plans

        return plan_to_dict(self)

    def to_json(self, indent: int | None = 2) -> str:
        """Return the plan file as JSON text (strict JSON: no NaN or Infinity)."""
        from solver.plan_writer import plan_to_json

        return plan_to_json(self, indent)


def choose_best(combinations: tuple[Combination, ...], tol: Tolerances = DEFAULT) -> tuple[int | None, list[int]]:
    """Index of ``best`` and of the combinations tying with it (spec's rule).

    Among combinations whose stability is within ``tol.tie`` (relative) of the
    maximum: fewest force fingers, then first in search order.
    """
    solved = [(i, c.stability) for i, c in enumerate(combinations) if c.stability is not None]
    if not solved:
        return None, []
    zmax = max(z for _, z in solved)
    if zmax == math.inf:
        tied = [i for i, z in solved if z == math.inf]
    else:
        band = tol.tie * max(abs(zmax), 1e-300)
        tied = [i for i, z in solved if z >= zmax - band]
    tied.sort(key=lambda i: (combinations[i].n_force, i))
    return tied[0], tied[1:]


def plan(  # noqa: PLR0913 - the public API: every option a keyword, each documented
    scenario: Scenario,
    *,
    exhaustive: bool = False,
    method: str = DEFAULT_METHOD,
    tol: Tolerances = DEFAULT,
    warm: WarmStart | None = None,
    analyse: bool = False,
    settings: AnalysisSettings | None = None,
    objective: ObjectiveKind = "max-stability",
    min_stability: float | None = None,
    all_combinations: bool | None = None,
) -> Plan:
    """Determine the finger control modes of a scenario (Section III).

    ``method``: how the LPs are solved, a name of ``solver.methods.METHODS``: ``"fast"`` (the default,
    the accelerated chain) or ``"reference"`` (the paper's LPs built densely and solved directly); both
    give the same plan.  ``MethodError`` for another name.
    ``warm``: a ``WarmStart`` kept by the caller across similar scenarios (the
    web planner keeps one per browser, so each drag starts from the previous
    optimum); ``None`` solves from scratch.  ``analyse``: add the plan
    analysis of ``solver.analysis`` (band, bracket, limiting disturbance,
    witnesses; ``settings`` its thresholds).  ``objective="min-force"`` with
    ``min_stability`` Z: each admissible combination's least total command
    keeping z >= Z (Section IV-D), ``best`` the least total force.
    ``all_combinations``: list every combination in ``combinations`` (default: up to ``search.LIST_ALL_UP_TO``
    fingers); otherwise only those decided by their own LP, with ``summary``.
    """
    goal = _objective(objective, min_stability)
    return plan_model(
        scenario,
        build_model(scenario, tol),
        exhaustive=exhaustive,
        method=method,
        tol=tol,
        warm=warm,
        analyse=analyse,
        settings=settings,
        goal=goal,
        all_combinations=all_combinations,
    )


def plan_model(  # noqa: PLR0913 - ``plan``'s keywords, for a model built already
    scenario: Scenario,
    model: GraspModel,
    *,
    exhaustive: bool = False,
    method: str = DEFAULT_METHOD,
    tol: Tolerances = DEFAULT,
    warm: WarmStart | None = None,
    analyse: bool = False,
    settings: AnalysisSettings | None = None,
    goal: Objective | None = None,
    all_combinations: bool | None = None,
) -> Plan:
    """Plan a scenario whose model is built already (``build_model(scenario, tol)``).

    A study that moves only fingers builds it from the scenario's model (``base=``).  ``goal``: None maximises z.
    """
    goal = goal if goal is not None else Objective()
    result = search(model, exhaustive=exhaustive, tol=tol, warm=warm, method=method, all_combinations=all_combinations)
    combos = result.combinations
    if goal.kind == "min-force":
        combos, best_i, tied = _least_force(model, combos, float(goal.min_stability or 0.0), tol)
    else:
        best_i, tied = choose_best(combos, tol)
    n = model.n
    top = combos[best_i] if best_i is not None else None
    if top is not None and (top.stability or 0.0) > tol.stable_z:
        status = PlanStatus.STABLE
        best = Choice(top.modes, top.f_com, top.stability)
        equivalent = tuple(Choice(combos[i].modes, combos[i].f_com, combos[i].stability) for i in tied)
        best_index = best_i
    else:
        status = PlanStatus.NO_STABLE_MODE
        no_mode = Choice((Mode.POSITION,) * n, (None,) * n, None)
        best = Choice(top.modes, top.f_com, None) if top is not None else no_mode
        equivalent = ()
        best_index = None
    if result.stats.timed_out:  # some LP stopped at its time limit: the answer may be incomplete
        status = PlanStatus.TIME_LIMIT
    found = None
    if analyse:
        from solver.analysis import DEFAULT_SETTINGS, analyse_plan

        found = analyse_plan(model, combos, best_index, settings or DEFAULT_SETTINGS, tol)
    return Plan(
        scenario=scenario,
        model=model,
        status=status,
        best=best,
        best_index=best_index,
        equivalent=equivalent,
        combinations=combos,
        stats=result.stats,
        exhaustive=exhaustive,
        tol=tol,
        objective=goal,
        analysis=found,
        summary=result.summary,
        method=method,
    )


def _objective(kind: str, min_stability: float | None) -> Objective:
    if kind == "max-stability":
        return Objective()
    if kind != "min-force":
        raise ScenarioError("objective", f"must be 'max-stability' or 'min-force', got {kind!r}")
    if min_stability is None or not math.isfinite(min_stability) or min_stability < 0.0:
        raise ScenarioError("min_stability", f"min-force needs a finite stability floor >= 0, got {min_stability}")
    return Objective("min-force", float(min_stability))


def _least_force(
    model: GraspModel, combos: tuple[Combination, ...], Z: float, tol: Tolerances
) -> tuple[tuple[Combination, ...], int | None, list[int]]:
    """Put every admissible combination at its least total command with z >= Z.

    Best: least force, then fewer force fingers, then search order.
    """
    from dataclasses import replace

    from solver.analysis import least_force

    out = []
    for c in combos:
        if c.internal_force:
            out.append(c)
            continue
        answer = least_force(model, c.force, Z, tol)
        out.append(replace(c, f_com=answer.f_com, stability=answer.stability, pruned=None))
    feasible = [i for i, c in enumerate(out) if c.stability is not None]
    if not feasible:
        return tuple(out), None, []
    totals = {i: sum(f for f in out[i].f_com if f is not None) for i in feasible}
    least = min(totals.values())
    band = tol.tie * max(abs(least), 1.0)
    tied = sorted((i for i in feasible if totals[i] <= least + band), key=lambda i: (out[i].n_force, i))
    return tuple(out), tied[0], tied[1:]


__all__ = ["PLAN_FORMAT", "Choice", "Objective", "Plan", "PlanStatus", "choose_best", "plan", "plan_model", "read_plan"]
