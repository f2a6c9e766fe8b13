"""Which contacts squeeze: the support of problem (8)'s solution for a combination with internal force.

Problem (8)'s feasibility form (``internal_force``) has a solution k >= 0
with W_env C_env k_env + W_rob A_pos C_rob k_rob = 0 and b^T k = 1: contact
forces that balance among themselves.  Its support (the environment contacts
and position fingers with k > 0) is the witness.  A smaller one is sought
greedily: each contact of the support in turn is forbidden (its columns
bounded to 0) and kept out when problem (8) stays feasible, so the witness
is minimal (no contact can be dropped from it), at one problem (8) per
contact of the first support.  Each is settled by its NNLS certificate where
one exists (``internal_force_certificates.decide_columns``: a feasible point, or a Farkas
vector with margin), else by the LP.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from solver.analysis.settings import DEFAULT_SETTINGS, AnalysisSettings
from solver.backends import highs
from solver.exact.internal_force_certificates import decide_columns
from solver.formulation.internal_force import build_internal_force_lp, internal_force_bounds, scaled_internal_force_rows
from solver.formulation.lp import LinearProgram
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Witness:
    """The environment contacts and fingers (indices) whose forces can squeeze the object."""

    environment: tuple[int, ...]
    fingers: tuple[int, ...]

    def to_dict(self) -> dict[str, list[int]]:
        """Write the witness as in a plan file's ``witness`` key."""
        return {"environment": list(self.environment), "fingers": list(self.fingers)}


def contact_columns(model: GraspModel) -> list[slice]:
    """Columns of problem (8) per contact: the environment contacts in order, then the fingers."""
    out, start = [], 0
    for e in model.env:
        out.append(slice(start, start + e.edges.shape[1]))
        start += e.edges.shape[1]
    for i in range(model.n):
        out.append(slice(model.m_k + i * model.s, model.m_k + (i + 1) * model.s))
    return out


def _support(k: FloatArray, columns: list[slice], rel: float) -> list[int]:
    sums = np.array([float(k[c].sum()) for c in columns])
    top = float(sums.max(initial=0.0))
    return [j for j, v in enumerate(sums) if top > 0.0 and v > rel * top]


class _Problem8:
    """Problem (8)'s feasibility form of one model on chosen columns.

    Decided by its NNLS certificate, else (the LP built once, on first need) by HiGHS.
    """

    def __init__(self, model: GraspModel, tol: Tolerances) -> None:
        self.model, self.tol = model, tol
        self.rows = scaled_internal_force_rows(model)

    @cached_property
    def lp(self) -> LinearProgram:
        return build_internal_force_lp(self.model, np.zeros(self.model.n, dtype=bool))

    def feasible(self, upper: FloatArray) -> FloatArray | None:
        """Return a solution with column bounds [0, ``upper``], or None when there is none."""
        res = decide_columns(self.rows, upper > 0.0, self.tol)
        if res is None:
            res = highs.solve(replace(self.lp, col_upper=upper), self.tol)
        return res.x if res.ok else None


def internal_force_witness(
    model: GraspModel,
    force: NDArray[np.bool_],
    tol: Tolerances = DEFAULT,
    settings: AnalysisSettings = DEFAULT_SETTINGS,
) -> Witness | None:
    """Return a minimal witness of excessive internal force for mode mask ``force``; None when there is none."""
    problem = _Problem8(model, tol)
    upper = internal_force_bounds(model, force)[1]
    k = problem.feasible(upper)
    if k is None:
        return None
    columns = contact_columns(model)
    support = _support(k, columns, settings.support)
    for j in set(range(len(columns))) - set(support):  # only the support may carry force from here on
        upper[columns[j]] = 0.0
    tried: set[int] = set()
    while True:
        todo = [j for j in support if j not in tried]
        if not todo:
            break
        j = todo[0]
        tried.add(j)
        trial = upper.copy()
        trial[columns[j]] = 0.0
        k_trial = problem.feasible(trial)
        if k_trial is not None:
            support = _support(k_trial, columns, settings.support)
            upper = trial
            for gone in set(range(len(columns))) - set(support):
                upper[columns[gone]] = 0.0
    m = len(model.env)
    return Witness(tuple(j for j in support if j < m), tuple(j - m for j in support if j >= m))
