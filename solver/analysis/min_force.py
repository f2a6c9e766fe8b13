"""Stability as a constraint (the paper's Section IV-D variant): the least commanded force at z >= Z.

For each combination without excessive internal force:

    minimise  sum_i f_com_i  (force fingers)
    s.t.      problem (5)'s constraints,  z >= Z

then the stability those commands reach is problem (5) at fixed f_com.
``best`` is the feasible combination of least total force (ties: fewer force
fingers, then search order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.errors import SolverError
from solver.formulation.lp import LinearProgram, LPStatus
from solver.formulation.stability import build_stability_lp
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LeastForce:
    """One combination's answer: ``f_com`` (None entries for position fingers) and the z it reaches.

    ``status`` INFEASIBLE when z >= Z cannot be reached (then f_com and stability are None).
    """

    status: LPStatus
    f_com: tuple[float | None, ...]
    stability: float | None

    @property
    def total(self) -> float:
        """The total commanded force [N] of the force fingers."""
        return float(sum(f for f in self.f_com if f is not None))


def least_force_lp(model: GraspModel, force: NDArray[np.bool_], min_stability: float) -> LinearProgram:
    """Problem (5)'s constraints with z >= ``min_stability``, objective: maximise -sum of the commands."""
    lp, _ = build_stability_lp(model, force)
    c = np.zeros_like(lp.c)
    c[1 : 1 + model.n] = np.where(force, -1.0, 0.0)
    col_lower = lp.col_lower.copy()
    col_lower[0] = min_stability
    return replace(lp, c=c, col_lower=col_lower)


def least_force(
    model: GraspModel, force: NDArray[np.bool_], min_stability: float, tol: Tolerances = DEFAULT
) -> LeastForce:
    """Return the least total command of mode mask ``force`` keeping z >= ``min_stability``."""
    if not math.isfinite(min_stability) or min_stability < 0.0:
        raise ValueError(f"min_stability: must be a finite number >= 0, got {min_stability}")
    res = highs.solve(least_force_lp(model, force, min_stability), tol)
    if res.status is LPStatus.INFEASIBLE:
        return LeastForce(LPStatus.INFEASIBLE, (None,) * model.n, None)
    if not res.ok:
        raise SolverError(f"the least-force LP ended {res.status.value}")
    f = np.where(force, np.clip(res.x[1 : 1 + model.n], 0.0, model.f_max), 0.0)
    at, _ = build_stability_lp(model, force, f)
    reach = highs.solve(at, tol)
    z = math.inf if reach.status is LPStatus.UNBOUNDED else float(reach.x[0]) if reach.ok else None
    if z is None:
        raise SolverError(f"problem (5) at the least-force commands ended {reach.status.value}")
    return LeastForce(LPStatus.OPTIMAL, tuple(float(v) if m else None for v, m in zip(f, force)), max(z, min_stability))
