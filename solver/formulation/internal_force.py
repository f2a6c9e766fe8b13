"""Problem (8): can excessive internal force build up?  Built as LP data.

The paper asks whether

    maximize  b_env^T k_env + b_rob^T k_rob
    s.t.      W_env C_env k_env + W_rob A_pos C_rob k_rob = 0,  k >= 0      (8)

is unbounded.  Its feasible set is a cone, so it is unbounded exactly when the
*feasibility* problem

    k >= 0,   W_env C_env k_env + W_rob A_pos C_rob k_rob = 0,   b^T k = 1

has a solution.  We pose that feasibility problem (objective 0), so the solver
never has to tell "unbounded" from "infeasible": FEASIBLE means excessive
internal force is possible.

One structure serves every combination: the columns are
``[k_env (m_k), k_rob_1 (s), ..., k_rob_n (s)]``; a force finger's columns get
the upper bound 0 (A_pos zeroes them and b_rob_i = 0), so moving between
combinations changes bounds only and HiGHS can hot-start.
Rows: the 6 wrench rows (each scaled to a largest coefficient of 1), then
b^T k = 1.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.formulation.lp import LinearProgram, LPResult, LPStatus
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def internal_force_columns(model: GraspModel, force: NDArray[np.bool_] | None = None) -> FloatArray:
    """(6, m_k + n s) float: [W_env C_env, W_rob_1 C_rob_1, ..., W_rob_n C_rob_n], force fingers zeroed."""
    G = np.hstack([model.G_env, model.G_rob])
    if force is not None:
        G = G.copy()
        for i in np.flatnonzero(force):
            G[:, model.m_k + i * model.s : model.m_k + (i + 1) * model.s] = 0.0
    return G


def internal_force_bounds(model: GraspModel, force: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """Column bounds (lower, upper) of problem (8) for mode mask ``force`` (n,) bool."""
    upper = np.full(model.m_k + model.n * model.s, np.inf)
    for i in np.flatnonzero(force):
        upper[model.m_k + i * model.s : model.m_k + (i + 1) * model.s] = 0.0
    return np.zeros_like(upper), upper


def scaled_internal_force_rows(model: GraspModel) -> FloatArray:
    """(7, m_k + n s) float: the rows of problem (8)'s feasibility form, wrench rows scaled to a largest
    coefficient of 1, then b^T k (all ones)."""
    G = internal_force_columns(model)
    big = np.abs(G).max(axis=1, initial=0.0)
    G = G / np.where(big > 0.0, big, 1.0)[:, None]
    return np.vstack([G, np.ones((1, G.shape[1]))])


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
    """``decide_by_certificate`` on the columns ``keep`` (cols,) bool of the feasibility form's rows ``A``
    (``scaled_internal_force_rows``): OPTIMAL with x (cols,) a feasible point, INFEASIBLE, or None."""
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


def build_internal_force_lp(model: GraspModel, force: NDArray[np.bool_]) -> LinearProgram:
    """LP data of the feasibility form of problem (8) for mode mask ``force`` (n,) bool.

    Feasible <=> excessive internal force is possible for this combination.
    """
    rows = scaled_internal_force_rows(model)
    cols = rows.shape[1]
    A = sp.csc_matrix(rows)
    rhs = np.concatenate([np.zeros(6), [1.0]])
    lower, upper = internal_force_bounds(model, force)
    return LinearProgram(c=np.zeros(cols), A=A, row_lower=rhs, row_upper=rhs.copy(), col_lower=lower, col_upper=upper)
