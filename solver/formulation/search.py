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
(``CombinationSolver.stability_many``; no combination prunes another of its
own level).  The answers are those of deciding every combination in order.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.errors import SolverError
from solver.exact import cutting_plane as cp
from solver.exact import vertex_generation as vg
from solver.exact.lattice import InternalForceLattice, bits
from solver.formulation.checks import check_internal_force, check_stability
from solver.formulation.internal_force import (
    build_internal_force_lp,
    decide_by_certificate,
    internal_force_bounds,
    scaled_internal_force_rows,
)
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import build_stability_lp, layout_of, stability_bounds
from solver.mechanics.model import GraspModel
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
    certificate, or ``lp8_by_lp`` of them by the LP); the others followed from
    a witness or a refutation (``exact.lattice``).
    """

    lp8_solved: int
    lp5_solved: int
    seconds: float
    timed_out: bool
    lp5_by_generation: int = 0
    lp8_by_lp: int = 0


@dataclass(frozen=True)
class SearchResult:
    """All combinations in search order and the statistics."""

    combinations: tuple[Combination, ...]
    stats: SearchStats
    summary: CombinationSummary | None = None


def _checked(res: LPResult, shape: tuple[int, int]) -> LPResult:
    if res.status is LPStatus.ERROR:
        raise SolverError(f"HiGHS could not solve an LP of shape {shape}: {res.detail}")
    return res


class WarmStart:
    """What earlier searches learnt, to start similar ones from (a drag moves the optimum little).

    Holds the vertex set of the constraint generation, the relaxation's
    optimal basis and the support libraries of the certificates
    (``vertex_generation``), and the full problem (5)'s bases; keyed by the
    model's dimensions (and mode mask), only used when they match.  Not
    thread-safe: give each session (each browser) its own.
    The values found are the same as without it (the optimum of an LP does
    not depend on the start), except that where an LP has several optimal
    f_com, another of them may be reported.
    """

    def __init__(self, capacity: int = 4096) -> None:
        self._bases: dict[tuple[object, ...], object] = {}
        self.capacity = capacity
        self.hits = 0

    def get(self, key: tuple[object, ...]) -> object | None:
        b = self._bases.get(key)
        self.hits += b is not None
        return b

    def put(self, key: tuple[object, ...], basis: object) -> None:
        if len(self._bases) >= self.capacity and key not in self._bases:
            self._bases.pop(next(iter(self._bases)))
        self._bases[key] = basis


class CombinationSolver:
    """Problems (8) and (5) of one model, each loaded once into HiGHS.

    Moving between combinations changes bounds only, so every solve after the
    first of its kind hot-starts from the previous basis.
    """

    def __init__(
        self,
        model: GraspModel,
        tol: Tolerances = DEFAULT,
        warm: WarmStart | None = None,
        generation: bool = True,
        certificates: bool = True,
    ) -> None:
        self.model = model
        self.certificates = certificates
        self.tol = tol
        self.warm = warm
        self.generation = generation
        self._generation: vg.VertexGeneration | None = None
        self._cutting: cp.CuttingPlane | None = None
        self._lp8: highs.HighsSession | None = None
        self._lp8_rows: NDArray[np.float64] | None = None
        self.handed_on = 0  # problems (5) that cutting planes handed to constraint generation
        self._lp5: highs.HighsSession | None = None
        self.layout = layout_of(model)

    def internal_force(self, force: NDArray[np.bool_]) -> LPResult:
        """Problem (8): OPTIMAL (feasible) means excessive internal force is possible.

        A certificate (``lp_internal.decide_by_certificate``) settles most
        combinations; the LP, loaded once and hot-started, settles the rest.
        """
        m = self.model
        if self.certificates:
            if self._lp8_rows is None:
                self._lp8_rows = scaled_internal_force_rows(m)
            res = decide_by_certificate(m, force, self.tol, self._lp8_rows)
            if res is not None:
                if self.tol.strict and res.ok:
                    check_internal_force(m, force, res.x, self.tol)
                return res
        if self._lp8 is None:
            self._lp8 = highs.HighsSession(build_internal_force_lp(m, force), self.tol)
        else:
            self._lp8.set_bounds(*internal_force_bounds(m, force))
        res = _checked(self._lp8.solve(), self._lp8.lp.shape)
        if self.tol.strict and res.ok:
            check_internal_force(m, force, res.x, self.tol)
        return res

    def stability(
        self, force: NDArray[np.bool_], f_com: NDArray[np.float64] | None = None
    ) -> tuple[LPResult, float | None, tuple[float | None, ...]]:
        """Problem (5): (result, z, f_com per finger); ``f_com`` given fixes the commands.

        Solved by cutting planes in (z, f_com) (``cutting_plane``); a
        combination that method cannot settle goes to constraint generation
        over the sphere vertices (``vertex_generation``, one loaded relaxation
        for every such combination).  Either way the result's ``x`` is a
        solution of the full problem (5), every block included.
        """
        return self.stability_many([force], [f_com])[0]

    def stability_many(
        self, forces: list[NDArray[np.bool_]], f_coms: list[NDArray[np.float64] | None] | None = None
    ) -> list[tuple[LPResult, float | None, tuple[float | None, ...]]]:
        """``stability`` for several combinations: the cutting planes check their blocks together.

        Each answer is the one ``stability`` gives alone (a level of the
        search shares only the loops of pivots, see ``cutting_plane.check_together``).
        """
        f_coms = f_coms if f_coms is not None else [None] * len(forces)
        if not self.generation:
            return [self._stability_full(force, fc) for force, fc in zip(forces, f_coms)]
        if self._cutting is None:
            self._cutting = cp.CuttingPlane(self.model, self.tol, self.warm)
        out = []
        for force, fc, res in zip(forces, f_coms, self._cutting.solve_many(forces, f_coms)):
            if not res.ok:  # not settled by cutting planes: constraint generation decides
                self.handed_on += 1
                if self._generation is None:
                    self._generation = vg.VertexGeneration(self.model, self.tol, self.warm)
                res = self._generation.solve(force, fc)
            out.append(self._finish(force, res, float(res.x[0]) if res.ok else None))
        return out

    def _finish(
        self, force: NDArray[np.bool_], res: LPResult, z: float | None
    ) -> tuple[LPResult, float | None, tuple[float | None, ...]]:
        m = self.model
        none: tuple[float | None, ...] = (None,) * m.n
        if res.status is LPStatus.UNBOUNDED:
            return res, math.inf, none
        if not res.ok:
            return res, None, none
        if self.tol.strict:
            check_stability(m, force, res.x, self.layout, self.tol)
        f_com_out = tuple(float(res.x[1 + i]) + 0.0 if force[i] else None for i in range(m.n))
        return res, float(res.x[0]), f_com_out

    def _stability_full(
        self, force: NDArray[np.bool_], f_com: NDArray[np.float64] | None = None
    ) -> tuple[LPResult, float | None, tuple[float | None, ...]]:
        """Problem (5) with every vertex block in one LP (no constraint generation)."""
        m = self.model
        if self._lp5 is None:
            self._lp5 = highs.HighsSession(build_stability_lp(m, force, f_com)[0], self.tol)
        else:
            self._lp5.set_bounds(*stability_bounds(m, force, f_com))
        key = ("lp5-full", self._lp5.lp.shape, tuple(bool(f) for f in force))
        if self.warm is not None and (basis := self.warm.get(key)) is not None:
            self._lp5.start_from(basis)  # type: ignore[arg-type]
        res = self._lp5.solve()
        if res.status is LPStatus.ERROR and vg.no_equilibrium(m, force, f_com, self.tol):
            res = LPResult(LPStatus.INFEASIBLE, np.zeros(0), float("nan"), res.iterations, res.seconds,
                           "no equilibrium (Farkas certificate)")
        res = _checked(res, self._lp5.lp.shape)
        if self.warm is not None and res.ok:
            self.warm.put(key, self._lp5.basis())
        return self._finish(force, res, float(res.x[0]) if res.ok else None)


def internal_force_possible(model: GraspModel, force: NDArray[np.bool_], tol: Tolerances = DEFAULT) -> LPResult:
    """Solve problem (8) for one combination: OPTIMAL (feasible) means internal force is possible."""
    return CombinationSolver(model, tol).internal_force(force)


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
    return CombinationSolver(model, tol).stability(force, f_com)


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


def search(
    model: GraspModel, *, exhaustive: bool = False, tol: Tolerances = DEFAULT, warm: WarmStart | None = None,
    all_combinations: bool | None = None,
) -> SearchResult:
    """Determine every combination's admissibility and stability (Section III-D).

    Problem (8) is decided over the whole lattice from few LPs
    (``exact.lattice``: witnesses and certificates generalise; the frontier of
    minimal admissible force sets); problem (5) is solved, level by level, for
    the frontier (every admissible combination when ``exhaustive``).
    ``warm`` carries optimal bases from earlier searches of similar models
    (see ``WarmStart``); without it every search starts cold.
    ``all_combinations``: list every combination (default: up to
    ``LIST_ALL_UP_TO`` fingers), else only the decided ones and a summary.
    """
    t0 = time.perf_counter()
    n = model.n
    lps = CombinationSolver(model, tol, warm)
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
    results: dict[int, tuple[LPResult, float | None, tuple[float | None, ...]]] = {}
    for level in range(n + 1):
        group = [b for b in solve5 if b.bit_count() == level]
        if group:
            masks = [np.array(mask_of_bits(b, n), dtype=bool) for b in group]
            results.update(zip(group, lps.stability_many(masks)))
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
            total=1 << n, listed=len(combos), admissible=admissible,
            pruned=0 if exhaustive else admissible - len(front), internal_force=(1 << n) - admissible,
            internal_force_decided=internal_decided,
            witnesses=tuple(tuple(bits(w)) for w in lattice.stats.witnesses),
            refutations=len(lattice.stats.refutations),
        )
    timed_out = lattice.stats.timed_out or any(r.status is LPStatus.TIME_LIMIT for r, _, _ in results.values())
    stats = SearchStats(lattice.stats.decided, len(results), time.perf_counter() - t0, timed_out, lps.handed_on,
                        lp8_by_lp=lattice.stats.by_lp)
    return SearchResult(combos, stats, summary)
