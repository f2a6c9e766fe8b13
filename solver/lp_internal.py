"""Problem (8): can excessive internal force build up?  Built as LP data.

The paper asks whether

    maximize  b_env^T k_env + b_rob^T k_rob
    s.t.      W_env C_env k_env + W_rob A_pos C_rob k_rob = 0,  k >= 0      (8)

is unbounded.  Its feasible set is a cone, so it is unbounded exactly when the
*feasibility* problem

    k >= 0,   W_env C_env k_env + W_rob A_pos C_rob k_rob = 0,   b^T k = 1

has a solution.  We pose that feasibility problem (objective 0), so the solver
never has to tell "unbounded" from "infeasible": FEASIBLE means excessive
internal force is possible.  Force-controlled fingers drop out (A_pos zeroes
their columns and b_rob_i = 0), so only position fingers get columns.

Columns: ``[k_env (m_k), k_rob_i (s) for each position finger i]``.
Rows: 6 wrench rows (moment rows divided by the object's extent), 1 row b^T k = 1.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .lp import LinearProgram
from .model import GraspModel


def internal_force_columns(model: GraspModel, force: NDArray[np.bool_]) -> NDArray[np.float64]:
    """(6, m_k + n_pos s) float: [W_env C_env, W_rob_i C_rob_i for position fingers i]."""
    blocks = [model.G_env] + [model.G_finger(i) for i in range(model.n) if not force[i]]
    return np.hstack(blocks)


def build_internal_force_lp(model: GraspModel, force: NDArray[np.bool_]) -> LinearProgram:
    """LP data of the feasibility form of problem (8) for mode mask ``force`` (n,) bool.

    Feasible <=> excessive internal force is possible for this combination.
    """
    G = internal_force_columns(model, force).copy()
    G[3:, :] /= model.length  # moment rows in newtons, like the force rows
    cols = G.shape[1]
    A = sp.csc_matrix(np.vstack([G, np.ones((1, cols))]))
    rhs = np.concatenate([np.zeros(6), [1.0]])
    return LinearProgram(
        c=np.zeros(cols),
        A=A,
        row_lower=rhs,
        row_upper=rhs.copy(),
        col_lower=np.zeros(cols),
        col_upper=np.full(cols, np.inf),
    )
