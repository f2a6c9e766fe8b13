"""How precisely a force finger must hit its command: the f_com band of ``best``.

For force finger i, the other commands held at ``best.f_com``, z(f_i) is the
value of problem (5) with f_com_i free and the others fixed; it is concave in
f_i (the optimum of an LP whose right-hand side moves linearly with f_i).  So
the set {f_i in [0, f_max_i] : z(f_i) >= (1 - band_fraction) z*} is an
interval, and its ends are two LPs: problem (5) with the bound
z >= (1 - band_fraction) z* and the objective min f_i, then max f_i
(``band_lp``).  By default each end is found by the blocks' checks and cuts
(``exact.fixed_commands``, the same answer without an LP over all 76 blocks);
an end that method cannot settle is solved as the LP.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.errors import SolverError
from solver.exact.fixed_commands import FixedCommands
from solver.formulation.lp import LinearProgram
from solver.formulation.stability import build_stability_lp
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def band_lp(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray, i: int, z_floor: float, upward: bool
) -> LinearProgram:
    """Problem (5) with f_com_i free in [0, f_max_i], the other commands fixed, z >= ``z_floor``.

    Maximise f_i (``upward``) or -f_i.
    """
    lp, _ = build_stability_lp(model, force, np.nan_to_num(np.asarray(f_com, dtype=float)))
    col_lower, col_upper = lp.col_lower.copy(), lp.col_upper.copy()
    col_lower[1 + i], col_upper[1 + i] = 0.0, float(model.f_max[i])
    col_lower[0] = z_floor
    c = np.zeros_like(lp.c)
    c[1 + i] = 1.0 if upward else -1.0
    return replace(lp, c=c, col_lower=col_lower, col_upper=col_upper)


def f_com_band(
    model: GraspModel,
    force: NDArray[np.bool_],
    f_com: FloatArray,
    z: float,
    band_fraction: float,
    tol: Tolerances = DEFAULT,
    fixed: FixedCommands | None = None,
    fast: bool = True,
) -> tuple[tuple[float, float] | None, ...]:
    """Per finger: ``(low, high)`` [N] for a force finger, None for a position finger (or z unbounded).

    ``fast`` False: every end by its LP.  ``fixed``: the checks' state of this mask and commands, shared
    with ``limiting_disturbance`` (made here when not given).
    """
    if not 0.0 <= band_fraction < 1.0:
        raise ValueError(f"band_fraction: must be in [0, 1), got {band_fraction}")
    out: list[tuple[float, float] | None] = []
    if fast and fixed is None and math.isfinite(z) and np.any(force):
        fixed = FixedCommands(model, force, f_com, tol)
    floor = (1.0 - band_fraction) * z
    for i in range(model.n):
        if not force[i] or not math.isfinite(z):
            out.append(None)
            continue
        ends = []
        for upward in (False, True):
            res = fixed.band_end(i, floor, upward) if fast and fixed is not None else None
            if res is None or not res.ok:
                res = highs.solve(band_lp(model, force, f_com, i, floor, upward), tol)
            if not res.ok:  # the command itself reaches z*, so the band is never empty
                raise SolverError(f"the f_com band of finger {i} ended {res.status.value}")
            ends.append(float(np.clip(res.x[1 + i], 0.0, model.f_max[i])))
        out.append((ends[0], ends[1]))
    return tuple(out)
