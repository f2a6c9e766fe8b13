"""The thresholds of plan analysis, in one object (as ``Tolerances`` holds the solver's)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AnalysisSettings:
    """Thresholds and budgets of ``solver.analysis``.

    band_fraction : float
        ``f_com_band`` keeps z >= (1 - band_fraction) z* (spec default 0.1).
    bracket_target : float
        The bracket's refinement stops once upper / lower <= this (1.05).
    bracket_seconds : float
        Wall-time budget of one bracket [s] (default 1 s); what was reached is reported.
    bracket_split : int
        Directions added per round: the normals of the inner hull's nearest facets.
    same_direction : float
        Two directions whose cosine is above this count as one (no point added twice).
    radial_cap : float
        Radial values are capped at this multiple of the upper bound: a point of S
        that far out cannot shape the ball (any point of S keeps the bound valid).
    dual_residual : float
        Largest reduced cost of the wrong sign, relative to the objective's scale,
        that the upper bound's dual certificate may show before it is refused.
    margin : float
        Relative safety margin of the bracket for the LPs' feasibility tolerance:
        the lower bound is shrunk by it and the upper bound grown.
    support : float
        A contact belongs to a witness of internal force when its coefficients sum
        above this, relative to the largest sum.
    """

    band_fraction: float = 0.1
    bracket_target: float = 1.05
    bracket_seconds: float = 1.0
    bracket_split: int = 12
    same_direction: float = 0.999
    radial_cap: float = 4.0
    dual_residual: float = 1e-9
    margin: float = 1e-9
    support: float = 1e-7


DEFAULT_SETTINGS = AnalysisSettings()
