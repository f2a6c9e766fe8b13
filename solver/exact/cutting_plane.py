"""Problem (5) by cutting planes in (z, f_com): no LP over the vertex blocks at all.

For one mode mask every vertex block j of problem (5) is the same system

    B k = b_j(z, f) = c_0 + F f + z a_j,   k >= 0,

with B = ``block_generators`` (one block's rows, plus a slack column per
position finger), c_0 the z = 0, f = 0 right-hand side, F f the force
fingers' commands in their finger rows and a_j = [D l_j; 0] (D the
wrench-row scale).  Only (z, f) couple the blocks.  Farkas: a vector rho
with B^T rho <= 0 makes every feasible block satisfy rho^T b_j <= 0, so

    z h(rho) + rho_F^T f <= -rho^T c_0,   h(rho) = max_j rho^T a_j >= 0,     (cut)

holds at every feasible (z, f) of problem (5) (z >= 0, see ``stability``;
h >= 0 because the vertex set is symmetric).  ``CuttingPlane`` is Kelley's
method on these cuts:

1. the *master*: maximise z over the cuts found so far, 0 <= f <= f_max
   (``master``: closed form for at most one free command, else a dense dual
   simplex whose vertex is solved for and checked, or where it gives no
   answer a HiGHS LP at feasibility tolerance ``tol.master`` whose optimal
   basis's vertex is then solved for exactly);
2. at its optimum (z, f), every block is checked by dual simplex pivots
   (``block_simplex.BlockBases``, all 76 blocks at once in numpy, each from
   the basis it ended in last time): a block with a non-negative basic solution is
   *certified*; a block whose leaving row has no entering column gives
   y = e_p^T B_b^-1 with B^T y >= 0 and y^T b < 0, so rho = -y is a cut -
   and a facet of cone(B), since the other rows - 1 basic columns (linearly
   independent) lie on its hyperplane.
3. Stop when every block is certified: (z, f, k_1..k_N) is feasible, so
   z <= z*, and z is the master's optimum over valid cuts, so z >= z*.
   (HiGHS keeps rows only to its tolerance, which can be much of a small
   z, or leave a block refuted by less than it returning the same cut for
   ever: hence the exact vertex.  Where none can be solved for, z is put
   onto the cuts at HiGHS's command and no optimum is claimed.)

Facet cuts make this converge in few rounds: the first master optimum is
often z* itself or close to it, and one or two more checks end it.  The
first round *probes* at a large z (every block infeasible, at most
``PROBE_PIVOTS`` pivots each, the blocks' bases left as they were), so that
the master starts bounded.  A warm start (``warm.FastStore``) carries the blocks' final bases
to the next search of a model of the same dimensions (a drag); the cuts are
the model's own and are not carried.  Whatever the method cannot settle (a block
neither certified nor cut after its pivots (``cutting_run.check_pivots``) and NNLS, a master without
a cut bounding z or without an exact vertex, ``ROUNDS`` rounds, a numerically
singular basis) ends in a status other than OPTIMAL, and the caller solves the combination by
``vertex_generation`` instead.  So an OPTIMAL answer here always carries its
proof: the certified blocks and the cuts.

Mode masks that a symmetry of the model maps onto each other (``symmetry``:
a pinch and its mirror image, checked on problem (5)'s own rows) have the
same z: of each such pair on a level only the first is solved, and the
other takes its answer mapped, each of its blocks checked as a certificate
again (``mirror.Mirrors``; solved as usual where one fails).
"""

from __future__ import annotations

import time
from collections.abc import Generator, Sequence

import numpy as np
from numpy.typing import NDArray

from solver.errors import SolverError
from solver.exact.block_simplex import BlockAnswer, BlockBases, Columns, check_groups, initial_basis
from solver.exact.cutting_run import CheckRequest, Infeasible, MaskRun, Unsettled
from solver.exact.mirror import Mirrors
from solver.exact.shared_block import NO_EQUILIBRIUM, model_without_equilibrium, prepared
from solver.exact.warm import Dims, FastStore, Mask, mask_key
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import layout_of
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Rounds of the cutting-plane method before the combination is handed to ``vertex_generation``.
ROUNDS = 20

#: The most cut rays a warm start carries from a mask's run to the next search of it (the latest ones).
RAYS_KEPT = 48


#: ``LPResult.detail`` of a mask whose cuts leave no z >= 0 with margin: INFEASIBLE, settled here.
PROVED_INFEASIBLE = "cutting planes: the cuts admit no z >= 0 (with margin)"


class CuttingPlane:
    """Problem (5) of one model by cutting planes in (z, f_com); per mode mask the blocks' bases are kept.

    ``solve(force, f_com)`` returns an ``LPResult`` like ``VertexGeneration.solve``: OPTIMAL with ``x``
    holding every vertex block, or another status when the method could not settle the combination (see
    the module docstring), which the caller then hands on.  ``warm``: the blocks' bases at each mask's last
    optimum, from and for other searches of a model of the same dimensions.
    """

    def __init__(self, model: GraspModel, tol: Tolerances = DEFAULT, warm: FastStore | None = None) -> None:
        self.model, self.tol, self.warm = model, tol, warm
        self._dims: Dims = (model.n, model.m_k, model.s, len(model.l))
        self.layout = layout_of(model)
        self.N = len(model.l)
        prep = prepared(model)
        self.d, self.block = prep.d, prep.block
        self.A = np.zeros((self.N, 6 + model.n))  # b_j = c_0 + F f + z a_j: the a_j = [D l_j; 0]
        self.A[:, :6] = model.l * self.d[None, :]
        # the z = 0, f = 0 right-hand side with every finger position-controlled (f_max in its row)
        self.c_position = prep.c_position.copy()
        self._bases: dict[Mask, BlockBases | None] = {}
        self._columns = Columns(model, self.d, self.block, prep.P)  # every mask's B is taken from these
        self._mirrors = Mirrors(model, self._columns, self.d, self.block, tol)
        self._no_equilibrium: bool | None = None  # computed on the first solve with free commands

    def generators(self, force: BoolArray) -> tuple[FloatArray, tuple[Columns, IntArray]]:
        """Mask ``force``'s B (``block_generators``' numbers, P's columns) and where it lies in P (``Columns.of``)."""
        within = self._columns.of(force)
        return self._columns.P.take(within[1], axis=1), within

    def bases_for(
        self, force: BoolArray, B: FloatArray, b_eq: FloatArray, within: tuple[Columns, IntArray] | None = None
    ) -> BlockBases | None:
        """Return the blocks' bases of mask ``force``: kept from the last call, else warm, else from a start basis.

        ``within``: B's columns of P (``generators``), when known.
        """
        key = mask_key(force)
        if key not in self._bases:
            within = self._columns.of(force) if within is None else within
            stored = self.warm.block_bases.get((self._dims, key)) if self.warm is not None else None
            warm = None if stored is None or len(stored) != self.N else BlockBases.stored(B, stored, self.tol, within)
            if warm is not None:  # every block warm: no start basis needed
                self._bases[key] = warm
                return warm
            basis = initial_basis(B, b_eq, self.tol)
            bases = None if basis is None else BlockBases(B, basis, self.N, self.tol, stored, within)
            self._bases[key] = bases if bases is not None and bases.regular else None
        return self._bases[key]

    def _remember(self, key: Mask, basis: IntArray) -> None:
        """Keep the blocks' bases (N, rows) of mask ``key`` at its optimum for the next search (a warm start)."""
        if self.warm is not None:
            self.warm.block_bases.put((self._dims, key), basis.copy())

    def solve(self, force: BoolArray, f_com: FloatArray | None = None) -> LPResult:
        """Problem (5) for mode mask ``force`` (n,) bool; with ``f_com`` (n,) [N] the commands are fixed."""
        return self.solve_many([force], [f_com])[0]

    def solve_many(
        self, forces: Sequence[BoolArray], f_coms: Sequence[FloatArray | None] | None = None
    ) -> list[LPResult]:
        """``solve`` for several mode masks at once: their checks run together (``check_groups``).

        Each mask's answer is the one ``solve`` gives it alone (up to rounding: the products are grouped
        differently, which on a near-degenerate case can take a mask past ``ROUNDS``, and so to constraint
        generation, where alone it is not); only the loops of pivots are shared.  A mask that a symmetry of
        the model maps another one onto takes that one's answer, mapped and checked (``mirror``).
        """
        masks = [np.asarray(force, dtype=bool) for force in forces]
        given = list(f_coms) if f_coms is not None else [None] * len(masks)
        if all(fc is None for fc in given):
            if self._no_equilibrium is None:
                self._no_equilibrium = model_without_equilibrium(self.model, self.tol)
            if self._no_equilibrium:  # (most points of a map: a finger where nothing can hold the object)
                return [LPResult(LPStatus.INFEASIBLE, np.zeros(0), float("nan"), 0, 0.0, NO_EQUILIBRIUM) for _ in masks]
        images = self._mirrors.images(masks) if len(masks) > 1 and all(fc is None for fc in given) else {}
        first = [i for i in range(len(masks)) if i not in images]
        out = dict(zip(first, self._drive([self._run(masks[i], given[i]) for i in first])))
        for i, (j, sym) in images.items():
            mirrored = self._mirrors.answer(out[j], masks[i], sym)
            if mirrored is None:
                out[i] = self._drive([self._run(masks[i], None)])[0]
                continue
            out[i] = mirrored
            source = self._bases.get(mask_key(masks[j]))
            if self.warm is not None and source is not None:  # the image's bases for the next search (a drag)
                mapped = self._mirrors.bases(masks[j], source.basis, masks[i], sym)
                if mapped is not None:
                    self._remember(mask_key(masks[i]), mapped)
        return [out[i] for i in range(len(masks))]

    def _drive(self, runs: list[Generator[CheckRequest, BlockAnswer, LPResult]]) -> list[LPResult]:
        """Run the methods of several masks to their ends, their checks batched."""
        results: list[LPResult | None] = [None] * len(runs)
        asks: dict[int, CheckRequest] = {}

        def advance(i: int, answer: BlockAnswer | None) -> None:
            try:
                asks[i] = runs[i].send(answer) if answer is not None else next(runs[i])
            except StopIteration as stop:
                results[i] = stop.value

        for i in range(len(runs)):
            advance(i, None)
        if len(runs) == 1:  # alone: no batches to form
            while asks:
                ask = asks.pop(0)
                advance(0, check_groups([ask.bases], [ask.b], [ask.scale], ask.pivots, ask.keep, ask.enough)[0])
        while asks:
            pending = dict(asks)
            asks.clear()
            answers: dict[int, BlockAnswer] = {}
            for members in _batches(pending).values():
                same = pending[members[0]]
                group = [pending[i] for i in members]
                bases, rhs, scales = [g.bases for g in group], [g.b for g in group], [g.scale for g in group]
                outs = check_groups(bases, rhs, scales, same.pivots, same.keep, same.enough)
                answers.update(zip(members, outs))
            for i in sorted(answers):
                advance(i, answers[i])
        done = [r for r in results if r is not None]
        if len(done) != len(runs):
            raise SolverError("cutting planes: a run ended without a result")
        return done

    def _run(self, force: BoolArray, f_com: FloatArray | None) -> Generator[CheckRequest, BlockAnswer, LPResult]:
        """Run the method for one mask: yield each check it needs (``_drive`` runs them), return the result."""
        t0 = time.perf_counter()
        try:
            carried = None
            if self.warm is not None and f_com is None:
                carried = self.warm.rays.get((self._dims, mask_key(force)))
            run = MaskRun(self, force, f_com, carried)
            for rnd in range(ROUNDS):
                if time.perf_counter() - t0 > self.tol.lp_time_limit:  # one LP's limit holds for the method
                    raise Unsettled(LPStatus.TIME_LIMIT, f"time limit after {rnd} rounds")
                ask = run.request()
                answer = yield ask
                rays = run.settle(ask, answer)
                if np.count_nonzero(answer.ok) == self.N:
                    if run.probing:  # every block holds at the probe: z* is larger still
                        run.probe_further("every probe is feasible (z unbounded?)")
                        continue
                    result = run.optimal(answer, rnd + 1, t0)
                    self._remember(mask_key(force), run.bases.basis)
                    if self.warm is not None and f_com is None and run.rays:
                        self.warm.rays.put((self._dims, mask_key(force)), np.vstack(run.rays)[-RAYS_KEPT:])
                    return result
                run.add_cuts(rays)
                if not run.bounded:  # no cut bounds z yet
                    run.probe_further("no cut bounds z")
                    continue
                run.next_master()
            raise Unsettled(LPStatus.ITERATION_LIMIT, f"{ROUNDS} rounds")
        except Infeasible:
            return LPResult(
                LPStatus.INFEASIBLE, np.zeros(0), float("nan"), 0, time.perf_counter() - t0, PROVED_INFEASIBLE
            )
        except Unsettled as why:
            return LPResult(
                why.status, np.zeros(0), float("nan"), 0, time.perf_counter() - t0, f"cutting planes: {why.reason}"
            )


def _batches(asks: dict[int, CheckRequest]) -> dict[tuple[object, ...], list[int]]:
    """Return the requests that can share one loop of pivots.

    The same pivots and keep, B of as many rows, and the masks of one model on their shared columns; a mask asked
    twice gets a loop of its own.
    """
    batches: dict[tuple[object, ...], list[int]] = {}
    for i, ask in asks.items():
        within = ask.bases.within
        shared = batches.setdefault(
            (ask.pivots, ask.keep, ask.enough, ask.bases.rows, id(within[0]) if within is not None else id(ask.bases)),
            [],
        )
        if any(asks[j].bases is ask.bases for j in shared):
            batches[(ask.pivots, ask.keep, ask.enough, (i,))] = [i]
        else:
            shared.append(i)
    return batches


__all__ = ["PROVED_INFEASIBLE", "RAYS_KEPT", "ROUNDS", "CuttingPlane"]
