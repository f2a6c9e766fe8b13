"""The reference method: the paper's two LPs built densely, as the paper writes them, and solved directly.

Every LP is built from scratch for every combination with dense numpy (``dense_internal_force_lp``,
``dense_stability_lp``: LP data, testable without a solver) and solved by ``highs.solve_dense``; problem
(8) is decided combination by combination in search order (``admissibility.InOrder``); nothing is kept
between combinations and nothing is started warm.  Where HiGHS ends a problem (5) without deciding it, a
Farkas certificate of no equilibrium (``equilibrium.no_equilibrium``) answers "infeasible" when it can.
This is the readable paper, and the yardstick that the ``fast`` method (``solver.exact.fast``) is tested
and benchmarked against: both implement ``formulation.method.Method``.
``solver.plan(scenario, method="reference")`` runs the search with it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.formulation.admissibility import InOrder
from solver.formulation.checks import check_internal_force
from solver.formulation.equilibrium import no_equilibrium
from solver.formulation.lp import DenseLP, LPResult, LPStatus
from solver.formulation.method import Stability, checked, stability_of
from solver.formulation.stability import layout_of
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def dense_internal_force_lp(model: GraspModel, force: BoolArray) -> DenseLP:
    """Problem (8) for mode mask ``force`` (n,) bool, in its feasibility form.

    (8) maximises b_env^T k_env + b_rob^T k_rob  s.t.  W_env C_env k_env + W_rob A_pos C_rob k_rob = 0,
    k >= 0; its feasible set is a cone, so it is unbounded (excessive internal force possible) exactly
    when  W_env C_env k_env + W_rob A_pos C_rob k_rob = 0,  b^T k = 1,  k >= 0  has a solution.
    Columns ``[k_env (m_k), k_rob (n s)]``; A_pos (3n, 3n) = diag(1 for a position finger's three rows,
    0 for a force finger's), b = [1 (m_k), a_pos_i per finger edge (n s)].  Rows: the six wrench rows,
    then b^T k = 1.  A force finger's coefficients, zero columns here, are bounded to 0 (they are no part
    of (8), and the point returned is then an internal force as it stands).
    """
    a_pos = np.where(force, 0.0, 1.0)  # (n,)
    A_pos = np.diag(np.repeat(a_pos, 3))
    wrench = np.hstack([model.W_env @ model.C_env, model.W_rob @ A_pos @ model.C_rob])  # (6, m_k + n s)
    b = np.concatenate([np.ones(model.m_k), np.repeat(a_pos, model.s)])
    cols = wrench.shape[1]
    return DenseLP(
        c=np.zeros(cols),
        A_ub=np.zeros((0, cols)),
        b_ub=np.zeros(0),
        A_eq=np.vstack([wrench, b[None, :]]),
        b_eq=np.concatenate([np.zeros(6), [1.0]]),
        lower=np.zeros(cols),
        upper=np.concatenate([np.full(model.m_k, np.inf), np.repeat(np.where(force, 0.0, np.inf), model.s)]),
    )


def dense_stability_lp(model: GraspModel, force: BoolArray, f_com: FloatArray | None = None) -> DenseLP:
    """Problem (5) for mode mask ``force`` (n,) bool, every vertex block l_1..l_N of eq. (9) in one LP.

    Columns ``x = [z, f_com (n), k_1 .. k_N]`` with k_j = [k_env_j (m_k), k_rob_j (n s)] (the
    ``StabilityLayout``); minimises -z.  Per vertex j:

    - R^(1/2) (W_env C_env k_env_j + W_rob C_rob k_rob_j) - z l_j = -R^(1/2) Q_known   (6 rows, =)
    - N_rob^T C_rob k_rob_j <= f_max for a position finger (its normal force within its limit),
    - N_rob^T C_rob k_rob_j - f_com_i = 0 for a force finger (it pushes with its command),

    z free, 0 <= f_com_i <= f_max_i for a force finger (fixed to ``f_com[i]`` [N] when given; which also
    keeps that finger within f_max), f_com_i = 0 for a position finger, k >= 0.
    """
    n, s, m_k, N = model.n, model.s, model.m_k, len(model.l)
    w = m_k + n * s
    cols = 1 + n + N * w
    G = model.R_half @ np.hstack([model.W_env @ model.C_env, model.W_rob @ model.C_rob])  # (6, w)
    NC = model.N_rob.T @ model.C_rob  # (n, n s): each finger's normal force
    eq_rows, eq_rhs, ub_rows, ub_rhs = [], [], [], []
    for j in range(N):
        first = 1 + n + j * w
        rows = np.zeros((6, cols))
        rows[:, 0] = -model.l[j]
        rows[:, first : first + w] = G
        eq_rows.append(rows)
        eq_rhs.append(-model.R_half @ model.Q_known)
        for i in range(n):
            row = np.zeros((1, cols))
            row[0, first + m_k : first + w] = NC[i]
            if force[i]:
                row[0, 1 + i] = -1.0
                eq_rows.append(row)
                eq_rhs.append(np.zeros(1))
            else:
                ub_rows.append(row)
                ub_rhs.append(model.f_max[i : i + 1])
    c = np.zeros(cols)
    c[0] = -1.0
    lower, upper = np.zeros(cols), np.full(cols, np.inf)
    lower[0] = -np.inf
    commands = np.nan_to_num(np.asarray(f_com, dtype=float)) if f_com is not None else None
    lower[1 : 1 + n] = np.where(force, 0.0 if commands is None else commands, 0.0)
    upper[1 : 1 + n] = np.where(force, model.f_max if commands is None else commands, 0.0)
    return DenseLP(
        c=c,
        A_ub=np.vstack(ub_rows) if ub_rows else np.zeros((0, cols)),
        b_ub=np.concatenate(ub_rhs) if ub_rhs else np.zeros(0),
        A_eq=np.vstack(eq_rows),
        b_eq=np.concatenate(eq_rhs),
        lower=lower,
        upper=upper,
    )


class ReferenceMethod:
    """``formulation.method.Method`` by the dense LPs: every combination built and solved on its own.

    ``warm`` is accepted for the one signature of the method table and not used: the reference keeps
    nothing between LPs.
    """

    name = "reference"

    def __init__(self, model: GraspModel, tol: Tolerances = DEFAULT, warm: object = None) -> None:
        self.model, self.tol = model, tol
        self.layout = layout_of(model)
        self.handed_on = 0

    def internal_force(self, force: BoolArray) -> LPResult:
        """Problem (8): OPTIMAL (feasible) means excessive internal force is possible."""
        lp = dense_internal_force_lp(self.model, force)
        res = checked(highs.solve_dense(lp, self.tol), lp.shape)
        if res.ok and self.tol.strict:
            check_internal_force(self.model, force, res.x, self.tol)
        return res

    def admissibility(self) -> InOrder:
        """Return the paper's walk: problem (8) of each combination in search order, by its own LP."""
        return InOrder(self.model.n, self.internal_force)

    def solve_many(
        self, forces: Sequence[BoolArray], f_coms: Sequence[FloatArray | None] | None = None
    ) -> list[Stability]:
        """Problem (5) for each mask, one dense LP each."""
        given = list(f_coms) if f_coms is not None else [None] * len(forces)
        return [self._stability(np.asarray(force, dtype=bool), f_com) for force, f_com in zip(forces, given)]

    def _stability(self, force: BoolArray, f_com: FloatArray | None) -> Stability:
        lp = dense_stability_lp(self.model, force, f_com)
        res = highs.solve_dense(lp, self.tol)
        if res.status is LPStatus.ERROR and no_equilibrium(self.model, force, f_com, self.tol):
            # HiGHS could not decide, and a Farkas certificate shows there is no equilibrium at all
            res = LPResult(
                LPStatus.INFEASIBLE,
                np.zeros(0),
                float("nan"),
                res.iterations,
                res.seconds,
                "no equilibrium (Farkas certificate)",
            )
        return stability_of(self.model, force, checked(res, lp.shape), self.layout, self.tol)


__all__ = ["ReferenceMethod", "dense_internal_force_lp", "dense_stability_lp"]
