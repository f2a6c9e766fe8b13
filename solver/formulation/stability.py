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

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.formulation.lp import LinearProgram, LPAppend
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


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
        return 1 + self.n

    @property
    def width(self) -> int:
        return self.m_k + self.n * self.s

    @property
    def rows_per_block(self) -> int:
        return 6 + self.n

    def block(self, j: int) -> slice:
        """Slice of x holding [k_env_j, k_rob_j]."""
        start = self.first + j * self.width
        return slice(start, start + self.width)

    def blocks(self, x: FloatArray) -> FloatArray:
        """(N, width) float: every block of a solution x."""
        return x[self.first :].reshape(self.N, self.width)


def layout_of(model: GraspModel) -> StabilityLayout:
    return StabilityLayout(model.m_k, model.n, model.s, len(model.l))


def wrench_row_scale(model: GraspModel) -> FloatArray:
    """(6,) float: 1 / largest coefficient of each wrench row of R^(1/2) [G_env, G_rob] (or of the sphere's
    vertices l, when larger)."""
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
    """The constraint matrix of problem (5), assembled column by column in numpy."""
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


def finger_row_bounds(model: GraspModel, force: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """(lower, upper) (n,) of one block's finger rows: ``= 0`` (force finger) or ``<= f_max`` (position)."""
    return np.where(force, 0.0, -np.inf), np.where(force, 0.0, model.f_max)


def command_bounds(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """(lower, upper) (n,) [N] of the f_com columns: ``[0, f_max]`` (force), ``0`` (position), or fixed."""
    if f_com is not None:
        fixed = np.where(force, np.nan_to_num(np.asarray(f_com, dtype=float)), 0.0)
        return fixed, fixed.copy()
    return np.zeros(model.n), np.where(force, model.f_max, 0.0)


def block_generators(
    model: GraspModel, force: NDArray[np.bool_], d: FloatArray, block: FloatArray | None = None
) -> FloatArray:
    """(6 + n, m_k + n s + n_pos) float: one block's matrix B plus a slack column per position finger.

    ``d`` (6,) is the wrench-row scale of the LP the blocks belong to; ``block``:
    ``stability_block(model)`` if already computed (its wrench rows are scaled by
    ``wrench_row_scale(model)``, which must be ``d``).
    """
    n = model.n
    if block is None:
        B = stability_block(model, d)
    else:
        B = block
    position = (~force).nonzero()[0]
    out = np.zeros((6 + n, B.shape[1] + len(position)))
    out[:, : B.shape[1]] = B
    out[6 + position, B.shape[1] + np.arange(len(position))] = 1.0  # slack of each position finger's row
    return out


def block_rhs(
    model: GraspModel, force: NDArray[np.bool_], z: float, f_com: FloatArray, d: FloatArray, vertices: IntArray
) -> FloatArray:
    """(len(vertices), 6 + n) float: b_j of each vertex block at (z, f_com)."""
    out = np.empty((len(vertices), 6 + model.n))
    np.multiply(model.l[vertices], d * z, out=out[:, :6])
    out[:, :6] -= d * (model.R_half @ model.Q_known)
    out[:, 6:] = np.where(force, f_com, model.f_max)
    return out


@functools.lru_cache(maxsize=64)
def _no_rows(cols: int) -> sp.csc_matrix:
    """An empty (0, cols) matrix, shared (scipy takes tens of microseconds to build one; nobody edits it)."""
    return sp.csc_matrix((0, cols))


def relaxation_start(model: GraspModel, force: NDArray[np.bool_]) -> LinearProgram:
    """Problem (5) without any vertex block: the columns ``[z, f_com_1..n]`` and no rows.

    ``vertex_blocks`` appends the blocks of the vertices that the constraint
    generation of ``vertex_generation`` takes in.
    """
    n = model.n
    lo_f, hi_f = command_bounds(model, force)
    cost = np.zeros(1 + n)
    cost[0] = 1.0
    return LinearProgram(
        c=cost,
        A=_no_rows(1 + n),
        row_lower=np.zeros(0),
        row_upper=np.zeros(0),
        col_lower=np.concatenate([[0.0], lo_f]),
        col_upper=np.concatenate([[np.inf], hi_f]),
        maximize=True,
    )


@dataclass(frozen=True, eq=False)
class BlockPattern:
    """What every vertex block of one model shares (computed once per model, see ``block_pattern``).

    ``rhs_w`` (6,) the wrench rows' right-hand side.  Rows: each row of a
    block has at most one entry in the shared columns, in column
    ``row_column`` (rows_per_block,) (0 = z for a wrench row, 1 + i = f_com_i
    for finger row i), with value ``row_value`` (N, rows_per_block) of each
    vertex (-d_r l_jr, or -1; 0 where there is none).  Columns, CSC arrays of
    the blocks of vertices 0..N-1 stacked (the first k blocks are any k
    blocks, moved down by ``first_row``): ``col_index`` (rows within the
    stack), ``col_starts``, ``col_value``; ``nnz`` entries per block.
    All arrays are read-only.
    """

    n: int
    rows_per_block: int
    width: int
    nnz: int
    rhs_w: FloatArray
    row_column: NDArray[np.int32]
    row_value: FloatArray
    col_index: NDArray[np.int32]
    col_starts: NDArray[np.int32]
    col_value: FloatArray


def block_pattern(
    model: GraspModel, noise: float = DEFAULT.matrix_noise, d: FloatArray | None = None, block: FloatArray | None = None
) -> BlockPattern:
    """The shared data of the vertex blocks; coefficients below ``noise`` times the largest are dropped
    (as ``LinearProgram.cleaned`` does for the whole problem).

    ``d``, ``block``: ``wrench_row_scale(model)`` and ``stability_block(model, d)`` if already computed.
    """
    d = wrench_row_scale(model) if d is None else d
    B = stability_block(model, d) if block is None else block.copy()
    n, N = model.n, len(model.l)
    rb = 6 + n
    z_coef = -model.l * d[None, :]
    big = max(float(np.abs(B).max(initial=0.0)), float(np.abs(z_coef).max(initial=0.0)), 1.0)
    B[np.abs(B) <= noise * big] = 0.0
    z_coef[np.abs(z_coef) <= noise * big] = 0.0
    row_value = np.hstack([z_coef, np.full((N, n), -1.0)])
    Bn = B != 0.0
    rows_in_block = np.nonzero(Bn.T)[1]
    nnz = len(rows_in_block)
    col_index = (np.tile(rows_in_block, N) + np.repeat(np.arange(N) * rb, nnz)).astype(np.int32)
    col_starts = np.concatenate([[0], np.cumsum(np.tile(Bn.sum(axis=0), N))[:-1]]).astype(np.int32)
    out = BlockPattern(
        n=n,
        rows_per_block=rb,
        width=int(B.shape[1]),
        nnz=nnz,
        rhs_w=-d * (model.R_half @ model.Q_known),
        row_column=np.concatenate([np.zeros(6), 1 + np.arange(n)]).astype(np.int32),
        row_value=row_value,
        col_index=col_index,
        col_starts=col_starts,
        col_value=np.tile(B.T[Bn.T], N),
    )
    for a in (out.rhs_w, out.row_column, out.row_value, out.col_index, out.col_starts, out.col_value):
        a.flags.writeable = False
    return out


def vertex_blocks(
    model: GraspModel,
    vertices: NDArray[np.int64],
    force: NDArray[np.bool_],
    first_row: int,
    noise: float = DEFAULT.matrix_noise,
    pattern: BlockPattern | None = None,
) -> LPAppend:
    """LP data of the blocks of ``vertices`` (k,) for mode mask ``force``, rows from ``first_row`` on.

    The new rows (``rows_per_block`` per vertex, in the order of ``vertices``)
    have entries in the shared columns ``[z, f_com]`` and in the new block
    columns; together exactly those vertices' rows and columns of
    ``stability_matrix``.

    ``pattern``: ``block_pattern(model, noise)`` if already computed.
    """
    pat = pattern if pattern is not None else block_pattern(model, noise)
    vertices = np.asarray(vertices, dtype=np.int64)
    k = len(vertices)
    lo_f, hi_f = finger_row_bounds(model, force)
    # rows: at most one entry each, in column pat.row_column
    vals = pat.row_value[vertices].reshape(-1)
    nz = vals != 0.0
    row_index = np.tile(pat.row_column, k)[nz]
    row_starts = np.zeros(k * pat.rows_per_block, dtype=np.int32)
    np.cumsum(nz[:-1], out=row_starts[1:])
    # columns: the first k blocks of the stack are the same as any k blocks, moved down to first_row
    m = k * pat.nnz
    width = k * pat.width
    return LPAppend(
        first_row=first_row,
        row_lower=np.tile(np.concatenate([pat.rhs_w, lo_f]), k),
        row_upper=np.tile(np.concatenate([pat.rhs_w, hi_f]), k),
        row_starts=row_starts,
        row_index=row_index,
        row_value=vals[nz],
        col_lower=np.zeros(width),
        col_upper=np.full(width, np.inf),
        col_starts=pat.col_starts[:width],
        col_index=pat.col_index[:m] + np.int32(first_row),
        col_value=pat.col_value[:m],
    )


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


def no_equilibrium(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None, tol: Tolerances = DEFAULT
) -> bool:
    """True when a Farkas certificate shows that problem (5) is infeasible (no equilibrium at z = 0).

    z = 0 is feasible whenever any z is (the feasible z form an interval
    [-a, a], see the module docstring), and at z = 0 every vertex block is the
    same system: k >= 0, the force fingers' commands f_i in [0, f_max_i]
    (or fixed to ``f_com``), A x = b.  NNLS gives the residual y = b - A x*;
    with u = y / |y|, the problem is infeasible when |y| > ``tol.farkas``
    max(1, |b|_inf) and A^T u <= ``tol.support`` max|A|: then u^T b = |y|
    while u^T A x <= 1e-12 max|A| sum(x), so every solution would need
    coefficients summing to 1e6 times the problem's largest value.  Used when
    HiGHS cannot decide a problem (5): a definite answer where there is one,
    never a guess.
    """
    d = wrench_row_scale(model)
    B = block_generators(model, force, d)
    rows = B.shape[0]
    fi = np.flatnonzero(force) if f_com is None else np.zeros(0, dtype=np.int64)
    q = len(fi)
    A = np.zeros((rows + q, B.shape[1] + 2 * q))
    A[:rows, : B.shape[1]] = B
    for c, i in enumerate(fi):
        A[6 + i, B.shape[1] + c] = -1.0  # n_i^T C_i k_i - f_i = 0
        A[rows + c, B.shape[1] + c] = 1.0  # f_i + t_i = f_max_i
        A[rows + c, B.shape[1] + q + c] = 1.0
    fingers = np.where(force, 0.0 if f_com is None else np.nan_to_num(np.asarray(f_com, dtype=float)), model.f_max)
    b = np.concatenate([-d * (model.R_half @ model.Q_known), fingers, model.f_max[fi]])
    if A.shape[1] == 0:
        return bool(np.abs(b).max(initial=0.0) > 0.0)
    try:
        x, r = nnls(A, b, maxiter=50 * A.shape[1])
    except RuntimeError:
        return False
    if not r > tol.farkas * max(float(np.abs(b).max(initial=0.0)), 1.0):
        return False
    u = (b - A @ x) / r
    big = max(float(np.abs(A).max(initial=0.0)), 1.0)
    # u^T b = r at the NNLS optimum (its residual is orthogonal to A x*); half of it: a sign test robust to rounding
    return float((A.T @ u).max(initial=0.0)) <= tol.support * big and float(u @ b) > 0.5 * r
