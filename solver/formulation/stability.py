"""Problem (5): the stability value z with the commanded forces as variables.

For a combination of modes (A_force), with N sphere vertices l_j (eq. 9):

    maximize z
    s.t. z l_j = R^(1/2) (Q_known + W_env C_env k_env_j + W_rob C_rob k_rob_j)   j = 1..N
         N_rob^T C_rob k_rob_j <= f_max                                          (position fingers)
         N_rob^T A_force C_rob k_rob_j = f_com                                   (force fingers)
         k_env_j, k_rob_j >= 0                                                   (5)

One structure serves every combination, so the search changes bounds only:

- columns ``[z, f_com_1, ..., f_com_n, x_1, ..., x_N]`` with
  ``x_j = [k_env_j (m_k), k_rob_j (n s)]``;
- rows per vertex j: 6 wrench rows (each scaled by a positive constant, which
  leaves the solution set unchanged), then one row
  ``n_i^T C_rob_i k_rob_ij - f_com_i`` per finger;
- a force finger: ``0 <= f_com_i <= f_max_i`` and its rows ``= 0``;
  a position finger: ``f_com_i = 0`` and its rows ``<= f_max_i``.

z gets the bound ``z >= 0``.  This changes no optimum: the vertex set of
eq. (9) is symmetric (l is a vertex iff -l is), so z is feasible iff -z is,
and the feasible z form an interval [-a, a].  Without equilibrium (z = 0
infeasible) the LP is infeasible; the bound spares HiGHS a free column,
which made it end in "unknown" on such LPs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from solver.formulation.lp import LinearProgram
from solver.mechanics.model import GraspModel

if TYPE_CHECKING:
    import scipy.sparse as sp

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class StabilityLayout:
    """Where the variables of problem (5) sit in x.

    ``z`` index 0; ``f_com_i`` index ``1 + i``; block j starts at
    ``first + j * width`` with ``width = m_k + n s``.
    """

    m_k: int
    n: int
    s: int
    N: int

    @property
    def first(self) -> int:
        """The index of the first block column (after z and the n commands)."""
        return 1 + self.n

    @property
    def width(self) -> int:
        """The columns of one block: m_k + n s."""
        return self.m_k + self.n * self.s

    @property
    def rows_per_block(self) -> int:
        """The rows of one block: 6 wrench rows and one per finger."""
        return 6 + self.n

    def block(self, j: int) -> slice:
        """Slice of x holding [k_env_j, k_rob_j]."""
        start = self.first + j * self.width
        return slice(start, start + self.width)

    def blocks(self, x: FloatArray) -> FloatArray:
        """(N, width) float: every block of a solution x."""
        return x[self.first :].reshape(self.N, self.width)


def layout_of(model: GraspModel) -> StabilityLayout:
    """Return the layout of ``model``'s problem (5)."""
    return StabilityLayout(model.m_k, model.n, model.s, len(model.l))


def wrench_row_scale(model: GraspModel) -> FloatArray:
    """Return the wrench-row scale of problem (5), (6,) float.

    Each entry is 1 / the largest coefficient of its wrench row of R^(1/2) [G_env, G_rob] (or of the sphere's
    vertices l, when larger).
    """
    big = np.maximum(np.maximum.reduce(np.abs(model.R_half_G), axis=1, initial=0.0), _vertex_top(model.l))
    return np.asarray(1.0 / np.where(big > 0.0, big, 1.0))


_VERTEX_TOP: dict[int, tuple[FloatArray, FloatArray]] = {}


def _vertex_top(l: FloatArray) -> FloatArray:
    """(6,) float: max_j |l_j,r| per coordinate, kept per array of vertices (the same few every model uses)."""
    known = _VERTEX_TOP.get(id(l))
    if known is not None and known[0] is l:
        return known[1]
    top = np.abs(l).max(axis=0)
    if len(_VERTEX_TOP) > 16:
        _VERTEX_TOP.clear()
    _VERTEX_TOP[id(l)] = (l, top)  # (holding l: its id is not reused while it is here)
    return top


def stability_block(model: GraspModel, d: FloatArray | None = None) -> FloatArray:
    """(6 + n, m_k + n s) float: one vertex's rows [D R^(1/2) G_env, D R^(1/2) G_rob; 0, N_rob^T C_rob].

    D = diag(d), ``d``: ``wrench_row_scale(model)`` (computed when not given).
    """
    n, s, m_k = model.n, model.s, model.m_k
    B = np.zeros((6 + n, m_k + n * s))
    np.multiply((wrench_row_scale(model) if d is None else d)[:, None], model.R_half_G, out=B[:6])
    for i in range(n):
        B[6 + i, m_k + i * s : m_k + (i + 1) * s] = model.rob_edges_normal[i]
    return B


def stability_bounds(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(col_lower, col_upper, row_lower, row_upper) of problem (5) for mode mask ``force``.

    With ``f_com : (n,)`` [N] given, the force fingers' commands are fixed to it.
    """
    lay = layout_of(model)
    n, N = model.n, lay.N
    cols = lay.first + N * lay.width
    col_lower = np.zeros(cols)  # z >= 0: see the module docstring
    col_upper = np.full(cols, np.inf)
    col_upper[1 : 1 + n] = np.where(force, model.f_max, 0.0)
    if f_com is not None:
        fixed = np.where(force, np.nan_to_num(np.asarray(f_com, dtype=float)), 0.0)
        col_lower[1 : 1 + n] = fixed
        col_upper[1 : 1 + n] = fixed
    rhs_w = -wrench_row_scale(model) * (model.R_half @ model.Q_known)
    lo_b = np.concatenate([rhs_w, np.where(force, 0.0, -np.inf)])
    hi_b = np.concatenate([rhs_w, np.where(force, 0.0, model.f_max)])
    return col_lower, col_upper, np.tile(lo_b, N), np.tile(hi_b, N)


def stability_matrix(model: GraspModel) -> sp.csc_matrix:
    """Return the constraint matrix of problem (5), assembled column by column in numpy."""
    import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

    lay = layout_of(model)
    n, N, rb, w = model.n, lay.N, lay.rows_per_block, lay.width
    B = stability_block(model)
    d = wrench_row_scale(model)
    Bn = B != 0.0
    nnz_col = Bn.sum(axis=0)  # (w,)
    rows_in_block = np.nonzero(Bn.T)[1]  # column-major row indices, length nnz(B)
    vals_in_block = B.T[Bn.T]
    # z column: -d_r l_j,r in wrench row r of block j
    z_rows = (np.arange(N)[:, None] * rb + np.arange(6)[None, :]).reshape(-1)
    z_vals = (-model.l * d[None, :]).reshape(-1)
    keep = z_vals != 0.0
    z_rows, z_vals = z_rows[keep], z_vals[keep]
    # f_com_i column: -1 in finger row i of every block
    f_rows = [np.arange(N) * rb + 6 + i for i in range(n)]
    # block columns
    nnzB = len(rows_in_block)
    blk_rows = (np.tile(rows_in_block, N) + np.repeat(np.arange(N) * rb, nnzB)).astype(np.int64)
    blk_vals = np.tile(vals_in_block, N)
    indices = np.concatenate([z_rows, *f_rows, blk_rows]).astype(np.int32)
    data = np.concatenate([z_vals, *[-np.ones(N)] * n, blk_vals])
    counts = np.concatenate([[len(z_rows)], np.full(n, N), np.tile(nnz_col, N)])
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    return sp.csc_matrix((data, indices, indptr), shape=(N * rb, lay.first + N * w))


def build_stability_lp(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None
) -> tuple[LinearProgram, StabilityLayout]:
    """LP data of problem (5) for mode mask ``force`` (n,) bool.

    With ``f_com : (n,) float`` [N] given, the commanded forces of the force
    fingers are fixed to it instead of being variables (z at a given f_com).
    """
    lay = layout_of(model)
    A = stability_matrix(model)
    col_lower, col_upper, row_lower, row_upper = stability_bounds(model, force, f_com)
    cost = np.zeros(A.shape[1])
    cost[0] = 1.0
    lp = LinearProgram(
        c=cost,
        A=A,
        row_lower=row_lower,
        row_upper=row_upper,
        col_lower=col_lower,
        col_upper=col_upper,
        maximize=True,
    )
    return lp, lay


__all__ = [
    "StabilityLayout",
    "build_stability_lp",
    "layout_of",
    "stability_block",
    "stability_bounds",
    "stability_matrix",
    "wrench_row_scale",
]
