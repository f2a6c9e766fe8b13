"""Problem (8) settled without an LP: a feasible point or a Farkas vector from non-negative least squares.

Problem (8)'s feasibility form (``formulation.internal_force``) is ``A k = e``, k >= 0, with e = [0, ...,
0, 1] (the wrench rows, then b^T k = 1).  NNLS on it either finds a point (internal force is possible) or
leaves a residual that is a Farkas vector with a margin (it is not); anything in between is left to the
LP.  The fast method (``exact.fast``) and the plan analysis's witnesses (``solver.analysis.witness``)
ask these first; ``exact.lattice`` generalises the same certificates to the whole lattice.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.formulation.internal_force import scaled_internal_force_rows
from solver.formulation.lp import LPResult, LPStatus
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def decide_by_certificate(
    model: GraspModel, force: NDArray[np.bool_], tol: Tolerances = DEFAULT, rows: FloatArray | None = None
) -> LPResult | None:
    """Decide problem (8) without an LP when a certificate settles it; None when it does not.

    Non-negative least squares on the feasibility form A k = e (e = [0, ..., 0, 1]),
    the force fingers' columns left out:

    - residual <= ``tol.certificate``: k is a feasible point (OPTIMAL, x = k);
    - otherwise y = e - A k* is a Farkas vector.  Every feasible k has sum 1
      (the last row), so y^T e = y^T A k <= max(A^T y, 0); the problem is
      INFEASIBLE when y^T e - max(A^T y, 0) > ``tol.farkas`` |y|_1, a margin
      that also rules out points within HiGHS's feasibility tolerance, so the
      answer is the one the LP would give.

    Anything in between (a nearly feasible problem) is left to the LP.
    ``rows``: ``scaled_internal_force_rows(model)`` if already computed (a search asks once per model).
    """
    A = scaled_internal_force_rows(model) if rows is None else rows
    keep = np.empty(A.shape[1], dtype=bool)  # the columns left in: the environment's, the position fingers'
    keep[: model.m_k] = True
    keep[model.m_k :] = (~force).repeat(model.s)
    return decide_columns(A, keep, tol)


def decide_columns(A: FloatArray, keep: NDArray[np.bool_], tol: Tolerances = DEFAULT) -> LPResult | None:
    """Run ``decide_by_certificate`` on the columns ``keep`` (cols,) bool of the feasibility form's rows ``A``.

    ``A``: ``scaled_internal_force_rows``.  Returns OPTIMAL with x (cols,) a feasible point, INFEASIBLE, or None.
    """
    cols = keep.nonzero()[0]
    e = np.zeros(A.shape[0])
    e[-1] = 1.0
    Ac = A.take(cols, axis=1)
    if Ac.shape[1] == 0:
        return LPResult(LPStatus.INFEASIBLE, np.zeros(A.shape[1]), float("nan"), 0, 0.0, "no columns")
    try:
        k, r = nnls(Ac, e, maxiter=50 * Ac.shape[1])
    except RuntimeError:  # iteration limit: no certificate
        return None
    if r <= tol.certificate:
        x = np.zeros(A.shape[1])
        x[cols] = k
        return LPResult(LPStatus.OPTIMAL, x, 0.0, 0, 0.0, "feasible point (NNLS)")
    y = e - Ac @ k
    gap = float(y @ e) - max(float((Ac.T @ y).max()), 0.0)
    if gap > tol.farkas * float(np.abs(y).sum()):
        return LPResult(LPStatus.INFEASIBLE, np.zeros(A.shape[1]), float("nan"), 0, 0.0, "Farkas certificate (NNLS)")
    return None


__all__ = ["decide_by_certificate", "decide_columns"]
