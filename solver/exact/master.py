"""The master problem of the cutting planes (``cutting_plane``): the largest z the cuts found so far allow.

    maximise z  s.t.  z h_e + g_e^T f <= r_e   (every cut e),   lo <= f <= hi,   z >= 0        (master)

over u = (z, f), f : (k,) the free commands [N], h_e >= 0 (``cutting_plane``'s cuts).  By k:

- ``closed_form`` (k <= 1): phi(f) = min_e (r_e - g_e f) / h_e is concave and piecewise linear, and
  ``master_peak`` walks it to its peak;
- ``DualSimplex`` (any k): a dense dual simplex on the rows (cuts and bounds), kept across the rounds of
  the method.  New cuts are appended rows, so the last optimal basis stays dual feasible and each round
  goes on from it.  Its vertex is solved for in float64 and checked: OPTIMAL only when every row holds
  to ``tol.rounding`` and every dual is >= 0 to it;
- ``highs_master`` with ``master_vertex``: the same LP in HiGHS (the fallback where the dual simplex
  gives no answer), its optimal basis's vertex solved for in float64 the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.exact.blocks import relaxation_start
from solver.formulation.lp import LPAppend, LPStatus
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class MasterResult:
    """The master's answer: ``z`` and ``f`` : (k,) [N] meaningful when ``status`` is OPTIMAL.

    ``pivots``: dual simplex pivots of this solve.  ``detail``: why, when not OPTIMAL.
    """

    status: LPStatus
    z: float
    f: FloatArray
    pivots: int
    detail: str = ""


class DualSimplex:
    """The master for k free commands by a dense dual simplex, kept across rounds (``add`` then ``solve``).

    Rows ``A u <= r`` over u = (z, f) : (1 + k,): first the bounds (a cap on
    z, then f_i <= hi_i, -f_i <= -lo_i, -z <= 0), then the cuts in the order
    added.  A basis is 1 + k rows with A_B regular and duals
    lambda = A_B^-T e_z >= 0; it starts on the cap and the upper bounds of f
    (A_B = I).  The cap, 2 max(0, Z) + 1 with Z an upper bound on z that the
    first bounding cut implies on the box, is never tight at an optimum.
    Each pivot takes in the row broken most (relative to its norm) and
    lets go of the basic row that keeps the duals >= 0 (the ratio test; among
    ties the largest pivot).
    """

    def __init__(self, lo: FloatArray, hi: FloatArray, tol: Tolerances = DEFAULT) -> None:
        k = len(lo)
        self.k, self.tol = k, tol
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        eye = np.eye(k)
        self._A = np.zeros((2 + 2 * k, 1 + k))  # cap, f <= hi, -f <= -lo, -z <= 0
        self._A[0, 0] = 1.0
        self._A[1 : 1 + k, 1:] = eye
        self._A[1 + k : 1 + 2 * k, 1:] = -eye
        self._A[1 + 2 * k, 0] = -1.0
        self._r = np.concatenate([[np.nan], self.hi, -self.lo, [0.0]])  # the cap: set at the first solve
        self._norm = np.ones(len(self._r))
        self.basis = np.arange(1 + k)
        self._inv = np.eye(1 + k)
        self.pivots = 0

    @property
    def rows(self) -> int:
        """The number of cuts the simplex holds."""
        return len(self._r)

    def add(self, H: FloatArray, G: FloatArray, r: FloatArray) -> None:
        """Append cuts z H_e + G_e f <= r_e (H : (e,), G : (e, k), r : (e,))."""
        new = np.column_stack([H, G])
        self._A = np.concatenate([self._A, new])
        self._r = np.concatenate([self._r, r])
        norm = np.maximum(np.sqrt((new * new).sum(axis=1)), _TINY)  # _TINY: a guard against a zero row
        self._norm = np.concatenate([self._norm, norm])

    def _cap(self, flat_below: float) -> bool:
        """Set the cap on z from the cuts with h_e > ``flat_below``; False when none bounds z."""
        cuts = self._A[2 + 2 * self.k :]
        h, G, r = cuts[:, 0], cuts[:, 1:], self._r[2 + 2 * self.k :]
        steep = h > flat_below
        if not steep.any():
            return False
        least = np.minimum(G * self.lo, G * self.hi).sum(axis=1)  # min over the box of g_e^T f
        bound = float(((r[steep] - least[steep]) / h[steep]).min())
        if not np.isfinite(bound):
            return False
        self._r[0] = 2.0 * max(bound, 0.0) + 1.0
        return True

    def solve(self, flat_below: float = DEFAULT.cut, limit: int | None = None) -> MasterResult:
        """Go on from the last basis to the optimum over every row added so far.

        ``flat_below``: a cut with h_e above it bounds z (the cap's source);
        ``limit``: pivots at most (default 4 (rows + 1 + k) + 20).
        """
        k, A, r, tol = self.k, self._A, self._r, self.tol
        if np.isnan(r[0]) and not self._cap(flat_below):
            return MasterResult(LPStatus.ERROR, float("nan"), np.zeros(k), 0, "no cut bounds z")
        limit = 4 * (len(r) + 1 + k) + 20 if limit is None else limit
        basis, inv = self.basis, self._inv
        pivots_made = 0
        refreshed = False
        top = np.maximum.reduce
        scale_r = max(1.0, float(top(np.abs(r))))

        def stop(status: LPStatus, detail: str, z: float = float("nan"), f: FloatArray | None = None) -> MasterResult:
            self.basis, self._inv = basis, inv  # the next solve goes on from here
            self.pivots += pivots_made
            return MasterResult(status, z, np.zeros(k) if f is None else f, pivots_made, detail)

        while True:
            u = inv @ r[basis]
            s = A @ u - r
            i = int((s / self._norm).argmax())
            if s[i] <= tol.rounding * max(scale_r, float(top(np.abs(u)))):
                # a candidate: the vertex and duals solved for afresh, then checked
                AB = A[basis]
                try:
                    u = np.linalg.solve(AB, r[basis])
                    lam = np.linalg.solve(AB.T, np.eye(1 + k)[0])
                except np.linalg.LinAlgError:
                    return stop(LPStatus.ERROR, "singular basis")
                room = tol.rounding * max(scale_r, float(top(np.abs(u))))
                if float(top(A @ u - r)) <= room and float(lam.min()) >= -tol.rounding * max(
                    1.0, float(top(np.abs(lam)))
                ):
                    return stop(LPStatus.OPTIMAL, "", max(float(u[0]), 0.0), np.clip(u[1:], self.lo, self.hi))
                if refreshed:
                    return stop(LPStatus.ERROR, "the vertex breaks a row or a dual after a refresh")
                # the updates drifted: start again from A_B^-1
                inv, refreshed = np.asarray(np.linalg.inv(AB), dtype=np.float64), True
                continue
            if pivots_made == limit:
                return stop(LPStatus.ITERATION_LIMIT, f"{limit} pivots")
            w = A[i] @ inv  # A_i = sum_j w_j A_B_j
            lam = inv[0]  # lambda = A_B^-T e_z
            up = (w > tol.rounding * float(top(np.abs(w)))).nonzero()[0]
            if not len(up):  # lambda - t w >= 0 for every t >= 0 while the dual objective falls: infeasible
                return stop(LPStatus.INFEASIBLE, "the cuts admit no z >= 0")
            t = np.maximum(lam[up], 0.0) / w[up]
            tie = t <= float(t.min()) * (1.0 + tol.rounding)
            j = int(up[tie][w[up][tie].argmax()])  # among ties, the largest pivot
            e = w.copy()
            e[j] -= 1.0
            inv = inv - np.outer(inv[:, j], e / w[j])  # A_B with row j replaced by A_i (Sherman-Morrison)
            basis = basis.copy()
            basis[j] = i
            pivots_made += 1


def master_peak(
    c: FloatArray, s: FloatArray, lo: float, hi: float, start: float | None = None, peak: float = DEFAULT.peak
) -> tuple[float, float]:
    """Maximise phi(f) = min_e (c_e + s_e f) over f in [lo, hi]; return the maximum and the leftmost f at it.

    A walk along the concave, piecewise linear phi from ``start`` (lo when
    None; the last master's f is a good one): at f the slope to the right is
    the least slope of the lines attaining the minimum; while it is positive,
    move right to the next crossing of a line with a smaller slope.  Where
    phi does not rise to the right of ``start``, walk left instead while it
    does not fall to the left (the leftmost maximiser).  Lines within ``peak`` times the data's scale
    of the minimum attain it (``Tolerances.peak``).
    """
    return _walk(c, s, lo, hi, start, peak)


#: The least slope difference a step divides by: a line not attaining the minimum is above it by more than
#: ``Tolerances.peak`` (1e-13), so its crossing is then beyond 1e277, past any bound (and the division cannot overflow).
_TINY = 1e-290


def _walk(c: FloatArray, s: FloatArray, lo: float, hi: float, start: float | None, peak: float) -> tuple[float, float]:
    # ufunc reductions called directly (the array methods add a Python layer; this runs every round)
    top, low = np.maximum.reduce, np.minimum.reduce
    scale = max(
        float(top(np.abs(c), initial=0.0)), float(top(np.abs(s), initial=0.0)) * max(abs(lo), abs(hi), 1.0), 1.0
    )
    eps = peak * scale
    f = lo if start is None else min(max(float(start), lo), hi)
    v = c + s * f
    m = float(low(v))
    slopes = s[v <= m + eps]  # of the lines attaining the minimum
    if f > lo and float(low(slopes)) <= 0.0:
        return _walk_left(c, s, lo, f, eps, v, m, slopes)
    for _ in range(len(c) + 2):
        slope = float(low(slopes))  # the slope to the right
        if slope <= 0.0 or f >= hi:
            return m, f
        lower = s < slope
        s_lower = s[lower]
        if not len(s_lower):
            return float(low(c + s * hi)), hi
        step = float(low((v[lower] - m) / np.maximum(slope - s_lower, _TINY)))
        f = min(f + max(step, 0.0), hi)
        v = c + s * f
        m = float(low(v))
        slopes = s[v <= m + eps]
    return m, f


def _walk_left(
    c: FloatArray, s: FloatArray, lo: float, f: float, eps: float, v: FloatArray, m: float, slopes: FloatArray
) -> tuple[float, float]:
    """``master_peak`` from a point where phi does not rise to the right: left while it does not fall.

    ``v`` = c + s f, ``m`` its minimum and ``slopes`` those of the lines attaining it, at the start f.
    """
    top, low = np.maximum.reduce, np.minimum.reduce
    for _ in range(len(c) + 2):
        slope = float(top(slopes))  # the slope to the left
        if slope > 0.0 or f <= lo:
            return m, f
        higher = s > slope
        s_higher = s[higher]
        if not len(s_higher):
            return float(low(c + s * lo)), lo
        step = float(low((v[higher] - m) / np.maximum(s_higher - slope, _TINY)))
        f = max(f - max(step, 0.0), lo)
        v = c + s * f
        m = float(low(v))
        slopes = s[v <= m + eps]
    return m, f


def command_interval(
    g: FloatArray,
    room: FloatArray,
    lo: float,
    hi: float,
    flat_below: float = 0.0,
    flat_room: FloatArray | None = None,
) -> tuple[float, float] | None:
    """{f in [lo, hi] : g_e f <= room_e for every e}, one command's interval, or None when it is empty.

    A cut with |g_e| <= ``flat_below`` does not bound f; it must have room_e >= -``flat_room``_e (0 when
    None) or no f holds.
    """
    flat = np.abs(g) <= flat_below
    if flat.any() and np.any(room[flat] < (0.0 if flat_room is None else -flat_room[flat])):
        return None
    up, down = g > flat_below, g < -flat_below
    high = min(hi, float((room[up] / g[up]).min(initial=np.inf)))
    low = max(lo, float((room[down] / g[down]).max(initial=-np.inf)))
    return None if low > high else (low, high)


def closed_form(
    H: FloatArray,
    G: FloatArray,
    r: FloatArray,
    free: IntArray,
    f_max: FloatArray,
    flat_below: float,
    start: FloatArray | None = None,
    peak: float = DEFAULT.peak,
) -> tuple[float, FloatArray] | None:
    """Return the master with at most one free command, in closed form (None when infeasible).

    A cut with h_e <= ``flat_below`` is used as g_e f <= r_e (it implies that, as z h_e >= 0).
    ``start`` (the free command's last value) is where ``master_peak`` starts its walk.
    """
    lo, hi = (0.0, float(f_max[free[0]])) if len(free) else (0.0, 0.0)
    g = G[:, 0] if len(free) else np.zeros(len(H))
    if float(np.minimum.reduce(H, initial=np.inf)) <= flat_below:
        flat = H <= flat_below
        # cuts without z bound the command alone: g f <= r
        interval = command_interval(g[flat], r[flat], lo, hi)
        if interval is None:
            return None
        lo, hi = interval
        steep = ~flat
        if not steep.any():
            return None
        H, g, r = H[steep], g[steep], r[steep]
    c = r / H
    f0 = float(start[0]) if start is not None and len(start) else None
    z, f = master_peak(c, -g / H, lo, hi, f0, peak)
    if not z >= 0.0 and not z >= -flat_below * max(1.0, float(np.abs(c).max())):
        return None
    z = max(z, 0.0)  # a rounding below the bound z >= 0 (the blocks are checked there all the same)
    return z, np.array([f]) if len(free) else np.zeros(0)


def highs_master(
    session: highs.HighsSession, H: FloatArray, G: FloatArray, r: FloatArray, free: IntArray, n: int
) -> tuple[float, FloatArray] | None:
    """Return the master as a HiGHS LP over [z, f_com_1..n] (the new cuts appended as rows)."""
    coef = np.zeros((len(H), 1 + n))
    coef[:, 0] = H
    coef[:, 1 + free] = G
    nz = coef != 0.0
    starts = np.zeros(len(H), dtype=np.int32)
    np.cumsum(nz.sum(axis=1)[:-1], out=starts[1:])
    session.append(
        LPAppend(
            first_row=session.shape[0],
            row_lower=np.full(len(H), -np.inf),
            row_upper=r,
            row_starts=starts,
            row_index=np.nonzero(nz)[1].astype(np.int32),
            row_value=coef[nz],
            col_lower=np.zeros(0),
            col_upper=np.zeros(0),
            col_starts=np.zeros(0, dtype=np.int32),
            col_index=np.zeros(0, dtype=np.int32),
            col_value=np.zeros(0),
        )
    )
    res = session.solve()
    if not res.ok:
        return None
    lo, hi = session.lp.col_lower[1 + free], session.lp.col_upper[1 + free]
    return max(float(res.x[0]), 0.0), np.clip(res.x[1 + free], lo, hi)  # HiGHS keeps bounds to 1e-7


def master_vertex(
    session: highs.HighsSession,
    H: FloatArray,
    G: FloatArray,
    r: FloatArray,
    free: IntArray,
    tol: Tolerances = DEFAULT,
) -> tuple[float, FloatArray] | None:
    """Return the vertex of the HiGHS master's optimal basis, solved for in float64: (z, f_free), or None.

    The session holds max z s.t. z H_e + G_e f_free <= r_e (every cut, in
    order), z >= 0 and the commands' bounds.  Its nonbasic columns sit on a
    bound and its nonbasic rows hold with equality; those rows give the basic
    columns.  None when they do not (a singular system), or when the vertex
    breaks a cut or a bound by more than ``tol.rounding`` (HiGHS's basis is
    then feasible only to its tolerance).
    """
    col_status, rows = session.basis_status()
    cols = np.concatenate([[0], 1 + free])
    status = col_status[cols]
    if len(rows) != len(H):
        return None
    lo, hi = session.lp.col_lower[cols], session.lp.col_upper[cols]
    basic = status == highs.BasisStatus.BASIC
    u = np.where(status == highs.BasisStatus.UPPER, hi, np.where(status == highs.BasisStatus.LOWER, lo, 0.0))
    A = np.column_stack([H, G])
    tight = (rows != highs.BasisStatus.BASIC).nonzero()[0]
    if len(tight) != int(np.count_nonzero(basic)) or not np.isfinite(u[~basic]).all():
        return None
    if len(tight):
        At = A[tight]
        try:
            u[basic] = np.linalg.solve(At[:, basic], r[tight] - At[:, ~basic] @ u[~basic])
        except np.linalg.LinAlgError:
            return None
    scale = max(1.0, float(np.abs(r).max(initial=0.0)), float(np.abs(u).max(initial=0.0)))
    room = tol.rounding * scale
    if float((A @ u - r).max(initial=-np.inf)) > room or (u < lo - room).any() or (u > hi + room).any():
        return None
    u = np.clip(u, lo, hi)
    return max(float(u[0]), 0.0), u[1:]


class SeveralCommands:
    """The master of one run with two or more free commands.

    It is solved by ``DualSimplex`` and, from the first round that gives no answer (a pivot limit, a singular basis,
    a vertex that fails its check), by HiGHS (``highs_master`` at feasibility tolerance ``tol.master``, then
    ``master_vertex``).
    """

    def __init__(self, model: GraspModel, force: NDArray[np.bool_], free: IntArray, tol: Tolerances = DEFAULT) -> None:
        self.model, self.force, self.free, self.tol = model, force, free, tol
        self.simplex: DualSimplex | None = DualSimplex(np.zeros(len(free)), model.f_max[free], tol)
        self.session: highs.HighsSession | None = None
        self._given = 0  # cuts given to the dual simplex
        self._loaded = 0  # cuts loaded into HiGHS

    def solve(self, H: FloatArray, G: FloatArray, r: FloatArray) -> tuple[tuple[float, FloatArray] | None, bool]:
        """Solve the master over every cut so far (H, G, r in order; those not seen yet are appended).

        Returns ((z, f_free) or None where the cuts admit no z >= 0, exact).  ``exact`` False: HiGHS's vertex
        could not be solved for, and z is put onto the cuts at HiGHS's commands (no claim of optimality may rest
        on it).
        """
        if self.simplex is not None:
            self.simplex.add(H[self._given :], G[self._given :], r[self._given :])
            self._given = len(H)
            got = self.simplex.solve(self.tol.cut)
            if got.status is LPStatus.OPTIMAL:
                return (got.z, got.f), True
            if got.status is LPStatus.INFEASIBLE:
                return None, True
            self.simplex = None  # HiGHS from here on
        if self.session is None:
            self.session = highs.HighsSession(relaxation_start(self.model, self.force), self.tol)
            self.session.set_option("primal_feasibility_tolerance", self.tol.master)
            self.session.set_option("dual_feasibility_tolerance", self.tol.master)
        out = highs_master(
            self.session, H[self._loaded :], G[self._loaded :], r[self._loaded :], self.free, self.model.n
        )
        self._loaded = len(H)
        if out is None:
            return None, True
        # HiGHS keeps the cuts and bounds to its feasibility tolerance (1e-7), which can be much of a small
        # z: its basis's vertex, solved for exactly, is the master's optimum
        exact = master_vertex(self.session, H, G, r, self.free, self.tol)
        if exact is not None:
            return exact, True
        steep = H > self.tol.cut  # no exact vertex: z onto the cuts at HiGHS's commands
        on_cuts = float(((r - G @ out[1])[steep] / H[steep]).min())
        return (max(min(out[0], on_cuts), 0.0), out[1]), False


def cuts_exclude(H: FloatArray, G: FloatArray, r: FloatArray, hi: FloatArray, margin: float) -> bool:
    """Tell whether cuts z h_e + g_e^T f <= r_e (h_e >= 0) admit no z >= 0 with 0 <= f <= ``hi``.

    For k <= 1 free commands, even with every r_e loosened by ``margin`` max(1, |r_e|, |g_e| hi).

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
    return command_interval(g, room, 0.0, top) is None
