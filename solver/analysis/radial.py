"""The radial function of the resisted-disturbance set at fixed commands, built as LP data.

For a combination (``force`` (n,) bool) and commands ``f_com`` (n,) [N], the
set of wrenches the contacts can hold against, in the norm of eq. (6), is

    S(f_com) = { R^(1/2) (Q_known + W_env C_env k_env + W_rob C_rob k_rob) :
                 k >= 0, N_rob^T C_rob k_rob <= f_max (position), = f_com (force) }

and problem (5) at fixed commands asks for the largest z with z l_j in S for
every vertex l_j.  With the commands fixed the vertices no longer share a
variable, so one LP gives, for many unit directions u_j at once, the radial
value

    t_j = max { t : t u_j in S(f_com) }          (capped at ``cap``)

by maximising sum_j t_j over independent blocks: columns
``[t_1 .. t_N, k_1 .. k_N]`` with ``k_j = [k_env_j, k_rob_j]``; rows per
direction j: the 6 (scaled) wrench rows ``D R^(1/2) G k_j - t_j D u_j = -D
R^(1/2) Q_known``, then one row ``n_i^T C_rob_i k_rob_ij`` per finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.formulation.lp import LinearProgram
from solver.formulation.stability import stability_block
from solver.mechanics.model import GraspModel

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class RadialLayout:
    """Where the variables of the radial LP sit: ``t_j`` at column j, block j from ``N + j * width``."""

    N: int
    width: int

    def block(self, x: FloatArray, j: int) -> FloatArray:
        """Return vertex j's block of coefficients in a solution ``x``."""
        start = self.N + j * self.width
        return x[start : start + self.width]


def direction_scale(model: GraspModel, U: FloatArray) -> FloatArray:
    """(6,) float: 1 / largest coefficient of each wrench row of [R^(1/2) G, U^T] (rows scaled to 1)."""
    big = np.maximum(np.abs(model.R_half_G).max(axis=1, initial=0.0), np.abs(U).max(axis=0, initial=0.0))
    return 1.0 / np.where(big > 0.0, big, 1.0)


def build_radial_lp(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray, U: FloatArray, cap: float
) -> tuple[LinearProgram, RadialLayout]:
    """LP data of the radial values of ``U`` (N, 6) unit directions at fixed ``f_com`` (n,) [N].

    Maximise sum_j t_j, 0 <= t_j <= ``cap`` (a direction in which S is unbounded
    gets ``cap``; any point of S serves the bounds built on these values).
    """
    import scipy.sparse as sp  # here: a plan that never asks for radial values never loads it (a slow import)

    N = len(U)
    d = direction_scale(model, U)
    B = sp.csr_matrix(stability_block(model, d))  # (6 + n, w)
    rb, w = B.shape
    blocks = sp.kron(sp.identity(N, format="csr"), B, format="csc")
    t_rows = (np.arange(N)[:, None] * rb + np.arange(6)[None, :]).reshape(-1)
    t_cols = np.repeat(np.arange(N), 6)
    t_vals = (-U * d[None, :]).reshape(-1)
    T = sp.csc_matrix((t_vals, (t_rows, t_cols)), shape=(N * rb, N))
    A = sp.hstack([T, blocks], format="csc")
    rhs_w = -d * (model.R_half @ model.Q_known)
    f = np.nan_to_num(np.asarray(f_com, dtype=float))
    lo_f = np.where(force, f, -np.inf)
    hi_f = np.where(force, f, model.f_max)
    row_lower = np.tile(np.concatenate([rhs_w, lo_f]), N)
    row_upper = np.tile(np.concatenate([rhs_w, hi_f]), N)
    cols = N + N * w
    c = np.zeros(cols)
    c[:N] = 1.0
    col_upper = np.full(cols, np.inf)
    col_upper[:N] = cap
    lp = LinearProgram(
        c=c, A=A, row_lower=row_lower, row_upper=row_upper, col_lower=np.zeros(cols), col_upper=col_upper, maximize=True
    )
    return lp, RadialLayout(N, w)


def held_wrench(model: GraspModel, k: FloatArray) -> FloatArray:
    """(6,) float: R^(1/2) (Q_known + G k), the point of S that the coefficients ``k`` reach."""
    return model.R_half @ model.Q_known + model.R_half_G @ k


def sphere_directions(model: GraspModel) -> FloatArray:
    """(76, 6) float: the paper's eq. (9) vertices scaled to unit length."""
    return model.l / np.linalg.norm(model.l, axis=1)[:, None]
