"""Directions of disturbance spread evenly over the unit sphere of R^6, in the norm of eq. (6).

A disturbance of magnitude m in direction e (a unit vector of R^6) is the
wrench D = m R^(-1/2) e (object frame, moments about the centre of mass), so
that ||D||_R = m: the same weighting as z.  The N directions are spread
evenly by repulsion (they minimise the sum of 1 / |e_i - e_j|^2, from a
seeded random start), so the same seed gives the same directions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Repulsion steps (N <= a few hundred: the spread settles well before).
ITERATIONS = 300


def spread_directions(count: int, seed: int = 0, dim: int = 6) -> FloatArray:
    """(count, dim) float: unit vectors spread evenly over the sphere, the same for the same ``seed``."""
    if count < 1:
        return np.zeros((0, dim))
    rng = np.random.default_rng(seed)
    E = rng.standard_normal((count, dim))
    E /= np.linalg.norm(E, axis=1)[:, None]
    if count == 1:
        return E
    step = 0.5 / count
    for _ in range(ITERATIONS):
        diff = E[:, None, :] - E[None, :, :]
        d2 = np.einsum("ijk,ijk->ij", diff, diff)
        np.fill_diagonal(d2, np.inf)
        push = np.einsum("ij,ijk->ik", 1.0 / d2**2, diff)
        push -= np.einsum("ik,ik->i", push, E)[:, None] * E  # along the sphere
        scale = float(np.max(np.linalg.norm(push, axis=1)))
        if scale == 0.0:
            break
        E = E + step * push / scale
        E /= np.linalg.norm(E, axis=1)[:, None]
    return E


def wrenches(directions: FloatArray, R_half: FloatArray) -> FloatArray:
    """(N, 6) float: the unit-norm disturbance wrenches R^(-1/2) e of the directions (N, 6)."""
    return np.asarray(np.linalg.solve(R_half, directions.T).T, dtype=float)


def norm_R(wrench: FloatArray, R_half: FloatArray) -> float:
    """||Q||_R = |R^(1/2) Q| of eq. (6) for a wrench (6,) [N, N m]."""
    return float(np.linalg.norm(R_half @ wrench))
