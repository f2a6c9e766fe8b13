"""Problem (5) around a known optimum, by the blocks' checks: the f_com band's ends and the limiting vertex.

The analysis of a plan (``solver.analysis``) asks two things of problem (5)
at the commands ``f*`` of ``best`` (its value z*), which its LP forms answer
with a whole HiGHS LP over the 76 vertex blocks each.  Both only move one
number through the blocks' systems ``B k = c_0 + F f + z a_j, k >= 0``
(``cutting_plane``), so the same checks and facet cuts settle them exactly:

- **A band end** (``band.band_lp``): the largest (or least) command f_i, the
  others held at f*, with every block feasible at z = z_floor.  Each cut
  rho of a block reads z_floor h + g_i f_i <= r - g_others^T f_others: one
  bound on f_i.  Kelley's method in one variable: start at the far end of
  [0, f_max_i], check every block there, move f_i to the nearest bound the
  cuts give, until every block is certified.  At the end f_i is feasible (so
  at most the true end) and the optimum over valid cuts (so at least it):
  exact, with the same proof as the cutting-plane method.
- **The limiting vertex** (``limiting``): a block j with max{z : block j
  feasible at f*} = z*.  Every block is feasible at (z*, f*); checked at
  z*(1 + ``tol.binding``) from the bases found there, the blocks cut are
  the binding ones (to that relative margin), and the least index is taken.

Whatever this cannot settle (no regular basis, ``ROUNDS`` rounds, a master
bound that crosses, no block cut at the limit) comes back as a status other
than OPTIMAL, and the caller solves the LP form instead.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.exact.block_simplex import PIVOTS, check_groups
from solver.exact.cutting_plane import ROUNDS, CuttingPlane
from solver.exact.cutting_run import MaskRun, Unsettled
from solver.exact.master import command_interval
from solver.formulation.lp import LPResult, LPStatus
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Checks (of ``PIVOTS`` pivots each) at the optimum before the limiting vertex is handed on.
CHECKS_AT_OPTIMUM = 4


@dataclass(frozen=True)
class LimitingVertex:
    """The vertex of eq. (9) whose block binds at the commands (``index``, -1 unless OPTIMAL)."""

    status: LPStatus
    index: int
    reason: str = ""


class FixedCommands:
    """Problem (5) of mode mask ``force`` (n,) bool near commands ``f_com`` (n,) [N] (force fingers' entries)."""

    def __init__(self, model: GraspModel, force: BoolArray, f_com: FloatArray, tol: Tolerances = DEFAULT) -> None:
        self.model, self.tol = model, tol
        self.force = np.asarray(force, dtype=bool)
        self.f_star = np.where(self.force, np.nan_to_num(np.asarray(f_com, dtype=float)), 0.0)
        self.plane = CuttingPlane(model, tol)
        self._run: MaskRun | None = None

    def _fresh_run(self, z: float, f: FloatArray) -> MaskRun:
        """Return the mask's cutting-plane run placed at (z, f): every force finger's command a cut column.

        Its cuts hold at every (z, f) (facets of the blocks' cone), so each question starts from all found.
        """
        if self._run is None:
            self._run = MaskRun(self.plane, self.force, None)  # raises Unsettled without a regular basis
        run = self._run
        run.probing, run.stalled, run.settled_master = False, False, True
        self._place(run, z, f)
        return run

    @staticmethod
    def _place(run: MaskRun, z: float, f: FloatArray) -> None:
        run.z = z
        run.f = f.copy()
        run.c_f[6:][run.force] = f[run.force]

    def band_end(self, i: int, z_floor: float, upward: bool) -> LPResult:
        """Find a band end: max (``upward``) or min f_i [N], the others at f*, every block feasible at ``z_floor``.

        ``objective`` is the end, ``x`` (1 + n,) z_floor and the commands there (the first columns of problem
        (5)).
        """
        t0 = time.perf_counter()
        try:
            return self._band_end(i, z_floor, upward, t0)
        except Unsettled as why:
            return LPResult(why.status, np.zeros(0), float("nan"), 0, time.perf_counter() - t0, why.reason)

    def _band_end(self, i: int, z_floor: float, upward: bool, t0: float) -> LPResult:
        if not self.force[i]:
            raise ValueError(f"band_end: finger {i} is position-controlled")
        f_max = float(self.model.f_max[i])
        run = self._fresh_run(z_floor, self.f_star)
        p = int(np.flatnonzero(run.free == i)[0])
        others = np.flatnonzero(run.free != i)
        self._move(run, i, p, others, z_floor, f_max, upward)  # the far end, or the cuts' bound on it
        for rnd in range(ROUNDS):
            ask = run.request()
            answer = check_groups([ask.bases], [ask.b], [ask.scale], PIVOTS, True)[0]
            rays = run.settle(ask, answer)
            if np.count_nonzero(answer.ok) == run.N:
                x = np.concatenate([[z_floor], run.f])
                return LPResult(
                    LPStatus.OPTIMAL,
                    x,
                    float(run.f[i]),
                    0,
                    time.perf_counter() - t0,
                    f"fixed commands: {rnd + 1} rounds, {run.n_cuts} cuts",
                )
            run.add_cuts(rays)
            self._move(run, i, p, others, z_floor, f_max, upward)
        raise Unsettled(LPStatus.ITERATION_LIMIT, f"{ROUNDS} rounds")

    def _move(
        self, run: MaskRun, i: int, p: int, others: NDArray[np.int64], z_floor: float, f_max: float, upward: bool
    ) -> None:
        """Return the master in one variable.

        It moves f_i to the end of [0, f_max_i] that the cuts allow, each cut read as z_floor h + g_i f_i +
        g_others^T f_others <= r (the other commands at f*).
        """
        room = run.r_e - z_floor * run.H - run.G[:, others] @ run.f[run.free[others]]
        cut = self.tol.cut
        interval = command_interval(run.G[:, p], room, 0.0, f_max, cut, cut * np.maximum(1.0, np.abs(run.r_e)))
        if interval is None:
            raise Unsettled(LPStatus.INFEASIBLE, "the cuts leave no command at z_floor")
        new = interval[1] if upward else interval[0]
        run.stalled = new == run.f[i]
        f = self.f_star.copy()
        f[i] = new
        self._place(run, z_floor, f)

    def limiting_vertex(self, z: float) -> LimitingVertex:
        """Return the least j whose block is cut at z (1 + ``tol.binding``), every block certified at (z, f*)."""
        try:
            run = self._fresh_run(z, self.f_star)
            for _ in range(CHECKS_AT_OPTIMUM):  # from the start basis; pivots go on from where they ended
                ask = run.request()
                answer = check_groups([ask.bases], [ask.b], [ask.scale], PIVOTS, True)[0]
                if np.count_nonzero(answer.cut):  # infeasible at z* to rounding: binding already
                    return LimitingVertex(LPStatus.OPTIMAL, int(np.flatnonzero(answer.cut)[0]))
                if np.count_nonzero(answer.ok) == run.N:
                    break
            else:
                return LimitingVertex(LPStatus.ERROR, -1, "blocks not certified at z*")
            self._place(run, z * (1.0 + self.tol.binding), self.f_star)
            ask = run.request()
            answer = check_groups([ask.bases], [ask.b], [ask.scale], PIVOTS, False)[0]
        except Unsettled as why:
            return LimitingVertex(why.status, -1, why.reason)
        cut = np.flatnonzero(answer.cut)
        if not len(cut):
            return LimitingVertex(LPStatus.ERROR, -1, "no block cut just above z*")
        return LimitingVertex(LPStatus.OPTIMAL, int(cut[0]))


__all__ = ["FixedCommands", "LimitingVertex"]
