"""One mode mask's cutting-plane run: its blocks' system, the cuts so far, the master's point, the probe.

``cutting_plane.CuttingPlane`` drives one ``MaskRun`` per mask (the method is described there): the run
asks for each check of its blocks (``CheckRequest``), settles what the pivots left open by NNLS, keeps the
valid cuts and moves to the master's next optimum.  ``Unsettled``: the run cannot settle its mask (the
caller hands it on); ``Infeasible``: the cuts exclude every z >= 0 with margin.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.exact import master
from solver.exact.block_simplex import PIVOTS, BlockAnswer, BlockBases
from solver.formulation.lp import LPResult, LPStatus

if TYPE_CHECKING:
    from solver.exact.cutting_plane import CuttingPlane

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The first probe: z = PROBE max(1, |c_0|); multiplied by PROBE while no cut bounds z (at most PROBE_TRIES times).
PROBE = 100.0
PROBE_TRIES = 3

#: Pivots per block at a probe: enough for some cuts that bound z (a probe only has to bound the master,
#: not to settle blocks), so blocks still open there get no NNLS; more pivots cost more than the cuts they add.
PROBE_PIVOTS = 5

#: Above this many rows of B (more than four fingers) a probe pivots ``rows`` times: a few pivots of a
#: larger block seldom reach a ray, and every block a probe leaves open costs an NNLS call instead.
PROBE_ROWS = 10

#: A probe ends early once, after at least PROBE_ENOUGH[0] pivots, no more than the share PROBE_ENOUGH[1] of
#: a mask's blocks is still open (neither certified nor cut): the later pivots of a probe cost as much as
#: the first and cut few blocks more, and the check at the master's optimum finds any cut still needed.
PROBE_ENOUGH: tuple[int, float] = (1, 0.7)


#: Above ``PROBE_ROWS`` rows a check at the master's point pivots CHECK_ROWS times as often as B has rows:
#: a block of many fingers seldom ends within ``PIVOTS`` pivots, and every block left open costs an
#: NNLS call (some 130 µs at 16 fingers) and gives a weaker cut than a ray.
CHECK_ROWS = 2


def check_pivots(rows: int) -> int:
    """Pivots per block at a check of blocks of ``rows`` rows at the master's point."""
    return PIVOTS if rows <= PROBE_ROWS else max(PIVOTS, CHECK_ROWS * rows)


def probe_pivots(rows: int) -> int:
    """Pivots per block at a probe of blocks of ``rows`` rows."""
    return PROBE_PIVOTS if rows <= PROBE_ROWS else max(PROBE_PIVOTS, rows)


class CheckRequest(NamedTuple):
    """One check a mask's run needs.

    Its blocks' bases, right-hand sides (N, rows), scales (N,), the pivots and whether the blocks keep the bases
    they end in (a named tuple: one is made every round, cheaply).
    """

    bases: BlockBases
    b: FloatArray
    scale: FloatArray
    pivots: int
    keep: bool
    enough: tuple[int, float] | None = None  # a probe's early end (``PROBE_ENOUGH``)


class Infeasible(Exception):
    """The cuts exclude every z >= 0 with margin: problem (5) of this mask is infeasible."""


class Unsettled(Exception):
    """The method cannot settle this mask (``status``, ``reason``): the caller hands it on."""

    def __init__(self, status: LPStatus, reason: str) -> None:
        super().__init__(reason)
        self.status, self.reason = status, reason


class MaskRun:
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
        self.B, within = plane.generators(force)  # ``block_generators``' B, taken from the model's P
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
        bases = plane.bases_for(force, self.B, self.c_f.copy(), within)  # the blocks' z = 0 right-hand side
        if bases is None:
            raise Unsettled(LPStatus.ERROR, "no regular basis")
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
        """Start from the rays of a similar model's cuts (a warm start).

        Those valid for this B are cuts here too (checked as every new cut is); when they bound z the probe is
        skipped.
        """
        try:
            self.add_cuts([carried])
        except Unsettled:  # none valid here
            return
        if self.bounded:
            self.next_master()

    def request(self) -> CheckRequest:
        """Return the check of every block at the current (z, f)."""
        b = self.A * self.z
        b += self.c_f
        ab = np.abs(b)
        scale = np.maximum(1.0, ab[np.arange(self.N), ab.argmax(axis=1)])
        if self.probing:  # the probe's bases are a poor start near the optimum: not kept
            return CheckRequest(self.bases, b, scale, probe_pivots(self.bases.rows), False, PROBE_ENOUGH)
        return CheckRequest(self.bases, b, scale, check_pivots(self.bases.rows), True)

    def settle(self, ask: CheckRequest, answer: BlockAnswer) -> list[FloatArray]:
        """Send the blocks the pivots left open to NNLS (in place in ``answer``); return the new cuts' rays.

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
                raise Unsettled(LPStatus.ERROR, "NNLS did not converge") from None
            if res_j <= self.tol.certificate * ask.scale[j]:
                ok[j] = True
                K[j, slice(None) if columns is None else columns] = xj
            elif not found[j]:  # (a cut block's own cut is among ``new`` already)
                new.append((ask.b[j] - self.B @ xj)[None, :])
        return new

    def probe_further(self, why: str) -> None:
        """Probe at PROBE times the last z, or give up (``why``) after PROBE_TRIES or once past probing."""
        if not self.probing or self.tries == PROBE_TRIES:
            raise Unsettled(LPStatus.ERROR, why)
        self.tries += 1
        self.z *= PROBE

    def optimal(self, answer: BlockAnswer, rounds: int, t0: float) -> LPResult:
        """Every block certified at the master's optimum: (z, f, k_1..k_N) solves problem (5)."""
        if not self.settled_master:  # feasible, but z is not known to be the master's optimum
            raise Unsettled(LPStatus.ERROR, "the HiGHS master's vertex could not be solved for exactly")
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
            raise Unsettled(LPStatus.ERROR, "blocks neither certified nor cut")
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
                raise Unsettled(LPStatus.ERROR, "no valid cut")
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
        """Solve max z  s.t.  z h_e + g_e^T f_free <= r_e,  0 <= f_free <= f_max: the next point to check."""
        self.probing = False
        free, f, tol = self.free, self.f, self.tol
        if len(free) <= 1:
            out = master.closed_form(self.H, self.G, self.r_e, free, self.model.f_max, tol.cut, f[free], tol.peak)
        else:
            if self.several is None:
                self.several = master.SeveralCommands(self.model, self.force, free, tol)
            out, self.settled_master = self.several.solve(self.H, self.G, self.r_e)
        if out is None:
            if master.cuts_exclude(self.H, self.G, self.r_e, self.model.f_max[free], self.tol.infeasible_margin):
                raise Infeasible()
            raise Unsettled(LPStatus.INFEASIBLE, "the cuts admit no z >= 0")
        self.stalled = out[0] == self.z and np.array_equal(out[1], f[free])  # the new cuts did not move it
        self.z, f_free = out
        self.f = f.copy()
        self.f[free] = f_free
        self.c_f[6:][free] = f_free


__all__ = [
    "CHECK_ROWS",
    "PROBE",
    "PROBE_ENOUGH",
    "PROBE_PIVOTS",
    "PROBE_ROWS",
    "PROBE_TRIES",
    "CheckRequest",
    "Infeasible",
    "MaskRun",
    "Unsettled",
    "check_pivots",
    "probe_pivots",
]
