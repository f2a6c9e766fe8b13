"""The search over mode combinations (Section III-D) with the two monotonicity properties.

Order: all fingers position-controlled first, then more and more
force-controlled fingers (``modes.search_order``).

Pruning (skipped unless ``exhaustive``): once a set A of force fingers is
admissible, every superset S of A

- is admissible too (property 2: internal force possible for S would make it
  possible for A, which has fewer force fingers), and
- has z(S) <= z(A) (property 1),

so S can never be the best (ties go to fewer force fingers) and neither LP is
solved for it; it is listed with ``pruned`` naming A.  So only the minimal
admissible sets (the frontier) need problem (5).  Problem (8) is decided for
the whole lattice by ``exact.lattice``, which finds the frontier from few
problems (8) (one per frontier set and one per witness of internal force);
problem (5) is then solved level by level for the frontier
(``Method.solve_many`` of the chosen method, ``solver.methods``; no
combination prunes another of its own level).  The answers are those of
deciding every combination in order, which is what the ``reference`` method
does (``_one_by_one``: the paper's search as written).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.exact.lattice import InternalForceLattice, bits
from solver.exact.warm import WarmStart
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.method import Method, Stability
from solver.mechanics.model import GraspModel
from solver.methods import DEFAULT_METHOD, method_for
from solver.modes import Mode, force_bits, mask_of_bits, modes_of, search_order, search_rank
from solver.tolerances import DEFAULT, Tolerances


@dataclass(frozen=True)
class Combination:
    """One combination of modes as the search saw it.

    ``internal_force``: the answer of problem (8) (for a pruned combination,
    what property 2 implies: False).  ``stability``: z of problem (5), None
    when it was not solved or infeasible; ``math.inf`` when unbounded.
    ``f_com``: commanded normal force [N] per finger, None for position fingers
    and where (5) has no solution.  ``pruned``: None, or the index (in search
    order) of the admissible combination whose superset this is.  ``index``:
    its own position in search order (``modes.search_order``).
    """

    modes: tuple[Mode, ...]
    internal_force: bool
    stability: float | None
    f_com: tuple[float | None, ...]
    lp8_status: LPStatus | None
    lp5_status: LPStatus | None
    pruned: int | None = None
    index: int | None = None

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
    ``lp8_solved``: problems (8) settled for their own combination (by a
    certificate, or ``lp8_by_lp`` of them by the LP); with the lattice search
    the others followed from a witness or a refutation (``exact.lattice``).
    """

    lp8_solved: int
    lp5_solved: int
    seconds: float
    timed_out: bool
    lp5_by_generation: int = 0
    lp8_by_lp: int = 0


#: Up to this many fingers a plan lists every combination; above, only those decided by their own
#: problem (8) or solved by problem (5), and a summary of the rest (``all_combinations=True`` lists all).
LIST_ALL_UP_TO = 10


@dataclass(frozen=True)
class CombinationSummary:
    """What a compact listing leaves out, counted: 2^n combinations in all.

    ``admissible``: without excessive internal force (``pruned`` of them
    supersets of the frontier, never solved); ``internal_force``: the rest,
    ``internal_force_decided`` of them by their own problem (8), the others
    by one of the ``witnesses`` (position-finger sets whose squeeze covers
    them); ``refutations``: Farkas certificates that settled admissible sets.
    """

    total: int
    listed: int
    admissible: int
    pruned: int
    internal_force: int
    internal_force_decided: int
    witnesses: tuple[tuple[int, ...], ...]
    refutations: int


def _up_closure_size(frontier: list[int], n: int) -> int:
    """How many force sets contain at least one frontier set (inclusion-exclusion, or a count of all 2^n)."""
    if len(frontier) > 16:
        return sum(1 for b in range(1 << n) if any(f & ~b == 0 for f in frontier))
    total = 0
    for r in range(1, len(frontier) + 1):
        for group in itertools.combinations(frontier, r):
            union = 0
            for f in group:
                union |= f
            total += (-1) ** (r + 1) * (1 << (n - union.bit_count()))
    return total


@dataclass(frozen=True)
class SearchResult:
    """All combinations in search order and the statistics."""

    combinations: tuple[Combination, ...]
    stats: SearchStats
    summary: CombinationSummary | None = None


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
    model: GraspModel,
    *,
    exhaustive: bool = False,
    tol: Tolerances = DEFAULT,
    warm: WarmStart | None = None,
    method: str = DEFAULT_METHOD,
    all_combinations: bool | None = None,
) -> SearchResult:
    """Determine every combination's admissibility and stability (Section III-D).

    ``method``: a name of ``solver.methods.METHODS`` (``"fast"`` or ``"reference"``; ``MethodError`` for
    another).  The reference decides problem (8) for every combination in order (and lists them all);
    the fast method decides it over the lattice from few LPs (``exact.lattice``).  ``warm`` carries what
    earlier searches of similar models learnt (see ``WarmStart``); without it every search starts cold.
    ``all_combinations``: list every combination (default: up to ``LIST_ALL_UP_TO`` fingers), else only
    those decided by their own problem (8) or solved by problem (5), and a summary of the rest.
    """
    lps = method_for(method, model, tol, warm)
    if method == "reference":
        return _one_by_one(model, lps, exhaustive)
    return _lattice_search(model, lps, exhaustive, tol, all_combinations)


def _one_by_one(model: GraspModel, lps: Method, exhaustive: bool) -> SearchResult:
    """The paper's search as written: problem (8) for every combination not pruned, in order."""
    t0 = time.perf_counter()
    n8 = n5 = 0
    timed_out = False
    admissible: list[tuple[int, tuple[int, ...]]] = []  # (index, force fingers) of the admissible ones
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
        for (idx, force, s8, modes), (r5, z, f_com) in zip(admitted, lps.solve_many([f for _, f, _, _ in admitted])):
            n5 += 1
            timed_out |= r5.status is LPStatus.TIME_LIMIT
            out[idx] = Combination(modes, False, z, f_com, s8, r5.status)
            admissible.append((idx, tuple(int(j) for j in force.nonzero()[0])))  # its force fingers
    combos = tuple(c for c in out if c is not None)
    assert len(combos) == len(order)
    return SearchResult(combos, SearchStats(n8, n5, time.perf_counter() - t0, timed_out, lps.handed_on))


def _lattice_search(
    model: GraspModel, lps: Method, exhaustive: bool, tol: Tolerances, all_combinations: bool | None
) -> SearchResult:
    """Problem (8) over the lattice (``exact.lattice``), problem (5) for the frontier level by level."""
    t0 = time.perf_counter()
    n = model.n
    lattice = InternalForceLattice(model, lps.internal_force, tol)
    ranks: dict[int, int] = {}

    def rank(b: int) -> int:
        if b not in ranks:
            ranks[b] = search_rank(b, n)
        return ranks[b]

    frontier = lattice.frontier(rank)
    front = [b for b, _ in frontier]
    if exhaustive:
        solve5 = sorted((b for b in range(1 << n) if any(f & ~b == 0 for f in front)), key=rank)
    else:
        solve5 = front
    results: dict[int, Stability] = {}
    # the frontier's masks all together (their checks share loops of pivots); the exhaustive search's
    # up-closure level by level (all 2^n at once would hold every mask's bases in memory together)
    groups = [[b for b in solve5 if b.bit_count() == level] for level in range(n + 1)] if exhaustive else [solve5]
    for group in groups:
        if group:
            masks = [np.array(mask_of_bits(b, n), dtype=bool) for b in group]
            results.update(zip(group, lps.solve_many(masks)))
    listing_all = all_combinations if all_combinations is not None else n <= LIST_ALL_UP_TO
    full = (1 << n) - 1

    def combination(b: int) -> Combination:
        modes = modes_of(mask_of_bits(b, n))
        if b in results:
            r5, z, f_com = results[b]
            own = lattice.decide(full & ~b)
            return Combination(modes, False, z, f_com, own.status, r5.status, index=rank(b))
        parent = None if exhaustive else next((f for f in front if f & ~b == 0), None)
        if parent is not None:
            return Combination(modes, False, None, (None,) * n, None, None, pruned=rank(parent), index=rank(b))
        own = lattice.decide(full & ~b)
        return Combination(modes, True, None, (None,) * n, own.status, None, index=rank(b))

    if listing_all:
        combos = tuple(combination(force_bits(m)) for m in search_order(n))
        summary = None
    else:
        decided = [full & ~p for p, d in lattice.decided.items() if d.internal]
        listed = sorted(set(solve5) | set(decided), key=rank)
        combos = tuple(combination(b) for b in listed)
        admissible = _up_closure_size(front, n)
        internal_decided = sum(1 for c in combos if c.internal_force)
        summary = CombinationSummary(
            total=1 << n,
            listed=len(combos),
            admissible=admissible,
            pruned=0 if exhaustive else admissible - len(front),
            internal_force=(1 << n) - admissible,
            internal_force_decided=internal_decided,
            witnesses=tuple(tuple(bits(w)) for w in lattice.stats.witnesses),
            refutations=len(lattice.stats.refutations),
        )
    timed_out = lattice.stats.timed_out or any(r.status is LPStatus.TIME_LIMIT for r, _, _ in results.values())
    stats = SearchStats(
        lattice.stats.decided,
        len(results),
        time.perf_counter() - t0,
        timed_out,
        lps.handed_on,
        lp8_by_lp=lattice.stats.by_lp,
    )
    return SearchResult(combos, stats, summary)


__all__ = [
    "LIST_ALL_UP_TO",
    "Combination",
    "CombinationSummary",
    "SearchResult",
    "SearchStats",
    "WarmStart",
    "internal_force_possible",
    "maximise_stability",
    "search",
]
