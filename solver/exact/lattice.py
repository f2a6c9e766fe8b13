"""Problem (8) over the whole lattice of combinations, from few LPs: the frontier of minimal admissible sets.

Write a combination as its set F of force fingers (a bit mask, finger i =
bit i) and P for the position fingers, the rest.  Problem (8) asks whether
the environment and the fingers of P can squeeze the object.  It is monotone
in P (more position fingers, more columns), and its answers generalise:

- a **witness**, a solution k of problem (8) whose position fingers are W (its
  support), shows internal force for every P containing W, with the same k;
- a **Farkas certificate** y (from non-negative least squares, as
  ``internal_force_certificates.decide_by_certificate``), with its margin, refutes problem
  (8) for P and for every position set whose fingers' columns all keep the
  margin: a set C(y) >= P, so every subset of C(y) is admissible.

So a combination is admissible exactly when F meets every witness set (F is
a *transversal* of the witnesses), and by properties 1 and 2 only the minimal
admissible F (the frontier) can be ``best``.  The frontier is found by
Berge's incremental transversals: take the smallest minimal transversal T of
the witnesses known so far (T = {} first: all position); decide problem (8)
for it; admissible, it is on the frontier (every proper subset misses a known
witness); not, its witness joins the family and the transversals are updated.
When every minimal transversal is decided admissible they are the frontier:
each LP either confirms a frontier set or finds a new witness.  With many
fingers each new witness is first shrunk to a minimal one (a finger dropped
while the rest still squeeze the object): NNLS supports hold more fingers
than needed, and a smaller witness is met by fewer transversals.
"""

from __future__ import annotations

import functools
import heapq
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.formulation.admissibility import DecidedBy, Decision, LatticeStats
from solver.formulation.internal_force import scaled_internal_force_rows
from solver.formulation.lp import LPResult, LPStatus
from solver.mechanics.model import GraspModel
from solver.modes import fingers_of
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


#: Up to this many transversals ``add_witness`` works on Python integers, above on numpy arrays.
SMALL_FAMILY = 32

#: From this many fingers the frontier shrinks each witness it finds to a minimal one (fewer fingers: the
#: frontier is a handful of problems (8), and the shrinking's own problems cost about what they save).
MINIMAL_WITNESSES_FROM = 6


def add_witness(transversals: list[int], witness: int) -> list[int]:
    """Return the minimal transversals of a family with ``witness`` added, from those of the family (Berge).

    Those that meet the witness stay (and stay minimal); each T that misses it
    grows into T + {v} for v in the witness.  Such a set is not minimal only
    when it contains a kept transversal (which then holds v: it cannot lie in
    T, a transversal of the old family missing the witness); grown sets never
    contain one another.  ``transversals`` must be an antichain.
    """
    kept, _, grown = grow_transversals(transversals, witness)
    return kept + grown


def grow_transversals(transversals: list[int], witness: int) -> tuple[list[int], list[int], list[int]]:
    """Return ``add_witness`` in parts: (kept, missing, grown).

    The transversals that meet ``witness``, in order; those that miss it (no longer transversals); the new
    ones, sorted.  None of the grown is among the old (each contains one that missed the witness, and the
    old ones are an antichain).
    """
    if len(transversals) <= SMALL_FAMILY:  # plain integers: numpy's overhead dominates a few sets
        kept_small = [t for t in transversals if t & witness]
        missing_small = [t for t in transversals if not t & witness]
        grown_small: set[int] = set()
        for v in fingers_of(witness):
            b = 1 << v
            rest = [h & ~b for h in kept_small if h & b]  # a holder h lies in t + {v} iff h - {v} lies in t
            for t in missing_small:
                if not any(r & ~t == 0 for r in rest):
                    grown_small.add(t | b)
        return kept_small, missing_small, sorted(grown_small)
    arr = np.array(transversals, dtype=np.int64)
    hits = (arr & witness) != 0
    kept, missing = arr[hits], arr[~hits]
    bits = np.array([1 << v for v in fingers_of(witness)], dtype=np.int64)
    # every (missing T, kept h) at once: h lies in T + {v} iff h - T is the one finger v (h - T is never
    # empty: h meets the witness, T does not); ``covered`` per T: the fingers v for which some h does
    rest = kept[None, :] & ~missing[:, None]
    covered = np.bitwise_or.reduce(np.where(rest & (rest - 1) == 0, rest, 0), axis=1)
    grow = (covered[:, None] & bits[None, :]) == 0
    # Python integers, as the small path returns
    return kept.tolist(), missing.tolist(), sorted(set((missing[:, None] | bits[None, :])[grow].tolist()))


@functools.lru_cache(maxsize=64)
def _finger_of(m_k: int, n: int, s: int) -> NDArray[np.int64]:
    """(m_k + n s,): each column's finger (n: the environment's), for the supports of solutions (read-only)."""
    out = np.concatenate([np.full(m_k, n), np.arange(n).repeat(s)])
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=4096)
def _position_columns(m_k: int, n: int, s: int, position: int) -> NDArray[np.int64]:
    """Return problem (8)'s columns of the position fingers ``position`` (bit mask), read-only.

    The environment's, then each of those fingers' s, in order.
    """
    fingers = np.arange(m_k, m_k + n * s, dtype=np.int64).reshape(n, s)  # row i: finger i's
    out = np.concatenate([np.arange(m_k, dtype=np.int64), fingers[fingers_of(position)].ravel()])
    out.setflags(write=False)
    return out


class InternalForceLattice:
    """Decides problem (8) for the whole lattice of one model; ``frontier()`` the minimal admissible F.

    ``solve_lp`` settles a force mask by the LP where the certificates of
    non-negative least squares do not (a nearly feasible problem).
    """

    def __init__(
        self, model: GraspModel, solve_lp: Callable[[NDArray[np.bool_]], LPResult], tol: Tolerances = DEFAULT
    ) -> None:
        self.model, self.tol, self.solve_lp = model, tol, solve_lp
        self.n = model.n
        self.full = (1 << self.n) - 1
        self.rows = scaled_internal_force_rows(model)
        m_k, s = model.m_k, model.s
        self._dims = (m_k, self.n, s)
        self._finger_rows = self.rows[:, m_k:]
        self._finger_of = _finger_of(m_k, self.n, s)
        self._e = np.zeros(self.rows.shape[0])
        self._e[-1] = 1.0
        self.stats = LatticeStats()
        self.decided: dict[int, Decision] = {}  # position mask -> its own decision

    def _columns(self, position: int) -> NDArray[np.int64]:
        return _position_columns(*self._dims, position)

    def _support(self, k: FloatArray, columns: NDArray[np.int64]) -> int:
        """Return the position fingers carrying force in a solution k of problem (8) (over ``columns``)."""
        top = float(k.max(initial=0.0))
        used = columns[k > self.tol.support * max(top, 1.0)]
        carrying = np.zeros(self.n + 1, dtype=bool)
        carrying[self._finger_of.take(used)] = True
        out = 0
        for i in carrying[: self.n].nonzero()[0].tolist():
            out |= 1 << i
        return out

    def _refuted_set(self, y: FloatArray, bound: float) -> int:
        """C(y): the fingers each of whose columns keeps the Farkas margin (a^T y < bound)."""
        heights = (self._finger_rows.T @ y).reshape(self.n, self.model.s).max(axis=1)
        out = 0
        for i in np.flatnonzero(heights < bound):
            out |= 1 << int(i)
        return out

    def decide(self, position: int, witnesses: int | None = None) -> Decision:
        """Problem (8) for the position fingers ``position`` (bit mask).

        ``witnesses``: test only the first that many known witnesses (the frontier's sets miss every
        witness it found itself: a transversal meets each, so its position set holds none).
        """
        if position in self.decided:
            return self.decided[position]
        for c in self.stats.refutations:
            if position & ~c == 0:
                return Decision(False, LPStatus.INFEASIBLE, DecidedBy.REFUTATION)
        known = self.stats.witnesses if witnesses is None else self.stats.witnesses[:witnesses]
        for w in known:
            if w & ~position == 0:
                return Decision(True, LPStatus.OPTIMAL, DecidedBy.WITNESS)
        decision = self._settle(position)
        self.decided[position] = decision
        return decision

    def _settle(self, position: int) -> Decision:
        """Certificate by NNLS (generalised to the lattice) or, failing one, the LP."""
        self.stats.decided += 1
        cols = self._columns(position)
        Ac = self.rows.take(cols, axis=1)
        e = self._e
        if Ac.shape[1] == 0:
            self.stats.refutations.append(position)
            return Decision(False, LPStatus.INFEASIBLE, DecidedBy.CERTIFICATE)
        try:
            k, r = nnls(Ac, e, maxiter=50 * Ac.shape[1])
        except RuntimeError:
            return self._by_lp(position)
        if r <= self.tol.certificate:
            self.stats.witnesses.append(self._support(k, cols))
            return Decision(True, LPStatus.OPTIMAL, DecidedBy.CERTIFICATE)
        y = e - Ac @ k
        bound = float(y[-1]) - self.tol.farkas * float(np.abs(y).sum())  # y^T e, e = [0 .. 0, 1]
        if max(float((Ac.T @ y).max()), 0.0) < bound:  # Ac holds the environment's columns too
            more = self._refuted_set(y, bound) if position != self.full else 0
            self.stats.refutations.append(more | position)
            return Decision(False, LPStatus.INFEASIBLE, DecidedBy.CERTIFICATE)
        return self._by_lp(position)

    def _by_lp(self, position: int) -> Decision:
        force = np.array([not (position >> i) & 1 for i in range(self.n)], dtype=bool)
        res = self.solve_lp(force)
        self.stats.by_lp += 1
        if res.status is LPStatus.TIME_LIMIT:
            self.stats.timed_out = True
            self.stats.witnesses.append(position)  # conservative: internal force, generalised to no other set
            return Decision(True, res.status, DecidedBy.LP)
        if res.ok:
            self.stats.witnesses.append(self._support(res.x, np.arange(res.x.size, dtype=np.int64)))
            return Decision(True, res.status, DecidedBy.LP)
        self.stats.refutations.append(position)
        return Decision(False, res.status, DecidedBy.LP)

    def _least_witness(self, start: int) -> int:
        """Shrink the witness at ``start`` (the last one) to a minimal one; keep only it of those found since.

        Each finger in turn is dropped where the rest still squeeze the object (their own problem (8), a
        witness within them).  A minimal witness is met by fewer transversals, so the frontier needs
        fewer problems (8) (a 12-finger box's NNLS supports hold three to five fingers where one or two
        would do).  Every witness found on the way contains the final one, which replaces them; no
        known witness lies in a subset of the frontier's position set (it meets none), so only the
        refutations are scanned.
        """
        witnesses = self.stats.witnesses
        w = witnesses[start]
        for i in fingers_of(w):
            if not (w >> i) & 1:
                continue  # gone with an earlier finger
            smaller, found = w & ~(1 << i), len(witnesses)
            d = self.decide(smaller, 0)
            if d.internal and d.status is LPStatus.OPTIMAL:  # shown (a time limit's guess does not shrink it)
                w = witnesses[-1] if len(witnesses) > found else smaller
        witnesses[start:] = [w]
        return w

    def order_key(self, mask: int) -> tuple[int, int]:
        """Return a key that sorts force sets as ``modes.search_order`` does.

        By size, then lexicographically by their fingers (for sets of one size, the set whose least differing
        finger is smaller comes first: its bit-reversed mask is the larger).
        """
        return mask.bit_count(), -int(format(mask, f"0{self.n}b")[::-1], 2)

    def frontier(self, rank: Callable[[int], int]) -> list[tuple[int, Decision]]:
        """Return the minimal admissible force sets (bit masks) in the order of ``rank``, with their decisions.

        The transversals wait in a heap in the order of ``rank`` (kept by ``order_key``, cheaper); one
        that a new witness replaced is skipped when it comes up (``retired`` holds those: a set that
        misses a witness is never a transversal again).
        """
        transversals: list[int] = [0]
        retired: set[int] = set()  # transversals a witness replaced: never transversals again
        key = self.order_key
        heap = [(key(0), 0)]
        confirmed: dict[int, Decision] = {}
        before = len(self.stats.witnesses)  # those found here join the transversals' family
        while heap:
            _, t = heapq.heappop(heap)
            if t in retired or t in confirmed:
                continue
            d = self.decide(self.full & ~t, before)
            if not d.internal:
                confirmed[t] = d
                continue
            assert d.by is not DecidedBy.WITNESS, "a transversal's position set met a known witness"
            witness = self.stats.witnesses[-1]
            if self.n >= MINIMAL_WITNESSES_FROM:
                witness = self._least_witness(len(self.stats.witnesses) - 1)
            assert witness & t == 0, "a witness outside the transversal's position set"
            kept, missing, grown = grow_transversals(transversals, witness)
            transversals = kept + grown
            retired.update(missing)
            for g in grown:
                heapq.heappush(heap, (key(g), g))
        return sorted(((t, confirmed[t]) for t in transversals), key=lambda td: rank(td[0]))
