"""How good eq. (9)'s 76-vertex stability is: a certified bracket on the true stability.

The true stability of a combination is the largest radius r (norm of eq. (6))
of a ball of disturbances resisted, over commands within their limits:
r* = max_f r(f), r(f) = min_{|u| = 1} h_f(u), h_f the radial function of the
resisted set S(f) (``radial``).  Problem (5) over the 76 vertices of eq. (9)
gives z <= r* (the vertices circumscribe the unit sphere).

Upper bound.  For unit directions U, problem (5) with U in place of the
vertices is max_f min_{u in U} h_f(u) >= r*.  Its value is certified by the
dual bound of ``certify``.  U starts as the 76 vertices made unit (value k z,
k = 2 sqrt(3 - sqrt 6)) and grows by the directions where the ball touches S.

Lower bound.  At fixed commands f every radial point p_u = h_f(u) u lies in
S(f), so conv{p_u} is inside S(f) and the distance from the origin to its
nearest facet (qhull) bounds r(f) <= r* from below.  The points start at
the 76 directions of eq. (9) (so the bound starts at z or above: those
points are at least z k out, where eq. (9) puts z l_j) and grow by the
normals of the hull's nearest facets, where the ball touches: the point in
a facet's normal direction lies on S's own facet when the hull has found
it, and pushes the hull out when it has not.

Rounds: solve the upper bound over U (commands f_U), compute the radial
points at f_U and their hull, add the nearest facets' normals to U and to
the points; stop once upper / lower <= target or the time budget ends.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from solver.analysis.certify import dual_bound
from solver.analysis.radial import build_radial_lp, sphere_directions
from solver.analysis.settings import DEFAULT_SETTINGS, AnalysisSettings
from solver.backends import highs
from solver.errors import SolverError
from solver.formulation.lp import LPStatus
from solver.formulation.stability import build_stability_lp
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


class BracketStatus(enum.StrEnum):
    """How a bracket search ended.

    ``converged``: upper / lower reached the target; ``budget``: the time budget ended first; ``unbounded``: the
    stability is unbounded (no bracket needed).
    """

    CONVERGED = "converged"
    BUDGET = "budget"
    UNBOUNDED = "unbounded"


@dataclass(frozen=True)
class StabilityBracket:
    """[lower, upper] on the true stability; ``directions``: |U| of the upper bound.

    ``f_com_lower`` (n,) [N]: the commands at which the lower bound holds.
    """

    status: BracketStatus
    lower: float
    upper: float
    directions: int
    rounds: int
    seconds: float
    f_com_lower: tuple[float, ...]

    @property
    def ratio(self) -> float:
        """The bracket's upper over lower bound (inf while the lower bound is 0)."""
        return self.upper / self.lower if self.lower > 0.0 else math.inf


def _radial(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray, D: FloatArray, cap: float, tol: Tolerances
) -> FloatArray:
    """h_f of every direction of ``D`` (N, 6) at commands ``f_com``, capped at ``cap``."""
    lp, _ = build_radial_lp(model, force, f_com, D, cap)
    res = highs.solve(lp, tol)
    if not res.ok:
        raise SolverError(f"the radial LP of the stability bracket ended {res.status.value}")
    return np.clip(res.x[: len(D)], 0.0, cap)


def _hull_facets(P: FloatArray) -> tuple[float, FloatArray]:
    """Distance from the origin to the nearest facet of conv(P), and the unit normals of the facets, nearest first.

    0 and no normals when the hull is degenerate or does not hold the origin inside.
    """
    from scipy.spatial import ConvexHull, QhullError  # here: plans without analysis never load qhull

    try:
        hull = ConvexHull(P)
    except QhullError:
        return 0.0, np.zeros((0, 6))
    dist = -hull.equations[:, -1]
    if dist.min() <= 0.0:
        return 0.0, np.zeros((0, 6))
    order = np.argsort(dist)
    return float(dist[order[0]]), hull.equations[order, :6]


def _distinct(normals: FloatArray, known: FloatArray, count: int, close: float) -> FloatArray:
    """Up to ``count`` of ``normals`` (in order) at an angle from each other and from ``known``."""
    out: list[FloatArray] = []
    for v in normals:
        if len(out) >= count:
            break
        if known.size and float((known @ v).max()) > close:
            continue
        if out and max(float(v @ w) for w in out) > close:
            continue
        out.append(v)
    return np.array(out).reshape(-1, 6)


def _upper(
    model: GraspModel, force: NDArray[np.bool_], U: FloatArray, tol: Tolerances, settings: AnalysisSettings
) -> tuple[float, FloatArray]:
    """Problem (5) over unit directions U: its dual-certified value (an upper bound on r*) and its commands."""
    lp, _ = build_stability_lp(replace(model, l=U), force)
    res = highs.solve(lp, tol)
    if res.status is LPStatus.UNBOUNDED:
        return math.inf, np.zeros(model.n)
    if not res.ok:
        raise SolverError(f"problem (5) over {len(U)} directions ended {res.status.value}")
    bound = dual_bound(lp, res.row_dual, settings.dual_residual) if len(res.row_dual) else math.inf
    return (bound if math.isfinite(bound) else float(res.objective)), res.x[1 : 1 + model.n].copy()


def stability_bracket(
    model: GraspModel,
    force: NDArray[np.bool_],
    f_com: FloatArray,
    z: float,
    tol: Tolerances = DEFAULT,
    settings: AnalysisSettings = DEFAULT_SETTINGS,
) -> StabilityBracket:
    """Bracket the true stability of combination ``force`` whose problem (5) gave ``z`` at ``f_com`` (n,) [N]."""
    t0 = time.perf_counter()
    f0 = np.nan_to_num(np.asarray(f_com, dtype=float))
    if math.isinf(z):
        return StabilityBracket(BracketStatus.UNBOUNDED, math.inf, math.inf, len(model.l), 0, 0.0, tuple(f0))
    U = sphere_directions(model)
    lower, f_lower = float(z) / (1.0 - settings.margin), f0  # eq. (9)'s z is itself a lower bound (kept as z)
    upper, f_up = _upper(model, force, U, tol, settings)
    rounds = 0
    while upper > settings.bracket_target * lower and time.perf_counter() - t0 < settings.bracket_seconds:
        rounds += 1
        t = _radial(model, force, f_up, U, settings.radial_cap * upper, tol)
        found, normals = _hull_facets(U * t[:, None])
        if found > lower:
            lower, f_lower = found, f_up.copy()
        new = _distinct(normals, U, settings.bracket_split, settings.same_direction)
        if upper <= settings.bracket_target * lower or not len(new):
            break
        U = np.vstack([U, new])
        up, f_up = _upper(model, force, U, tol, settings)
        upper = min(upper, up)
    status = BracketStatus.CONVERGED if upper <= settings.bracket_target * lower else BracketStatus.BUDGET
    lower, upper = lower * (1.0 - settings.margin), upper * (1.0 + settings.margin)
    return StabilityBracket(
        status, lower, upper, len(U), rounds, time.perf_counter() - t0, tuple(float(x) for x in f_lower)
    )
