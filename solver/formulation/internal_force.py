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
from numpy.typing import NDArray

from solver.formulation.lp import LinearProgram
from solver.mechanics.model import GraspModel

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
    """Return the rows (7, m_k + n s) float of problem (8)'s feasibility form.

    The wrench rows scaled to a largest coefficient of 1, then b^T k (all ones).
    """
    m_k = model.m_k
    out = np.empty((7, m_k + model.G_rob.shape[1]))
    G = out[:6]  # ``internal_force_columns`` written in place
    G[:, :m_k] = model.G_env
    G[:, m_k:] = model.G_rob
    big = np.abs(G).max(axis=1, initial=0.0)
    np.divide(G, np.where(big > 0.0, big, 1.0)[:, None], out=G)
    out[6] = 1.0
    return out


def build_internal_force_lp(model: GraspModel, force: NDArray[np.bool_]) -> LinearProgram:
    """LP data of the feasibility form of problem (8) for mode mask ``force`` (n,) bool.

    Feasible <=> excessive internal force is possible for this combination.
    """
    import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

    rows = scaled_internal_force_rows(model)
    cols = rows.shape[1]
    A = sp.csc_matrix(rows)
    rhs = np.concatenate([np.zeros(6), [1.0]])
    lower, upper = internal_force_bounds(model, force)
    return LinearProgram(c=np.zeros(cols), A=A, row_lower=rhs, row_upper=rhs.copy(), col_lower=lower, col_upper=upper)


__all__ = ["build_internal_force_lp", "internal_force_bounds", "internal_force_columns", "scaled_internal_force_rows"]
