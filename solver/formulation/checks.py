"""Post-conditions of LP solutions: wrench balance and cone membership.

``Tolerances.strict`` turns these on after every solve (the tests do);
each returns the worst violation so a caller can also just report it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from solver.errors import PostConditionError
from solver.formulation.stability import StabilityLayout
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def stability_residuals(
    model: GraspModel, force: NDArray[np.bool_], x: FloatArray, lay: StabilityLayout
) -> tuple[float, float]:
    """Worst wrench residual and worst cone / f_max violation of a problem (5) solution.

    Residual of block j: ||R^(1/2) (Q_known + G_env k_env_j + G_rob k_rob_j) - z l_j||_inf.
    """
    z = x[0]
    f_com = x[1 : 1 + lay.n]
    K = lay.blocks(x)  # (N, width)
    G = np.hstack([model.G_env, model.G_rob])
    wrench = (model.R_half @ (model.Q_known[:, None] + G @ K.T)).T  # (N, 6)
    residual = float(np.max(np.abs(wrench - z * model.l))) if lay.N else 0.0
    k_rob = K[:, model.m_k :].reshape(lay.N, model.n, model.s)
    normal = np.einsum("jis,is->ji", k_rob, model.rob_edges_normal)  # (N, n)
    violation = max(0.0, float(-K.min(initial=0.0)))
    if model.n:
        violation = max(violation, float(np.max(normal - model.f_max[None, :], initial=0.0)))
        fi = np.flatnonzero(force)
        if len(fi):
            violation = max(violation, float(np.max(np.abs(normal[:, fi] - f_com[None, fi]))))
    return residual, violation


def internal_force_residual(
    model: GraspModel, force: NDArray[np.bool_], x: FloatArray, cone: float = DEFAULT.cone
) -> tuple[float, float]:
    """Wrench residual ||W C k||_inf and |b^T k - 1| of a feasible problem (8) point.

    A force finger's coefficients must be zero (within ``cone``), else both are inf.
    """
    from solver.formulation.internal_force import internal_force_columns

    G = internal_force_columns(model)
    if np.any(x[model.m_k :].reshape(model.n, model.s)[force] > cone):
        return float("inf"), float("inf")  # a force finger took part
    return float(np.max(np.abs(G @ x), initial=0.0)), abs(float(x.sum()) - 1.0)


def check_stability(
    model: GraspModel, force: NDArray[np.bool_], x: FloatArray, lay: StabilityLayout, tol: Tolerances
) -> None:
    """Raise ``PostConditionError`` when a problem (5) solution breaks balance or a cone."""
    residual, violation = stability_residuals(model, force, x, lay)
    scale = max(1.0, float(np.linalg.norm(model.R_half @ model.Q_known)), float(np.max(model.f_max, initial=1.0)))
    margin = tol.check_margin * scale  # the solvers' tolerances hold in scaled rows: see ``Tolerances``
    if residual > tol.residual * margin or violation > tol.cone * margin:
        raise PostConditionError(
            f"problem (5) solution breaks a post-condition: residual {residual:.3g}, cone violation {violation:.3g}"
        )


def check_internal_force(model: GraspModel, force: NDArray[np.bool_], x: FloatArray, tol: Tolerances) -> None:
    """Raise ``PostConditionError`` when a problem (8) point is not an internal force."""
    residual, normalisation = internal_force_residual(model, force, x, tol.cone)
    bad_balance = residual > tol.residual * tol.check_margin * max(1.0, model.length)
    if bad_balance or normalisation > tol.normalisation or x.min(initial=0.0) < -tol.cone:
        raise PostConditionError(
            f"problem (8) point is not an internal force: residual {residual:.3g}, b^T k - 1 = {normalisation:.3g}"
        )
