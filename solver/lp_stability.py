"""Problem (5): the stability value z with the commanded forces as variables.

For a combination of modes (A_force), with N sphere vertices l_j (eq. 9):

    maximize z
    s.t. z l_j = R^(1/2) (Q_known + W_env C_env k_env_j + W_rob C_rob k_rob_j)   j = 1..N
         N_rob^T C_rob k_rob_j <= f_max                                          (position fingers)
         N_rob^T A_force C_rob k_rob_j = f_com                                   (force fingers)
         k_env_j, k_rob_j >= 0                                                   (5)

Columns: ``[z, f_com_i (force fingers, 0 <= f_com_i <= f_max_i), x_1, ..., x_N]``
with ``x_j = [k_env_j (m_k), k_rob_j (n s)]``.
Rows per vertex j: 6 wrench rows, then one normal-force row per finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .lp import LinearProgram
from .model import GraspModel

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class StabilityLayout:
    """Where the variables of problem (5) sit in x.

    ``z`` index 0; ``f_com`` indices ``1 .. 1 + n_force``; block j starts at
    ``first + j * width`` with ``width = m_k + n s``.
    """

    n_force: int
    m_k: int
    n: int
    s: int
    N: int

    @property
    def first(self) -> int:
        return 1 + self.n_force

    @property
    def width(self) -> int:
        return self.m_k + self.n * self.s

    def block(self, j: int) -> slice:
        """Slice of x holding [k_env_j, k_rob_j]."""
        start = self.first + j * self.width
        return slice(start, start + self.width)


def stability_block(model: GraspModel) -> FloatArray:
    """(6 + n, m_k + n s) float: one vertex's rows [R^(1/2) G_env, R^(1/2) G_rob; 0, N_rob^T C_rob]."""
    n, s, m_k = model.n, model.s, model.m_k
    top = model.R_half @ np.hstack([model.G_env, model.G_rob])
    bottom = np.zeros((n, m_k + n * s))
    for i in range(n):
        bottom[i, m_k + i * s : m_k + (i + 1) * s] = model.rob_edges_normal[i]
    return np.vstack([top, bottom])


def build_stability_lp(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None
) -> tuple[LinearProgram, StabilityLayout]:
    """LP data of problem (5) for mode mask ``force`` (n,) bool.

    With ``f_com : (n,) float`` [N] given, the commanded forces of the force
    fingers are fixed to it instead of being variables (z at a given f_com).
    """
    n, N = model.n, len(model.l)
    force_idx = np.flatnonzero(force)
    lay = StabilityLayout(len(force_idx), model.m_k, n, model.s, N)
    B = sp.coo_matrix(stability_block(model))
    rows_b = 6 + n
    # Block diagonal part: kron(I_N, B) shifted right by `first` columns.
    blocks = sp.kron(sp.identity(N, format="coo"), B, format="coo")
    r = [blocks.row]
    c = [blocks.col + lay.first]
    v = [blocks.data]
    # z column: -l_j in the 6 wrench rows of block j.
    jj = np.repeat(np.arange(N), 6)
    r.append(jj * rows_b + np.tile(np.arange(6), N))
    c.append(np.zeros(6 * N, dtype=np.int64))
    v.append(-model.l.reshape(-1))
    # f_com columns: -1 in the normal-force row of each force finger, every block.
    for q, i in enumerate(force_idx):
        r.append(np.arange(N) * rows_b + 6 + i)
        c.append(np.full(N, 1 + q, dtype=np.int64))
        v.append(-np.ones(N))
    cols = lay.first + N * lay.width
    A = sp.csc_matrix(
        (np.concatenate(v), (np.concatenate(r), np.concatenate(c))), shape=(N * rows_b, cols)
    )
    rhs_w = -model.R_half @ model.Q_known
    lo_b = np.concatenate([rhs_w, np.where(force, 0.0, -np.inf)])
    hi_b = np.concatenate([rhs_w, np.where(force, 0.0, model.f_max)])
    col_lower = np.zeros(cols)
    col_upper = np.full(cols, np.inf)
    col_lower[0] = -np.inf
    col_upper[1 : lay.first] = model.f_max[force_idx]
    if f_com is not None:
        fixed = np.asarray(f_com, dtype=float)[force_idx]
        col_lower[1 : lay.first] = fixed
        col_upper[1 : lay.first] = fixed
    cost = np.zeros(cols)
    cost[0] = 1.0
    lp = LinearProgram(
        c=cost,
        A=A,
        row_lower=np.tile(lo_b, N),
        row_upper=np.tile(hi_b, N),
        col_lower=col_lower,
        col_upper=col_upper,
        maximize=True,
    )
    return lp, lay
