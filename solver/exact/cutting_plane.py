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

Facet cuts make this converge fast: on the paper's scenarios the first
master optimum is z* itself in half of the combinations and within 5 % in
the others, and one or two more checks end it.  The
first round *probes* at a large z (every block infeasible, at most
``PROBE_PIVOTS`` pivots each, the blocks' bases left as they were), so that
the master starts bounded.  A warm start (``warm.FastStore``) carries the blocks' final bases
to the next search of a model of the same dimensions (a drag); the cuts are
the model's own and are not carried.  Whatever the method cannot settle (a block
neither certified nor cut after ``PIVOTS`` pivots and NNLS, a master without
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
import weakref
from collections.abc import Generator, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.errors import SolverError
from solver.exact import master
from solver.exact.block_simplex import (
    PIVOTS,
    BlockAnswer,
    BlockBases,
    Columns,
    check_groups,
    check_together,
    initial_basis,
)
from solver.exact.blocks import block_generators, block_rhs
from solver.exact.mirror import Mirrors
from solver.exact.warm import Dims, FastStore, Mask, mask_key
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import layout_of, stability_block, wrench_row_scale
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Rounds of the cutting-plane method before the combination is handed to ``vertex_generation``.
ROUNDS = 20

#: The first probe: z = PROBE max(1, |c_0|); multiplied by PROBE while no cut bounds z (at most PROBE_TRIES times).
PROBE = 100.0
PROBE_TRIES = 3

#: Pivots per block at a probe: enough for some cuts that bound z; blocks still open there get no NNLS
#: (5 was the fastest of 2 to 6 over the paper's and the generated scenarios).
PROBE_PIVOTS = 5

#: Above this many rows of B (more than four fingers) a probe pivots ``rows`` times: five pivots of an
#: 18-row block seldom reach a ray, and every block left open went to NNLS (12 fingers: 380 NNLS calls;
#: 16 fingers 1,195).  rows - 4 and rows - 2 were measured too: the same within noise.
PROBE_ROWS = 10

#: A probe ends early once, after at least PROBE_ENOUGH[0] pivots, no more than the share PROBE_ENOUGH[1] of
#: a mask's blocks is still open (neither certified nor cut): the later pivots of a probe cost as much as
#: the first and cut few blocks more, and the check at the master's optimum finds any cut still needed.
#: (1, 0.7) took 8-11 % of the instructions off maps of the paper's pinches and 0.4 % off its plans
#: (docs/performance.md).
PROBE_ENOUGH: tuple[int, float] = (1, 0.7)


def probe_pivots(rows: int) -> int:
    """Pivots per block at a probe of blocks of ``rows`` rows."""
    return PROBE_PIVOTS if rows <= PROBE_ROWS else max(PROBE_PIVOTS, rows)


class CheckRequest(NamedTuple):
    """One check a mask's run needs: its blocks' bases, right-hand sides (N, rows), scales (N,), the pivots
    and whether the blocks keep the bases they end in (a named tuple: one is made every round, cheaply)."""

    bases: BlockBases
    b: FloatArray
    scale: FloatArray
    pivots: int
    keep: bool
    enough: tuple[int, float] | None = None  # a probe's early end (``PROBE_ENOUGH``)


#: The most cut rays a warm start carries from a mask's run to the next search of it (the latest ones).
RAYS_KEPT = 48


#: ``LPResult.detail`` of a mask whose cuts leave no z >= 0 with margin: INFEASIBLE, settled here.
PROVED_INFEASIBLE = "cutting planes: the cuts admit no z >= 0 (with margin)"


def cuts_exclude(H: FloatArray, G: FloatArray, r: FloatArray, hi: FloatArray, margin: float) -> bool:
    """Whether cuts z h_e + g_e^T f <= r_e (h_e >= 0) admit no z >= 0 with 0 <= f <= ``hi`` (k <= 1 free
    commands), even with every r_e loosened by ``margin`` max(1, |r_e|, |g_e| hi).

    z = 0 is the most room the cuts leave (h_e >= 0), so the cuts' system is infeasible exactly when
    g_e^T f <= r_e has no solution in the box.  The loosening covers what HiGHS's tolerance and a cut
    valid only to ``tol.cut`` could let through: where it matters the mask is handed on instead.
    """
    k = G.shape[1]
    if k > 1 or not len(r):
        return False
    g = G[:, 0] if k else np.zeros(len(r))
    top = float(hi[0]) if k else 0.0
    room = r + margin * np.maximum(np.maximum(1.0, np.abs(r)), np.abs(g) * top)
    return master.command_interval(g, room, 0.0, top) is None


#: ``LPResult.detail`` of every mask of a model that no contact forces hold in equilibrium even at z = 0.
NO_EQUILIBRIUM = "cutting planes: no equilibrium even at z = 0 (a cut of the all-position block)"


def no_equilibrium(P: FloatArray, c: FloatArray, tol: Tolerances) -> bool:
    """Whether ``P k = c, k >= 0`` (the all-position block at z = 0: ``Columns.P``, ``c_position``) is
    refuted by a cut with margin: rho = the NNLS residual, scaled to max |rho_i| = 1, valid
    (P^T rho <= ``tol.cut`` max|P|) and broken by more than ``tol.infeasible_margin`` max(1, |c|).

    At z = 0 every vertex block is the same system, and a force finger's row (its command free in
    [0, f_max]) allows what a position finger's does (a slack): so no mask then has a feasible z >= 0.
    """
    if P.shape[1] == 0 or not (np.isfinite(P).all() and np.isfinite(c).all()):
        return False  # (the method hands such a model on: no regular basis)
    try:
        k, r = nnls(P, c, maxiter=50 * P.shape[1])
    except RuntimeError:
        return False
    big = max(float(np.abs(c).max(initial=0.0)), 1.0)
    if r <= tol.certificate * big:
        return False
    y = c - P @ k
    rho = y / float(np.abs(y).max())
    valid = float((P.T @ rho).max(initial=0.0)) <= tol.cut * max(float(np.abs(P).max(initial=0.0)), 1.0)
    return valid and float(rho @ c) > tol.infeasible_margin * big


class Prepared(NamedTuple):
    """What every mask's cutting planes of one model share: the wrench-row scale ``d`` (6,), the block's
    columns ``block``, the all-position block's columns ``P`` (``Columns.P``) and its z = 0 right-hand side
    ``c_position`` (6 + n,)."""

    d: FloatArray
    block: FloatArray
    P: FloatArray
    c_position: FloatArray


def prepared(model: GraspModel) -> Prepared:
    """``Prepared`` of ``model``, built once per model (kept while the model lives)."""
    known = _PREPARED.get(model)
    if known is None:
        d = wrench_row_scale(model)
        block = stability_block(model, d)
        position = np.zeros(model.n, dtype=bool)
        P = block_generators(model, position, d, block)
        c = block_rhs(model, position, 0.0, np.zeros(model.n), d, np.zeros(1, dtype=np.int64))[0]
        for a in (d, block, P, c):
            a.setflags(write=False)  # shared by every cutting plane of the model
        known = _PREPARED[model] = Prepared(d, block, P, c)
    return known


def model_without_equilibrium(model: GraspModel, tol: Tolerances = DEFAULT) -> bool:
    """Whether ``no_equilibrium`` refutes every mode mask of ``model`` at once: problem (5) is then
    infeasible for every combination, so no plan of the model has a stable mode.

    The check ``CuttingPlane.solve_many`` makes first, without the rest of its set-up (a stability map's
    finger where nothing holds the object: most points of a map).  Its verdict is kept with the model.
    """
    known = _EQUILIBRIUM.get(model)
    if known is not None and known[0] == tol:
        return known[1]
    prep = prepared(model)
    verdict = no_equilibrium(prep.P, prep.c_position, tol)
    _EQUILIBRIUM[model] = (tol, verdict)
    return verdict


#: ``prepared`` per model, and ``model_without_equilibrium``'s verdicts (with their tolerances): the model's
#: cutting planes reuse them.
_PREPARED: weakref.WeakKeyDictionary[GraspModel, Prepared] = weakref.WeakKeyDictionary()
_EQUILIBRIUM: weakref.WeakKeyDictionary[GraspModel, tuple[Tolerances, bool]] = weakref.WeakKeyDictionary()


class _Infeasible(Exception):
    """The cuts exclude every z >= 0 with margin: problem (5) of this mask is infeasible."""


class _Unsettled(Exception):
    """The method cannot settle this mask (``status``, ``reason``): the caller hands it on."""

    def __init__(self, status: LPStatus, reason: str) -> None:
        super().__init__(reason)
        self.status, self.reason = status, reason


class _Run:
    """One mask's method: its blocks' system b_j = c_0 + F f + z a_j, the cuts so far, the master's point.

    A cut rho's numbers come from one product rho^T [B | a_1..a_N | -(c_0 + F_fixed f_fixed) | F_free]
    (``cut_terms``): its validity (B^T rho <= 0), h = max_j rho^T a_j, the right-hand side and the free
    commands' coefficients.
    """

    def __init__(
        self, plane: CuttingPlane, force: BoolArray, f_com: FloatArray | None, carried: FloatArray | None = None
    ) -> None:
        m, tol, N = plane.model, plane.tol, plane.N
        self.model, self.tol, self.force, self.N, self.layout = m, tol, force, N, plane.layout
        fixed = f_com is not None
        self.f = np.where(force, np.nan_to_num(np.asarray(f_com, dtype=float)) if fixed else m.f_max / 2.0, 0.0)
        self.free = force.nonzero()[0] if not fixed else np.zeros(0, dtype=np.int64)
        self.B = block_generators(m, force, plane.d, plane.block)
        c0 = plane.c_position.copy()
        c0[6:][force] = 0.0  # a force finger's row: its command, in F f
        self.A = plane.A
        self.c_f = c0.copy()  # c_0 + F f
        self.c_f[6:][force] = self.f[force]
        self.width = width = self.B.shape[1]
        terms = np.zeros((len(c0), width + N + 1 + len(self.free)))
        terms[:, :width] = self.B
        terms[:, width : width + N] = plane.A.T
        terms[:, width + N] = -c0
        if fixed:  # commands given: they move to the cuts' right-hand side
            terms[6 + np.flatnonzero(force), width + N] -= self.f[force]
        terms[6 + self.free, width + N + 1 + np.arange(len(self.free))] = 1.0
        self.cut_terms = terms
        bases = plane.bases_for(force, self.B, self.c_f.copy())  # the blocks' z = 0 right-hand side
        if bases is None:
            raise _Unsettled(LPStatus.ERROR, "no regular basis")
        self.bases, self.pivots0 = bases, bases.pivots
        self.H, self.r_e, self.G = np.zeros(0), np.zeros(0), np.zeros((0, len(self.free)))  # the cuts
        self.n_cuts, self.bounded = 0, False
        self.several: master.SeveralCommands | None = None  # the master of two or more free commands
        # the first probe: far out, so that every block gives a cut (a probe just above the last optimum
        # of a warm start gives few, and the rounds after it take longer)
        self.z = PROBE * max(1.0, float(np.abs(c0).max()))
        self.probing, self.tries = True, 0
        self.stalled = False  # the last master gave the point before it again
        self.settled_master = True  # the last master's optimum is exact (``master``)
        self.rays: list[FloatArray] = []  # the valid cuts' rays (a warm start carries them to the next search)
        if carried is not None and len(carried) and not fixed:
            self.carry(carried)

    def carry(self, carried: FloatArray) -> None:
        """Start from the rays of a similar model's cuts (a warm start): those valid for this B are cuts
        here too (checked as every new cut is); when they bound z the probe is skipped."""
        try:
            self.add_cuts([carried])
        except _Unsettled:  # none valid here
            return
        if self.bounded:
            self.next_master()

    def request(self) -> CheckRequest:
        """The check of every block at the current (z, f)."""
        b = self.A * self.z
        b += self.c_f
        ab = np.abs(b)
        scale = np.maximum(1.0, ab[np.arange(self.N), ab.argmax(axis=1)])
        if self.probing:  # the probe's bases are a poor start near the optimum: not kept
            return CheckRequest(self.bases, b, scale, probe_pivots(self.bases.rows), False, PROBE_ENOUGH)
        return CheckRequest(self.bases, b, scale, PIVOTS, True)

    def settle(self, ask: CheckRequest, answer: BlockAnswer) -> list[FloatArray]:
        """The blocks the pivots left open go to NNLS (in place in ``answer``); the new cuts' rays.

        At a probe NNLS runs only when the pivots found no cut; after a master that did not move, the cut
        blocks go to NNLS too: their cuts were broken by less than the master can see (its rounding), so
        they are infeasible by at most that, and NNLS may certify them.
        """
        ok, K, found, columns = answer.ok, answer.K, answer.cut, answer.columns
        new = [answer.rays.take(found.nonzero()[0], axis=0)]
        settled = ok if self.stalled else ok | found
        if np.count_nonzero(settled) == self.N or (self.probing and np.count_nonzero(found)):
            return new
        for j in (~settled).nonzero()[0]:
            try:
                xj, res_j = nnls(self.B, ask.b[j], maxiter=50 * self.width)
            except RuntimeError:
                raise _Unsettled(LPStatus.ERROR, "NNLS did not converge") from None
            if res_j <= self.tol.certificate * ask.scale[j]:
                ok[j] = True
                K[j, slice(None) if columns is None else columns] = xj
            elif not found[j]:  # (a cut block's own cut is among ``new`` already)
                new.append((ask.b[j] - self.B @ xj)[None, :])
        return new

    def probe_further(self, why: str) -> None:
        """Probe at PROBE times the last z, or give up (``why``) after PROBE_TRIES or once past probing."""
        if not self.probing or self.tries == PROBE_TRIES:
            raise _Unsettled(LPStatus.ERROR, why)
        self.tries += 1
        self.z *= PROBE

    def optimal(self, answer: BlockAnswer, rounds: int, t0: float) -> LPResult:
        """Every block certified at the master's optimum: (z, f, k_1..k_N) solves problem (5)."""
        if not self.settled_master:  # feasible, but z is not known to be the master's optimum
            raise _Unsettled(LPStatus.ERROR, "the HiGHS master's vertex could not be solved for exactly")
        lay, K, columns = self.layout, answer.K, answer.columns
        x = np.zeros(lay.first + self.N * lay.width)
        x[0] = self.z
        x[1 : 1 + self.model.n] = self.f
        x[lay.first :] = (K[:, : lay.width] if columns is None else K[:, columns[: lay.width]]).reshape(-1)
        pivots, seconds = self.bases.pivots - self.pivots0, time.perf_counter() - t0
        note = f"cutting planes: {rounds} rounds, {self.n_cuts} cuts"
        return LPResult(LPStatus.OPTIMAL, x, self.z, pivots, seconds, note)

    def add_cuts(self, rays: list[FloatArray]) -> None:
        """Scale each ray to max |rho_i| = 1 and keep the valid ones (B^T rho <= ``tol.cut`` max|B|)."""
        Y = rays[0] if len(rays) == 1 else np.vstack(rays)
        if not len(Y):
            raise _Unsettled(LPStatus.ERROR, "blocks neither certified nor cut")
        width, N = self.width, self.N
        at = np.arange(len(Y))
        magnitude = np.abs(Y)
        cuts = Y @ self.cut_terms
        cuts /= magnitude[at, magnitude.argmax(axis=1)][:, None]
        on_B = cuts[:, :width]
        valid = on_B[at, on_B.argmax(axis=1)] <= self.tol.cut * self.bases.big
        n_valid = int(np.count_nonzero(valid))
        if n_valid < len(cuts):
            if not n_valid:
                raise _Unsettled(LPStatus.ERROR, "no valid cut")
            cuts, at = cuts[valid], at[:n_valid]
        self.n_cuts += n_valid
        self.rays.append(Y[valid] if n_valid < len(Y) else Y)
        on_vertices = cuts[:, width : width + N]
        h_new = on_vertices[at, on_vertices.argmax(axis=1)]
        self.H = np.concatenate([self.H, h_new])
        self.r_e = np.concatenate([self.r_e, cuts[:, width + N]])
        self.G = np.concatenate([self.G, cuts[:, width + N + 1 :]])
        self.bounded = self.bounded or float(np.maximum.reduce(h_new)) > self.tol.cut

    def next_master(self) -> None:
        """max z  s.t.  z h_e + g_e^T f_free <= r_e,  0 <= f_free <= f_max: the next point to check."""
        self.probing = False
        free, f, tol = self.free, self.f, self.tol
        if len(free) <= 1:
            out = master.closed_form(self.H, self.G, self.r_e, free, self.model.f_max, tol.cut, f[free], tol.peak)
        else:
            if self.several is None:
                self.several = master.SeveralCommands(self.model, self.force, free, tol)
            out, self.settled_master = self.several.solve(self.H, self.G, self.r_e)
        if out is None:
            if cuts_exclude(self.H, self.G, self.r_e, self.model.f_max[free], self.tol.infeasible_margin):
                raise _Infeasible()
            raise _Unsettled(LPStatus.INFEASIBLE, "the cuts admit no z >= 0")
        self.stalled = out[0] == self.z and np.array_equal(out[1], f[free])  # the new cuts did not move it
        self.z, f_free = out
        self.f = f.copy()
        self.f[free] = f_free
        self.c_f[6:][free] = f_free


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

    def bases_for(self, force: BoolArray, B: FloatArray, b_eq: FloatArray) -> BlockBases | None:
        """The blocks' bases of mask ``force``: kept from the last call, else warm, else from a start basis."""
        key = mask_key(force)
        if key not in self._bases:
            within = self._columns.of(force)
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
        """The method for one mask; yields each check it needs (``_drive`` runs them) and returns the result."""
        t0 = time.perf_counter()
        try:
            carried = None
            if self.warm is not None and f_com is None:
                carried = self.warm.rays.get((self._dims, mask_key(force)))
            run = _Run(self, force, f_com, carried)
            for rnd in range(ROUNDS):
                if time.perf_counter() - t0 > self.tol.lp_time_limit:  # one LP's limit holds for the method
                    raise _Unsettled(LPStatus.TIME_LIMIT, f"time limit after {rnd} rounds")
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
            raise _Unsettled(LPStatus.ITERATION_LIMIT, f"{ROUNDS} rounds")
        except _Infeasible:
            return LPResult(
                LPStatus.INFEASIBLE, np.zeros(0), float("nan"), 0, time.perf_counter() - t0, PROVED_INFEASIBLE
            )
        except _Unsettled as why:
            return LPResult(
                why.status, np.zeros(0), float("nan"), 0, time.perf_counter() - t0, f"cutting planes: {why.reason}"
            )


def _batches(asks: dict[int, CheckRequest]) -> dict[tuple[object, ...], list[int]]:
    """The requests that can share one loop of pivots: the same pivots and keep, B of as many rows, and the
    masks of one model on their shared columns; a mask asked twice gets a loop of its own."""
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


__all__ = [
    "NO_EQUILIBRIUM",
    "PIVOTS",
    "PROVED_INFEASIBLE",
    "ROUNDS",
    "BlockBases",
    "CheckRequest",
    "Columns",
    "CuttingPlane",
    "check_groups",
    "check_together",
    "cuts_exclude",
    "initial_basis",
    "model_without_equilibrium",
    "no_equilibrium",
]
