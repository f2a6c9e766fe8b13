"""The vertex blocks of problem (5) one at a time: what the fast method's checks and relaxations build on.

Problem (5) (``formulation.stability``) holds one block of rows and columns per sphere vertex l_j of
eq. (9); every block is the same system ``B k = b_j``, k >= 0, with only its right-hand side moving with
l_j, z and f_com.  The fast method works block by block:

- ``block_generators`` (B with a slack column per position finger) and ``block_rhs`` (b_j): the system
  the block checks (``block_simplex``), cutting planes (``cutting_plane``) and certificates
  (``certifier``) solve;
- ``relaxation_start``, ``block_pattern`` and ``vertex_blocks``: problem (5) without blocks, and the LP
  data of the blocks that constraint generation (``vertex_generation``) appends to it;
- ``finger_row_bounds`` and ``command_bounds``: the bounds a mode mask sets on a block's finger rows and
  on the f_com columns.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from solver.formulation.lp import LinearProgram, LPAppend
from solver.formulation.stability import stability_block, wrench_row_scale
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT

if TYPE_CHECKING:
    import scipy.sparse as sp

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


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
    model: GraspModel,
    force: NDArray[np.bool_],
    z: float,
    f_com: FloatArray,
    d: FloatArray,
    vertices: IntArray | None = None,
) -> FloatArray:
    """(len(vertices), 6 + n) float: b_j of each vertex block at (z, f_com); ``vertices`` None: every block."""
    l = model.l if vertices is None else model.l[vertices]  # (every block: without a copy of the vertices)
    out = np.empty((len(l), 6 + model.n))
    np.multiply(l, d * z, out=out[:, :6])
    out[:, :6] -= d * (model.R_half @ model.Q_known)
    out[:, 6:] = np.where(force, f_com, model.f_max)
    return out


@functools.lru_cache(maxsize=64)
def _no_rows(cols: int) -> sp.csc_matrix:
    """Return an empty (0, cols) matrix, shared: scipy's constructor is slow next to a small LP's set-up.

    Nobody edits it.
    """
    import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

    return sp.csc_matrix((0, cols))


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
    """Return the shared data of the vertex blocks.

    Coefficients below ``noise`` times the largest are dropped (as ``LinearProgram.cleaned`` does for the whole
    problem).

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


__all__ = [
    "BlockPattern",
    "block_generators",
    "block_pattern",
    "block_rhs",
    "command_bounds",
    "finger_row_bounds",
    "relaxation_start",
    "vertex_blocks",
]
