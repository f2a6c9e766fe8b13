"""Whether problem (5) has no equilibrium at all: a Farkas certificate, for when HiGHS cannot decide.

z = 0 is feasible in problem (5) whenever any z is (the feasible z form an interval [-a, a], see
``formulation.stability``), and at z = 0 every vertex block is the same system.  So problem (5) is
infeasible exactly when one block's system at z = 0 is; ``no_equilibrium`` proves that with a Farkas
vector from non-negative least squares, or answers False.  The reference method (and the fast method's
constraint generation) give this answer where HiGHS ends without deciding an LP (5): a definite answer
where there is one, never a guess.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from solver.formulation.stability import stability_block, wrench_row_scale
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def block_at_rest(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Build one vertex block's system at z = 0 in standard form: ``(A, b)`` with ``A x = b``, x >= 0.

    Columns: the block's coefficients ``[k_env (m_k), k_rob (n s)]``, a slack per position finger (its
    normal force within f_max), then for each force finger with a free command its f_i and the slack t_i
    of ``f_i + t_i = f_max_i``.  Rows: the 6 wrench rows (scaled as in problem (5)), one per finger
    (``n_i^T C_i k_i + slack = f_max_i`` or ``n_i^T C_i k_i - f_i = 0``; ``= f_com_i`` with ``f_com``
    given), then one per free command.
    """
    d = wrench_row_scale(model)
    B = stability_block(model, d)  # (6 + n, m_k + n s)
    rows, w = B.shape
    position = np.flatnonzero(~force)
    free = np.flatnonzero(force) if f_com is None else np.zeros(0, dtype=np.int64)
    p, q = len(position), len(free)
    A = np.zeros((rows + q, w + p + 2 * q))
    A[:rows, :w] = B
    A[6 + position, w + np.arange(p)] = 1.0
    for c, i in enumerate(free):
        A[6 + i, w + p + c] = -1.0  # n_i^T C_i k_i - f_i = 0
        A[rows + c, w + p + c] = 1.0  # f_i + t_i = f_max_i
        A[rows + c, w + p + q + c] = 1.0
    fingers = np.where(force, 0.0 if f_com is None else np.nan_to_num(np.asarray(f_com, dtype=float)), model.f_max)
    b = np.concatenate([-d * (model.R_half @ model.Q_known), fingers, model.f_max[free]])
    return A, b


def no_equilibrium(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray | None = None, tol: Tolerances = DEFAULT
) -> bool:
    """Tell whether a Farkas certificate shows problem (5) infeasible (no equilibrium at z = 0).

    At z = 0 one block's system is ``A x = b``, x >= 0 (``block_at_rest``: the force fingers' commands
    f_i in [0, f_max_i], or fixed to ``f_com``).  NNLS gives the residual y = b - A x*; with u = y / |y|,
    the problem is infeasible when |y| > ``tol.farkas`` max(1, |b|_inf) and A^T u <= ``tol.support``
    max|A|: then u^T b = |y| while u^T A x <= 1e-12 max|A| sum(x), so every solution would need
    coefficients summing to 1e6 times the problem's largest value.
    """
    A, b = block_at_rest(model, force, f_com)
    if A.shape[1] == 0:
        return bool(np.abs(b).max(initial=0.0) > 0.0)
    from scipy.optimize import nnls  # only here: a plan that never needs the certificate never loads it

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


__all__ = ["block_at_rest", "no_equilibrium"]
