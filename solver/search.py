"""The search over mode combinations (Section III-D) with the two monotonicity properties.

Order: all fingers position-controlled first, then more and more
force-controlled fingers (``modes.search_order``).  For each combination,
problem (8) decides admissibility; problem (5) gives z and f_com.

Pruning (skipped unless ``exhaustive``): once a set A of force fingers is
admissible, every superset S of A

- is admissible too (property 2: internal force possible for S would make it
  possible for A, which has fewer force fingers), and
- has z(S) <= z(A) (property 1),

so S can never be the best (ties go to fewer force fingers) and neither LP is
solved for it; it is listed with ``pruned`` naming A.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import highs
from .checks import check_internal_force, check_stability
from .errors import SolverError
from .lp import LPResult, LPStatus
from .lp_internal import build_internal_force_lp
from .lp_stability import build_stability_lp
from .model import GraspModel
from .modes import Mode, modes_of, search_order
from .tolerances import DEFAULT, Tolerances


@dataclass(frozen=True)
class Combination:
    """One combination of modes as the search saw it.

    ``internal_force``: the answer of problem (8) (for a pruned combination,
    what property 2 implies: False).  ``stability``: z of problem (5), None
    when it was not solved or infeasible; ``math.inf`` when unbounded.
    ``f_com``: commanded normal force [N] per finger, None for position fingers
    and where (5) has no solution.  ``pruned``: None, or the index (in search
    order) of the admissible combination whose superset this is.
    """

    modes: tuple[Mode, ...]
    internal_force: bool
    stability: float | None
    f_com: tuple[float | None, ...]
    lp8_status: LPStatus | None
    lp5_status: LPStatus | None
    pruned: int | None = None

    @property
    def n_force(self) -> int:
        return sum(m is Mode.FORCE for m in self.modes)

    @property
    def force(self) -> NDArray[np.bool_]:
        return np.array([m is Mode.FORCE for m in self.modes], dtype=bool)


@dataclass(frozen=True)
class SearchStats:
    """LPs solved of each kind and the wall time of the search [s]."""

    lp8_solved: int
    lp5_solved: int
    seconds: float
    timed_out: bool


@dataclass(frozen=True)
class SearchResult:
    """All combinations in search order and the statistics."""

    combinations: tuple[Combination, ...]
    stats: SearchStats


def _solve(lp, tol: Tolerances) -> LPResult:  # type: ignore[no-untyped-def]
    res = highs.solve(lp, tol)
    if res.status is LPStatus.ERROR:
        raise SolverError(f"HiGHS could not solve an LP of shape {lp.shape}: {res.detail}")
    return res


def internal_force_possible(model: GraspModel, force: NDArray[np.bool_], tol: Tolerances = DEFAULT) -> LPResult:
    """Solve problem (8) for one combination: OPTIMAL (feasible) means internal force is possible."""
    res = _solve(build_internal_force_lp(model, force).normalised(), tol)
    if tol.strict and res.ok:
        check_internal_force(model, force, res.x, tol)
    return res


def maximise_stability(
    model: GraspModel,
    force: NDArray[np.bool_],
    tol: Tolerances = DEFAULT,
    f_com: NDArray[np.float64] | None = None,
) -> tuple[LPResult, float | None, tuple[float | None, ...]]:
    """Solve problem (5) for one combination; returns (result, z, f_com per finger).

    With ``f_com`` (n,) given, the force fingers' commands are fixed to it and
    z is the stability at that command.
    """
    lp, lay = build_stability_lp(model, force, f_com)
    res = _solve(lp, tol)
    none: tuple[float | None, ...] = (None,) * model.n
    if res.status is LPStatus.UNBOUNDED:
        return res, math.inf, none
    if not res.ok:
        return res, None, none
    if tol.strict:
        check_stability(model, force, res.x, lay, tol)
    f = iter(res.x[1 : lay.first])
    f_com = tuple(float(next(f)) if fi else None for fi in force)
    return res, float(res.x[0]), f_com


def search(model: GraspModel, *, exhaustive: bool = False, tol: Tolerances = DEFAULT) -> SearchResult:
    """Determine every combination's admissibility and stability (Section III-D)."""
    t0 = time.perf_counter()
    n8 = n5 = 0
    timed_out = False
    admissible: list[tuple[int, NDArray[np.bool_]]] = []
    out: list[Combination] = []
    for idx, mask_t in enumerate(search_order(model.n)):
        force = np.array(mask_t, dtype=bool)
        modes = modes_of(force)
        none: tuple[float | None, ...] = (None,) * model.n
        if not exhaustive:
            parent = next((i for i, a in admissible if np.all(force[a])), None)
            if parent is not None:
                out.append(Combination(modes, False, None, none, None, None, pruned=parent))
                continue
        r8 = internal_force_possible(model, force, tol)
        n8 += 1
        if r8.status is LPStatus.TIME_LIMIT:
            timed_out = True
            out.append(Combination(modes, True, None, none, r8.status, None))
            continue
        if r8.ok:
            out.append(Combination(modes, True, None, none, r8.status, None))
            continue
        r5, z, f_com = maximise_stability(model, force, tol)
        n5 += 1
        timed_out |= r5.status is LPStatus.TIME_LIMIT
        out.append(Combination(modes, False, z, f_com, r8.status, r5.status))
        admissible.append((idx, force))
    return SearchResult(tuple(out), SearchStats(n8, n5, time.perf_counter() - t0, timed_out))
