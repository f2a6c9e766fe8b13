"""When and what the planner analyses: the plan analysis of ``solver.analysis`` for one browser.

The app never builds a matrix: everything here calls ``solver.analysis``
(``f_com_band``, ``limiting_disturbance``, ``internal_force_witness``,
``stability_bracket``) on a ``Solved`` plan and keeps the answers, frozen,
keyed by the plan they belong to.

Two kinds of work:

- the *cheap* parts (band, limiting disturbance, witnesses) are computed
  with each solve while they stay fast (their last cost at most
  ``LIVE_ANALYSIS_SECONDS``); otherwise they follow the end of the drag;
- the *bracket* on the true stability (within ``AnalysisSettings.bracket_seconds``)
  takes many times a solve, so it is never part of one: it runs in the
  background after a drag ends (or an edit), then the text is updated.

``Goal`` is the browser's objective: the paper's max-stability, or Section
IV-D's least force at z >= Z (``plan_options`` are ``solver.plan``'s keywords).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from solver.analysis import (
    AnalysisSettings,
    PlanAnalysis,
    StabilityBracket,
    Witness,
    f_com_band,
    internal_force_witness,
    limiting_disturbance,
    stability_bracket,
)
from solver.errors import GrasplessError, ScenarioError
from solver.modes import mask_of
from solver.planning import Plan

FloatArray = NDArray[np.float64]

#: The cheap parts are computed within each drag update while their last cost [s] stays at most this.
LIVE_ANALYSIS_SECONDS = 0.05
#: The largest stability floor Z the panel's slider offers.
MAX_MIN_STABILITY = 10.0

GoalKind = Literal["max-stability", "min-force"]


@dataclass(frozen=True)
class Goal:
    """The objective of the browser's plans; ``min_stability`` Z is used by ``min-force`` only."""

    kind: GoalKind = "max-stability"
    min_stability: float = 1.0

    def plan_options(self) -> dict[str, Any]:
        """Keywords of ``solver.plan`` for this goal."""
        if self.kind == "min-force":
            return {"objective": "min-force", "min_stability": self.min_stability}
        return {}


def make_goal(kind: str, min_stability: float) -> Goal:
    """Return a checked ``Goal``; ``ScenarioError`` naming the field otherwise."""
    if kind not in ("max-stability", "min-force"):
        raise ScenarioError("objective", f"must be 'max-stability' or 'min-force', got {str(kind)[:40]!r}")
    z = float(min_stability)
    if not (math.isfinite(z) and 0.0 <= z <= MAX_MIN_STABILITY):
        raise ScenarioError("min_stability", f"must be a number in [0, {MAX_MIN_STABILITY:g}], got {z:g}")
    return Goal(kind, z)  # type: ignore[arg-type]


@dataclass(frozen=True)
class CheapAnalysis:
    """The cheap parts of a plan's analysis.

    Attributes
    ----------
    band_fraction : float
        The band keeps z >= (1 - band_fraction) z*.
    band : tuple of (float, float) or None, or None
        Per finger, the band of its command [N] (None for a position finger).
    limiting : (6,) float or None
        The limiting disturbance [N, N m], object frame, about the centre of mass.
    witnesses : dict of int to Witness
        The witnesses of excessive internal force, by combination.
    seconds : float
        What computing them cost [s].
    """

    band_fraction: float
    band: tuple[tuple[float, float] | None, ...] | None
    limiting: FloatArray | None
    witnesses: dict[int, Witness] = field(default_factory=dict)
    seconds: float = 0.0


def _best(plan: Plan) -> tuple[NDArray[np.bool_], FloatArray, float] | None:
    """(force mask, commands (n,) [N], z) of a stable plan's best with finite positive z, else None."""
    if plan.best_index is None or plan.best.stability is None:
        return None
    z = float(plan.best.stability)
    if not (z > 0.0 and math.isfinite(z)):
        return None
    f = np.array([0.0 if v is None else v for v in plan.best.f_com], dtype=float)
    return mask_of(plan.best.modes), f, z


def cheap_analysis(plan: Plan, settings: AnalysisSettings) -> CheapAnalysis:
    """Band, limiting disturbance and witnesses of ``plan`` (calls ``solver.analysis``)."""
    t0 = time.perf_counter()
    witnesses: dict[int, Witness] = {}
    for k, c in enumerate(plan.combinations):
        if c.internal_force and c.pruned is None:
            w = internal_force_witness(plan.model, c.force, plan.tol, settings)
            if w is not None:
                witnesses[k] = w
    band = limit = None
    best = _best(plan)
    if best is not None:
        force, f, z = best
        band = f_com_band(plan.model, force, f, z, settings.band_fraction, plan.tol)
        found = limiting_disturbance(plan.model, force, f, z, plan.tol)
        limit = None if found is None else found[0]
    return CheapAnalysis(settings.band_fraction, band, limit, witnesses, time.perf_counter() - t0)


def bracket_analysis(plan: Plan, settings: AnalysisSettings) -> StabilityBracket | None:
    """Return the certified bracket on the true stability of ``plan``'s best (None without a stable best)."""
    best = _best(plan)
    if best is None:
        return None
    force, f, z = best
    return stability_bracket(plan.model, force, f, z, plan.tol, settings)


@dataclass(frozen=True)
class AnalysisView:
    """What the planner shows of one plan's analysis.

    ``cheap`` / ``bracket`` are None while not (yet) computed; ``pending``: the
    bracket is being computed (or will be, after the drag); ``error``: why it failed.
    """

    plan: Plan | None
    cheap: CheapAnalysis | None
    bracket: StabilityBracket | None
    pending: bool
    highlight: int | None
    goal: Goal
    error: str = ""


class AnalysisState:
    """One browser's analysis: its goal, the highlighted combination, and the answers for the plan on screen.

    Thread-safe (``lock``).  Answers are kept for one plan at a time, matched by
    identity: an answer for a plan no longer on screen is dropped.
    """

    def __init__(self, settings: AnalysisSettings | None = None) -> None:
        self.lock = threading.RLock()
        self.settings = settings or AnalysisSettings()
        self.goal = Goal()
        self.highlight: int | None = None
        self._plan: Plan | None = None
        self._cheap: CheapAnalysis | None = None
        self._bracket: StabilityBracket | None = None
        self._pending = False
        self._error = ""
        #: cost [s] of the last cheap analysis (decides whether the next drag update computes it)
        self.last_cheap_seconds = 0.0
        self.cheap_runs = 0
        self.bracket_runs = 0

    # ---- the goal and the highlight

    def set_goal(self, kind: str, min_stability: float) -> Goal:
        """Set the browser's objective (checked: ``make_goal``)."""
        goal = make_goal(kind, min_stability)
        with self.lock:
            self.goal = goal
        return goal

    def plan_options(self) -> dict[str, Any]:
        """Return the keywords of ``solver.plan`` for the browser's objective."""
        with self.lock:
            return self.goal.plan_options()

    def set_highlight(self, k: int | None) -> None:
        """Highlight combination ``k`` (one with internal force of the plan on screen), None for none."""
        with self.lock:
            plan = self._plan
            if k is not None:
                if plan is None or not 0 <= k < len(plan.combinations):
                    raise ScenarioError("highlight", f"no combination #{k}")
                if not plan.combinations[k].internal_force:
                    raise ScenarioError("highlight", f"combination #{k} has no excessive internal force")
            self.highlight = k

    # ---- the answers

    def live(self, dragging: bool) -> bool:
        """Whether a solve computes the cheap parts at once (always, unless a drag would wait for them)."""
        return not dragging or self.last_cheap_seconds <= LIVE_ANALYSIS_SECONDS

    def on_solved(self, plan: Plan, *, dragging: bool) -> AnalysisView:
        """Take a new plan on screen: the cheap parts now if ``live``; the bracket is left pending."""
        cheap = None
        if self.live(dragging):
            cheap = self._cheap_of(plan)
        with self.lock:
            if self._plan is not plan:
                self._plan, self._bracket, self._error = plan, None, ""
                self._cheap = cheap
            elif cheap is not None:
                self._cheap = cheap
            self._pending = _best(plan) is not None
            if self.highlight is not None and not (
                self.highlight < len(plan.combinations) and plan.combinations[self.highlight].internal_force
            ):
                self.highlight = None
        return self.view()

    def _cheap_of(self, plan: Plan) -> CheapAnalysis | None:
        try:
            cheap = cheap_analysis(plan, self.settings)
        except GrasplessError as exc:
            with self.lock:
                self._error = f"analysis failed: {exc}"
            return None
        with self.lock:
            self.last_cheap_seconds = cheap.seconds
            self.cheap_runs += 1
        return cheap

    def complete(self, plan: Plan) -> AnalysisView | None:
        """Background work for ``plan``: the missing cheap parts, then the bracket.

        Returns the view when done, or None if ``plan`` left the screen meanwhile.
        """
        with self.lock:
            if self._plan is not plan:
                return None
            need_cheap = self._cheap is None
        if need_cheap:
            cheap = self._cheap_of(plan)
            with self.lock:
                if self._plan is not plan:
                    return None
                self._cheap = cheap
        bracket, error = None, ""
        try:
            bracket = bracket_analysis(plan, self.settings)
        except GrasplessError as exc:
            error = f"bracket failed: {exc}"
        with self.lock:
            if self._plan is not plan:
                return None
            self._bracket, self._pending = bracket, False
            self._error = error or self._error
            self.bracket_runs += 1
        return self.view()

    def cheap_missing(self, plan: Plan) -> bool:
        """Whether ``plan`` is on screen without its cheap parts (a drag skipped them)."""
        with self.lock:
            return self._plan is plan and self._cheap is None

    def plan_analysis(self, plan: Plan) -> PlanAnalysis | None:
        """Return what has been computed of ``plan``'s analysis, as a plan file writes it.

        None when ``plan`` is not the plan these answers belong to (an older or a
        newer one) or nothing of it has been computed yet: an export never carries
        another plan's analysis.
        """
        with self.lock:
            if self._plan is not plan or (self._cheap is None and self._bracket is None):
                return None
            cheap, bracket = self._cheap, self._bracket
        seconds = (0.0 if cheap is None else cheap.seconds) + (0.0 if bracket is None else bracket.seconds)
        return PlanAnalysis(
            band_fraction=self.settings.band_fraction if cheap is None else cheap.band_fraction,
            f_com_band=None if cheap is None else cheap.band,
            bracket=bracket,
            limiting_disturbance=None if cheap is None else cheap.limiting,
            witnesses=() if cheap is None else tuple(sorted(cheap.witnesses.items())),
            seconds=seconds,
        )

    def view(self) -> AnalysisView:
        """Return what is known of the plan on screen."""
        with self.lock:
            return AnalysisView(
                self._plan, self._cheap, self._bracket, self._pending, self.highlight, self.goal, self._error
            )


__all__ = [
    "LIVE_ANALYSIS_SECONDS",
    "MAX_MIN_STABILITY",
    "AnalysisState",
    "AnalysisView",
    "CheapAnalysis",
    "Goal",
    "bracket_analysis",
    "cheap_analysis",
    "make_goal",
]
