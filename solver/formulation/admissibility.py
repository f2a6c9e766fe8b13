"""Problem (8) over the lattice of combinations: which combinations are admissible (Section III-D).

Write a combination as its set F of force fingers, a bit mask (finger i = bit i), and P for the
position fingers, the rest.  Problem (8) asks whether the environment and the fingers of P can squeeze
the object; a combination is *admissible* when they cannot.  By property 2 every superset of an
admissible F is admissible, and by property 1 none is more stable; so only the *frontier*, the minimal
admissible sets, can be ``best``, and the search (``formulation.search``) solves problem (5) for them
alone.

A method (``formulation.method.Method``) says how it decides problem (8) over the lattice: its
``admissibility()`` is an ``Admissibility``.  ``InOrder`` (the reference method's) is the paper's walk:
every combination in search order, supersets of admissible ones skipped, each other one decided by its
own problem (8).  The fast method's (``solver.exact.lattice``) finds the same frontier from far fewer
problems (8).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from solver.formulation.lp import LPResult, LPStatus
from solver.modes import force_bits, search_order

BoolArray = NDArray[np.bool_]


class DecidedBy(enum.StrEnum):
    """How a problem (8) was settled: by this set's own certificate or LP, or generalised from another's."""

    CERTIFICATE = "certificate"
    LP = "lp"
    WITNESS = "witness"
    REFUTATION = "refutation"


@dataclass(frozen=True)
class Decision:
    """Problem (8) for one position set: ``internal`` force possible?  ``status`` as the LP would say it."""

    internal: bool
    status: LPStatus
    by: DecidedBy


@dataclass
class LatticeStats:
    """Problems (8) settled for their own position set, and what they showed.

    ``decided``: settled for their own set (``by_lp`` of them by the LP); ``witnesses``: position sets
    (bit masks) shown to squeeze the object, and so every set containing one; ``refutations``: position
    sets shown not to, and so none of their subsets; ``timed_out``: some LP stopped at its time limit.
    """

    decided: int = 0
    by_lp: int = 0
    witnesses: list[int] = field(default_factory=list)
    refutations: list[int] = field(default_factory=list)
    timed_out: bool = False


class Admissibility(Protocol):
    """Problem (8) decided over the whole lattice of one model (what the search asks of a method).

    ``decided``: position mask -> the decision of its own problem (8), for every set settled so far.
    """

    stats: LatticeStats
    decided: dict[int, Decision]

    def decide(self, position: int) -> Decision:
        """Decide problem (8) for the position fingers ``position`` (bit mask)."""
        ...

    def frontier(self, rank: Callable[[int], int]) -> list[tuple[int, Decision]]:
        """Find the minimal admissible force sets (bit masks), in the order of ``rank``, with their decisions."""
        ...


def decision_of(res: LPResult, stats: LatticeStats) -> Decision:
    """Read problem (8)'s LP result as a decision: OPTIMAL (feasible) is internal force.

    A time limit counts as internal force (the conservative answer) and is noted in ``stats``.
    """
    if res.status is LPStatus.TIME_LIMIT:
        stats.timed_out = True
        return Decision(True, res.status, DecidedBy.LP)
    return Decision(res.ok, res.status, DecidedBy.LP)


class InOrder:
    """``Admissibility`` by the paper's walk: problem (8) of each combination by its own LP, in search order.

    ``solve_lp`` decides problem (8) for a force mask (n,) bool (``Method.internal_force``).  Every
    decided set is listed in ``stats``: an internal-force one among the witnesses, an admissible one
    among the refutations.
    """

    def __init__(self, n: int, solve_lp: Callable[[BoolArray], LPResult]) -> None:
        self.n, self.solve_lp = n, solve_lp
        self.full = (1 << n) - 1
        self.stats = LatticeStats()
        self.decided: dict[int, Decision] = {}

    def decide(self, position: int) -> Decision:
        """Decide problem (8) for the position fingers ``position`` (bit mask) by its own LP, once."""
        known = self.decided.get(position)
        if known is not None:
            return known
        force = np.array([not (position >> i) & 1 for i in range(self.n)], dtype=bool)
        decision = decision_of(self.solve_lp(force), self.stats)
        self.stats.decided += 1
        self.stats.by_lp += 1
        (self.stats.witnesses if decision.internal else self.stats.refutations).append(position)
        self.decided[position] = decision
        return decision

    def frontier(self, rank: Callable[[int], int]) -> list[tuple[int, Decision]]:
        """Walk every combination in search order; skip the supersets of admissible ones (property 2).

        The admissible combinations the walk decides are the frontier, found in search order (which is
        the order of ``rank``: no two sets of one level contain one another).
        """
        admissible: list[tuple[int, Decision]] = []
        for mask in search_order(self.n):
            force = force_bits(mask)
            if any(a & ~force == 0 for a, _ in admissible):
                continue
            decision = self.decide(self.full & ~force)
            if not decision.internal:
                admissible.append((force, decision))
        return sorted(admissible, key=lambda fd: rank(fd[0]))


__all__ = ["Admissibility", "DecidedBy", "Decision", "InOrder", "LatticeStats", "decision_of"]
