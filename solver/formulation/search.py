"""The search over mode combinations (Section III-D) with the two monotonicity properties.

Order: all fingers position-controlled first, then more and more
force-controlled fingers (``modes.search_order``), one level (number of
force fingers) at a time: problem (8) decides each combination's
admissibility, then problem (5) gives z and f_com of the level's admissible
combinations, solved together (``Method.solve_many`` of the chosen method,
``solver.methods``; no combination prunes another of its own level).

Pruning (skipped unless ``exhaustive``): once a set A of force fingers is
admissible, every superset S of A

- is admissible too (property 2: internal force possible for S would make it
  possible for A, which has fewer force fingers), and
- has z(S) <= z(A) (property 1),

so S can never be the best (ties go to fewer force fingers) and neither LP is
solved for it; it is listed with ``pruned`` naming A.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.exact.warm import WarmStart
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.method import Stability
from solver.mechanics.model import GraspModel
from solver.methods import DEFAULT_METHOD, method_for
from solver.modes import Mode, modes_of, search_order
from solver.tolerances import DEFAULT, Tolerances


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
    """LPs solved of each kind and the wall time of the search [s].

    ``lp5_by_generation``: how many of the problems (5) cutting planes could
    not settle, so that constraint generation decided them (see ``stability``).
    """

    lp8_solved: int
    lp5_solved: int
    seconds: float
    timed_out: bool
    lp5_by_generation: int = 0


@dataclass(frozen=True)
class SearchResult:
    """All combinations in search order and the statistics."""

    combinations: tuple[Combination, ...]
    stats: SearchStats


def internal_force_possible(
    model: GraspModel, force: NDArray[np.bool_], tol: Tolerances = DEFAULT, method: str = DEFAULT_METHOD
) -> LPResult:
    """Solve problem (8) for one combination: OPTIMAL (feasible) means internal force is possible."""
    return method_for(method, model, tol).internal_force(force)


def maximise_stability(
    model: GraspModel,
    force: NDArray[np.bool_],
    tol: Tolerances = DEFAULT,
    f_com: NDArray[np.float64] | None = None,
    method: str = DEFAULT_METHOD,
) -> Stability:
    """Solve problem (5) for one combination; returns (result, z, f_com per finger).

    With ``f_com`` (n,) given, the force fingers' commands are fixed to it and
    z is the stability at that command.
    """
    return method_for(method, model, tol).solve_many([force], [f_com])[0]


def search(
    model: GraspModel, *, exhaustive: bool = False, tol: Tolerances = DEFAULT, warm: WarmStart | None = None,
    method: str = DEFAULT_METHOD,
) -> SearchResult:
    """Determine every combination's admissibility and stability (Section III-D).

    ``method``: a name of ``solver.methods.METHODS`` (``"fast"`` or ``"reference"``; ``MethodError`` for
    another).  ``warm`` carries what earlier searches of similar models learnt (see ``WarmStart``);
    without it every search starts cold.
    """
    t0 = time.perf_counter()
    n8 = n5 = 0
    timed_out = False
    admissible: list[tuple[int, tuple[int, ...]]] = []  # (index, force fingers) of the admissible ones
    lps = method_for(method, model, tol, warm)
    order = list(search_order(model.n))
    out: list[Combination | None] = [None] * len(order)
    none: tuple[float | None, ...] = (None,) * model.n
    # level by level (no combination prunes another of its own level): problem (8) for each, then
    # problem (5) for the admissible ones together
    for level in range(model.n + 1):
        admitted: list[tuple[int, NDArray[np.bool_], LPStatus, tuple[Mode, ...]]] = []
        for idx, mask_t in enumerate(order):
            if sum(mask_t) != level:
                continue
            force = np.array(mask_t, dtype=bool)
            modes = modes_of(mask_t)  # the tuple of bools: faster to walk than the array
            if not exhaustive:
                parent = next((i for i, a in admissible if all(mask_t[j] for j in a)), None)
                if parent is not None:
                    out[idx] = Combination(modes, False, None, none, None, None, pruned=parent)
                    continue
            r8 = lps.internal_force(force)
            n8 += 1
            if r8.status is LPStatus.TIME_LIMIT:
                timed_out = True
                out[idx] = Combination(modes, True, None, none, r8.status, None)
                continue
            if r8.ok:
                out[idx] = Combination(modes, True, None, none, r8.status, None)
                continue
            admitted.append((idx, force, r8.status, modes))
        if not admitted:
            continue
        for (idx, force, s8, modes), (r5, z, f_com) in zip(
            admitted, lps.solve_many([f for _, f, _, _ in admitted])
        ):
            n5 += 1
            timed_out |= r5.status is LPStatus.TIME_LIMIT
            out[idx] = Combination(modes, False, z, f_com, s8, r5.status)
            admissible.append((idx, tuple(int(j) for j in force.nonzero()[0])))  # its force fingers
    combos = tuple(c for c in out if c is not None)
    assert len(combos) == len(order)
    return SearchResult(combos, SearchStats(n8, n5, time.perf_counter() - t0, timed_out, lps.handed_on))


__all__ = [
    "Combination", "SearchResult", "SearchStats", "WarmStart", "internal_force_possible", "maximise_stability",
    "search",
]
