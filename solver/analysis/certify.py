"""Bounds that hold whatever the LP solver's rounding: a Lagrangian (dual) bound from row duals.

For ``max c^T x`` s.t. ``rl <= A x <= ru``, ``cl <= x <= cu`` and any row
multipliers y,

    c^T x = (c - A^T y)^T x + y^T (A x)
          <= sum_j max_{x_j in [cl_j, cu_j]} r_j x_j + sum_i max_{a_i in [rl_i, ru_i]} y_i a_i,

r = c - A^T y (weak duality).  The right side is finite when every reduced
cost has the sign its bounds allow; a reduced cost of the wrong sign on an
unbounded column below ``dual_residual`` (relative) is taken as zero and
reported, anything larger refuses the certificate.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from solver.formulation.lp import LinearProgram

FloatArray = NDArray[np.float64]


def _box_max(coef: FloatArray, lo: FloatArray, hi: FloatArray, slack: float) -> float:
    """sum_j max over [lo_j, hi_j] of coef_j x_j; a coefficient within ``slack`` of 0 on an infinite side counts 0."""
    pos = coef > 0.0
    neg = coef < 0.0
    bad = (pos & np.isinf(hi)) | (neg & np.isinf(lo))
    if np.any(np.abs(coef[bad]) > slack):
        return math.inf
    c = np.where(bad, 0.0, coef)
    top = np.where(c > 0.0, c * np.where(np.isinf(hi), 0.0, hi), 0.0)
    bottom = np.where(c < 0.0, c * np.where(np.isinf(lo), 0.0, lo), 0.0)
    return float(top.sum() + bottom.sum())


def dual_bound(lp: LinearProgram, y: FloatArray, slack: float) -> float:
    """Return an upper bound on ``lp``'s (maximisation) optimum from row multipliers ``y``.

    It is inf when ``y`` certifies nothing.

    Both signs of ``y`` are tried (solvers differ in their sign convention for
    maximisation); the smaller finite bound is returned.
    """
    assert lp.maximize, "dual_bound is written for maximisation"
    best = math.inf
    scale = max(float(np.abs(lp.c).max(initial=0.0)), 1.0)
    for yy in (y, -y):
        r = lp.c - lp.A.T @ yy
        b = _box_max(r, lp.col_lower, lp.col_upper, slack * scale) + _box_max(
            yy, lp.row_lower, lp.row_upper, slack * scale
        )
        best = min(best, b)
    return best
