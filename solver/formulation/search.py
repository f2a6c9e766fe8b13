"""The search over mode combinations (Section III-D) with the two monotonicity properties.

Order: all fingers position-controlled first, then more and more force-controlled fingers
(``modes.search_order``).

Pruning (skipped unless ``exhaustive``): once a set A of force fingers is admissible, every superset S
of A

- is admissible too (property 2: internal force possible for S would make it possible for A, which has
  fewer force fingers), and
- has z(S) <= z(A) (property 1),

so S can never be the best (ties go to fewer force fingers) and neither LP is solved for it; it is
listed with ``pruned`` naming A.  So only the minimal admissible sets (the frontier) need problem (5).

``search_combinations(method)`` runs the search with a method (``formulation.method.Method``):

1. problem (8) over the lattice, as the method decides it (``Method.admissibility``): the frontier (the
   reference walks the combinations in search order, ``admissibility.InOrder``; the fast method finds
   the same frontier from few problems (8), ``solver.exact.lattice``);
2. problem (5) for the frontier (``Method.solve_many``; with ``exhaustive``, for every admissible
   combination, level by level);
3. the listing: every combination in search order (or, above ``LIST_ALL_UP_TO`` fingers, those decided
   by their own problem (8) or solved by problem (5), and a ``CombinationSummary`` of the rest).

``solver.search`` (``solver.methods``) is the same search with a method named by the table.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.formulation.admissibility import Admissibility
from solver.formulation.lp import LPStatus
from solver.formulation.method import Method, Stability
from solver.modes import Mode, fingers_of, force_bits, mask_of_bits, modes_of, search_order, search_rank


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
        """The number of force-controlled fingers."""
        return sum(m is Mode.FORCE for m in self.modes)

    @property
    def force(self) -> NDArray[np.bool_]:
        """The mode mask (n,) bool: True where the finger is force-controlled."""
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


def search_combinations(
    method: Method, *, exhaustive: bool = False, all_combinations: bool | None = None
) -> SearchResult:
    """Determine every combination's admissibility and stability (Section III-D) with ``method``.

    ``all_combinations``: list every combination (default: up to ``LIST_ALL_UP_TO`` fingers), else only
    those decided by their own problem (8) or solved by problem (5), and a summary of the rest.
    """
    t0 = time.perf_counter()
    n = method.model.n
    lattice = method.admissibility()
    rank = _ranks(n)
    front = [b for b, _ in lattice.frontier(rank)]
    if exhaustive:
        solve5 = sorted((b for b in range(1 << n) if any(f & ~b == 0 for f in front)), key=rank)
    else:
        solve5 = front
    results = _stabilities(method, solve5, n, exhaustive)
    listing = _Listing(n, rank, lattice, front, results, exhaustive)
    listing_all = all_combinations if all_combinations is not None else n <= LIST_ALL_UP_TO
    summary: CombinationSummary | None = None
    if listing_all:
        combos = tuple(listing.combination(force_bits(m)) for m in search_order(n))
    else:
        combos, summary = listing.compact(solve5)
    timed_out = lattice.stats.timed_out or any(r.status is LPStatus.TIME_LIMIT for r, _, _ in results.values())
    stats = SearchStats(
        lattice.stats.decided,
        len(results),
        time.perf_counter() - t0,
        timed_out,
        method.handed_on,
        lp8_by_lp=lattice.stats.by_lp,
    )
    return SearchResult(combos, stats, summary)


def _ranks(n: int) -> Callable[[int], int]:
    """Return ``search_rank(b, n)`` of force sets ``b``, each computed once.

    A plain dict: ``functools.cache`` costs more to set up than a small search asks of it.
    """
    known: dict[int, int] = {}

    def rank(b: int) -> int:
        r = known.get(b)
        if r is None:
            r = known[b] = search_rank(b, n)
        return r

    return rank


def _stabilities(method: Method, solve5: list[int], n: int, exhaustive: bool) -> dict[int, Stability]:
    """Problem (5) of the force sets ``solve5`` (bit masks).

    The frontier's masks go all together (their checks share loops of pivots); the exhaustive search's
    admissible sets level by level (all 2^n at once would hold every mask's bases in memory together).
    """
    results: dict[int, Stability] = {}
    groups = [[b for b in solve5 if b.bit_count() == level] for level in range(n + 1)] if exhaustive else [solve5]
    for group in groups:
        if group:
            masks = [np.array(mask_of_bits(b, n), dtype=bool) for b in group]
            results.update(zip(group, method.solve_many(masks), strict=True))
    return results


@dataclass(frozen=True)
class _Listing:
    """How the search lists a force set ``b`` (bit mask): solved, pruned, or with internal force."""

    n: int
    rank: Callable[[int], int]
    lattice: Admissibility
    front: list[int]
    results: dict[int, Stability]
    exhaustive: bool

    def combination(self, b: int) -> Combination:
        """List force set ``b`` as the search saw it."""
        n, rank, full = self.n, self.rank, (1 << self.n) - 1
        modes = modes_of(mask_of_bits(b, n))
        if b in self.results:
            r5, z, f_com = self.results[b]
            own = self.lattice.decide(full & ~b)
            return Combination(modes, False, z, f_com, own.status, r5.status, index=rank(b))
        parent = None if self.exhaustive else next((f for f in self.front if f & ~b == 0), None)
        if parent is not None:
            return Combination(modes, False, None, (None,) * n, None, None, pruned=rank(parent), index=rank(b))
        own = self.lattice.decide(full & ~b)
        return Combination(modes, True, None, (None,) * n, own.status, None, index=rank(b))

    def compact(self, solve5: list[int]) -> tuple[tuple[Combination, ...], CombinationSummary]:
        """List only the force sets solved by problem (5) or decided by their own problem (8); count the rest."""
        n, full, lattice = self.n, (1 << self.n) - 1, self.lattice
        decided = [full & ~p for p, d in lattice.decided.items() if d.internal]
        listed = sorted(set(solve5) | set(decided), key=self.rank)
        combos = tuple(self.combination(b) for b in listed)
        admissible = _up_closure_size(self.front, n)
        summary = CombinationSummary(
            total=1 << n,
            listed=len(combos),
            admissible=admissible,
            pruned=0 if self.exhaustive else admissible - len(self.front),
            internal_force=(1 << n) - admissible,
            internal_force_decided=sum(1 for c in combos if c.internal_force),
            witnesses=tuple(tuple(fingers_of(w)) for w in lattice.stats.witnesses),
            refutations=len(lattice.stats.refutations),
        )
        return combos, summary


__all__ = [
    "LIST_ALL_UP_TO",
    "Combination",
    "CombinationSummary",
    "SearchResult",
    "SearchStats",
    "search_combinations",
]
