"""Reading a plan: why a combination fails, how much force slack there is, how good z is.

``analyse_plan`` gathers, for a plan's ``best``, and ``analysis_keys`` writes into a plan file:

- ``band``: the band of each force finger's command that keeps z within a share of its optimum;
- ``bracket``: a certified bracket on the true stability (the sphere beyond eq. (9)'s 76 vertices);
- ``radial``: the radial function of the resisted-disturbance set at fixed commands, as LP data;
- ``certify``: bounds that hold whatever the LP solver's rounding (a Lagrangian bound from row duals);
- ``limiting``: the disturbance that limits z, the vertex of eq. (9) whose constraint binds;
- ``witness``: for every combination with excessive internal force, which contacts squeeze;
- ``min_force``: the paper's Section IV-D variant, the least command at z >= Z (``least_force``);
- ``settings``: the thresholds of the analysis in one object.

Each is built as LP data and solved through ``solver.backends.highs`` (the blocks' checks of
``solver.exact.fixed_commands`` first, where they settle it).

May import: ``solver.errors``, ``solver.tolerances``, ``solver.modes``, ``solver.mechanics``,
``solver.formulation``, ``solver.backends`` and ``solver.exact``.  Never ``methods``, ``planning``,
``studies``, ``io`` or ``app``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.analysis.band import f_com_band
from solver.analysis.bracket import BracketStatus, StabilityBracket, stability_bracket
from solver.analysis.limiting import limiting_disturbance
from solver.analysis.min_force import LeastForce, least_force
from solver.analysis.settings import DEFAULT_SETTINGS, AnalysisSettings
from solver.analysis.witness import Witness, internal_force_witness
from solver.exact.fixed_commands import FixedCommands
from solver.formulation.search import Combination
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

__all__ = [
    "AnalysisSettings",
    "BracketStatus",
    "LeastForce",
    "PlanAnalysis",
    "StabilityBracket",
    "Witness",
    "analyse_plan",
    "analysis_keys",
    "f_com_band",
    "internal_force_witness",
    "least_force",
    "limiting_disturbance",
    "stability_bracket",
]


@dataclass(frozen=True)
class PlanAnalysis:
    """What ``analyse_plan`` found.  ``witnesses``: (combination index, witness) pairs."""

    band_fraction: float
    f_com_band: tuple[tuple[float, float] | None, ...] | None
    bracket: StabilityBracket | None
    limiting_disturbance: FloatArray | None
    witnesses: tuple[tuple[int, Witness], ...] = field(default=())
    seconds: float = 0.0


def _commands(c: Combination) -> FloatArray:
    return np.array([0.0 if v is None else v for v in c.f_com], dtype=float)


def analyse_plan(
    model: GraspModel,
    combinations: tuple[Combination, ...],
    best_index: int | None,
    settings: AnalysisSettings = DEFAULT_SETTINGS,
    tol: Tolerances = DEFAULT,
) -> PlanAnalysis:
    """Band, bracket and limiting disturbance of ``combinations[best_index]``.

    Witnesses of every combination with internal force (decided by problem (8), not pruned).
    """
    t0 = time.perf_counter()
    witnesses = []
    for i, c in enumerate(combinations):
        if c.internal_force and c.pruned is None:
            w = internal_force_witness(model, c.force, tol, settings)
            if w is not None:
                witnesses.append((i, w))
    band = bracket = limit = None
    if best_index is not None:
        b = combinations[best_index]
        z = float(b.stability) if b.stability is not None else 0.0
        if z > 0.0:
            f = _commands(b)
            fixed = FixedCommands(model, b.force, f, tol)  # the blocks' checks, shared by band and limit
            band = f_com_band(model, b.force, f, z, settings.band_fraction, tol, fixed)
            bracket = stability_bracket(model, b.force, f, z, tol, settings)
            found = limiting_disturbance(model, b.force, f, z, tol, fixed)
            limit = found[0] if found is not None else None
    return PlanAnalysis(settings.band_fraction, band, bracket, limit, tuple(witnesses), time.perf_counter() - t0)


def _num(x: float) -> float | None:
    return float(x) + 0.0 if np.isfinite(x) else None


def analysis_keys(out: dict[str, Any], analysis: PlanAnalysis) -> None:
    """Write the analysis into a plan file's dict (the optional keys of ``graspless-plan/1``)."""
    best = out["best"]
    if analysis.f_com_band is not None:
        best["f_com_band"] = [None if b is None else [_num(b[0]), _num(b[1])] for b in analysis.f_com_band]
        best["band_fraction"] = analysis.band_fraction
    if analysis.bracket is not None:
        br = analysis.bracket
        best["stability_bracket"] = [_num(br.lower), _num(br.upper)]
        best["stability_bracket_directions"] = br.directions
        best["stability_bracket_status"] = br.status.value
    if analysis.limiting_disturbance is not None:
        best["limiting_disturbance"] = [_num(float(v)) for v in analysis.limiting_disturbance]
    for i, w in analysis.witnesses:
        out["combinations"][i]["witness"] = w.to_dict()
    out.setdefault("solver", {})["analysis_seconds"] = analysis.seconds
