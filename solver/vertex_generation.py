"""Constraint generation over the sphere vertices of problem (5).

Problem (5) has one block of rows and columns per vertex l_j of eq. (9), and
only a few of the N = 76 blocks bind at the optimum.  So the search solves
(5) over a subset J of the vertices (a relaxation: its z_J is an upper bound
of z), then *certifies* every other vertex at the relaxed optimum (z_J,
f_com_J): vertex j is certified when its block alone is feasible,

    k_j >= 0,   B k_j = b_j(z_J, f_com_J)

(B: one vertex's rows of (5), with a slack column for each position finger's
f_max row; b_j: the block's right-hand side with z and f_com moved right).
When every vertex is certified, (z_J, f_com_J, k_1, ..., k_N) is feasible for
the full problem, so z_J = z exactly; otherwise the uncertified vertices join
J and the relaxation is solved again.

Certification is numpy and ``scipy.optimize.nnls`` (a block is feasible iff
the non-negative least-squares residual is zero): first a batched least
squares on the supports of blocks already solved, then NNLS for the rest.
No HiGHS call happens here.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import nnls

from .lp_stability import stability_block
from .model import GraspModel
from .tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

#: The first vertices tried: the 12 axis vertices k (+-e_i) of eq. (9).
INITIAL = np.arange(12)


def restricted(model: GraspModel, vertices: NDArray[np.int64]) -> GraspModel:
    """The model with only some sphere vertices (the relaxation of problem (5))."""
    return replace(model, l=model.l[vertices])


def block_generators(model: GraspModel, force: NDArray[np.bool_], d: FloatArray) -> FloatArray:
    """(6 + n, m_k + n s + n_pos) float: one block's matrix B plus a slack column per position finger.

    ``d`` (6,) is the wrench-row scale of the LP the solution came from.
    """
    n = model.n
    top = d[:, None] * (model.R_half @ np.hstack([model.G_env, model.G_rob]))
    B = stability_block(model)
    B[:6] = top
    slack = np.zeros((6 + n, int(np.count_nonzero(~force))))
    for q, i in enumerate(np.flatnonzero(~force)):
        slack[6 + i, q] = 1.0
    return np.hstack([B, slack])


def block_rhs(
    model: GraspModel, force: NDArray[np.bool_], z: float, f_com: FloatArray, d: FloatArray, vertices: NDArray[np.int64]
) -> FloatArray:
    """(len(vertices), 6 + n) float: b_j of each vertex block at (z, f_com)."""
    w = -d * (model.R_half @ model.Q_known)
    top = w[None, :] + d[None, :] * model.l[vertices] * z
    fingers = np.where(force, f_com, model.f_max)
    return np.hstack([top, np.broadcast_to(fingers, (len(vertices), model.n))])


def _try_supports(
    Bt: FloatArray, b: FloatArray, supports: NDArray[np.bool_], scale: FloatArray, tol: float
) -> tuple[NDArray[np.bool_], FloatArray]:
    """Batched least squares of each block j on its own column support.

    ``supports`` (J, width) bool.  The support columns are gathered into
    (J, rows, p) (p: the largest support, padded with zero columns) and the
    normal equations solved in one batched call.  A wrong answer there only
    sends the block on to NNLS: every solution is verified by its residual.
    Returns which blocks are solved with x >= 0 and residual <= tol * scale,
    and the solutions (J, width).
    """
    J, width = supports.shape
    X = np.zeros((J, width))
    sizes = supports.sum(axis=1)
    p = int(sizes.max(initial=0))
    if p == 0:
        return np.zeros(J, dtype=bool), X
    # column indices of each support, padded with -1
    order = np.argsort(~supports, axis=1, kind="stable")[:, :p]
    valid = np.arange(p)[None, :] < sizes[:, None]
    A = Bt.T[np.where(valid, order, 0)]  # (J, p, rows)
    A = np.where(valid[:, :, None], A, 0.0)
    M = np.einsum("jpr,jqr->jpq", A, A) + np.where(valid, 0.0, 1.0)[:, :, None] * np.eye(p)[None]
    rhs = np.einsum("jpr,jr->jp", A, b)
    try:
        y = np.linalg.solve(M, rhs[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        return np.zeros(J, dtype=bool), X
    y = np.where(valid, y, 0.0)
    rows = np.repeat(np.arange(J), p)
    cols = order.reshape(-1)
    keep = valid.reshape(-1)
    X[rows[keep], cols[keep]] = y.reshape(-1)[keep]
    resid = np.linalg.norm(X @ Bt.T - b, axis=1)
    good = np.all(np.isfinite(X), axis=1) & (X.min(axis=1) >= 0.0) & (resid <= tol * scale) & (sizes > 0)
    return good, X


def certify(
    model: GraspModel,
    force: NDArray[np.bool_],
    z: float,
    f_com: FloatArray,
    d: FloatArray,
    vertices: NDArray[np.int64],
    seeds: FloatArray,
    seed_vertices: NDArray[np.int64],
    previous: FloatArray | None = None,
    tol: Tolerances = DEFAULT,
) -> tuple[NDArray[np.bool_], FloatArray]:
    """Certify vertex blocks at (z, f_com).

    Returns ``(ok, K)``: ``ok`` (len(vertices),) bool and ``K`` (len(vertices),
    m_k + n s + n_pos) the certified blocks' coefficients with slacks (rows of
    uncertified ones are zero).  Each block first tries, by batched least
    squares, the support (the positive coefficients) of its own ``previous``
    certificate (len(vertices), width) if given, then that of the seed (a
    solved block of ``seed_vertices``) whose vertex is nearest; NNLS settles
    the rest.  A block counts as feasible when its residual is at most ``tol``
    times max(1, |b_j|).
    """
    Bt = block_generators(model, force, d)
    width = Bt.shape[1]
    b = block_rhs(model, force, z, f_com, d, vertices)
    scale = np.maximum(1.0, np.linalg.norm(b, axis=1))
    ok = np.zeros(len(vertices), dtype=bool)
    K = np.zeros((len(vertices), width))
    attempts = []
    if previous is not None:
        attempts.append(previous > tol.support)
    if len(seeds):
        nearest = np.argmax(model.l[vertices] @ model.l[seed_vertices].T, axis=1)
        attempts.append(seeds[nearest] > tol.support)
    for supports in attempts:
        todo = np.flatnonzero(~ok)
        if not len(todo):
            break
        good, X = _try_supports(Bt, b[todo], supports[todo], scale[todo], tol.certificate)
        K[todo[good]] = X[good]
        ok[todo[good]] = True
    for q in np.flatnonzero(~ok):
        x, r = nnls(Bt, b[q], maxiter=50 * width)
        if r <= tol.certificate * scale[q]:
            ok[q] = True
            K[q] = x
    return ok, K


def with_slacks(model: GraspModel, force: NDArray[np.bool_], K: FloatArray) -> FloatArray:
    """Blocks ``K`` (S, m_k + n s) with their position-finger slacks appended (for seeds)."""
    n_cols = model.m_k + model.n * model.s
    k_rob = K[:, model.m_k : n_cols].reshape(len(K), model.n, model.s)
    normal = np.einsum("jis,is->ji", k_rob, model.rob_edges_normal)
    slack = np.maximum(model.f_max[None, ~force] - normal[:, ~force], 0.0)
    return np.hstack([K, slack])


__all__ = ["INITIAL", "block_generators", "block_rhs", "certify", "restricted", "with_slacks"]
