"""The disturbance that limits z: the vertex of eq. (9) whose constraint of problem (5) binds.

At the commands of ``best``, problem (5) splits into one problem per vertex:
z = min_j t_j / |l_j| with t_j the radial value of S(f_com) in direction l_j
(``radial``).  The limiting vertex is the minimiser j*, and the disturbance
wrench is the scaled vertex mapped back to the object frame,
R^(-1/2) z l_j* (6,) [N, N m about the centre of mass]: the wrench that the
contacts and known forces together sum to at the limit, the edge of what the
combination resists in the norm of eq. (6).  By default j* is found by the
blocks' checks (``exact.fixed_commands``: a block cut just above z*, every
block certified at z*), else by the radial LP of all 76 directions.  Where
several vertices bind (a symmetric grasp) either may be given.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from solver.analysis.radial import build_radial_lp
from solver.backends import highs
from solver.errors import SolverError
from solver.exact.fixed_commands import FixedCommands
from solver.formulation.lp import LPStatus
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def limiting_disturbance(
    model: GraspModel,
    force: NDArray[np.bool_],
    f_com: FloatArray,
    z: float,
    tol: Tolerances = DEFAULT,
    fixed: FixedCommands | None = None,
    fast: bool = True,
) -> tuple[FloatArray, int] | None:
    """(R^(-1/2) z l_j* (6,), j*) at the commands ``f_com`` (n,) [N]; None when z is unbounded or not positive.

    ``fast`` False: by the radial LP; ``fixed``: as in ``band.f_com_band``.
    """
    if not math.isfinite(z) or z <= 0.0:
        return None
    if fast:
        fixed = fixed if fixed is not None else FixedCommands(model, force, f_com, tol)
        found = fixed.limiting_vertex(z)
        if found.status is LPStatus.OPTIMAL:
            return np.linalg.solve(model.R_half, z * model.l[found.index]), found.index
    norms = np.linalg.norm(model.l, axis=1)
    U = model.l / norms[:, None]
    lp, _ = build_radial_lp(model, force, np.nan_to_num(np.asarray(f_com, dtype=float)), U, 4.0 * z * norms.max())
    res = highs.solve(lp, tol)
    if not res.ok:
        raise SolverError(f"the radial LP of the limiting disturbance ended {res.status.value}")
    j = int(np.argmin(res.x[: len(U)] / norms))
    return np.linalg.solve(model.R_half, z * model.l[j]), j
