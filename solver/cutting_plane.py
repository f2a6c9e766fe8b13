"""Problem (5) by cutting planes in (z, f_com): no LP over the vertex blocks at all.

For one mode mask every vertex block j of problem (5) is the same system

    B k = b_j(z, f) = c_0 + F f + z a_j,   k >= 0,

with B = ``block_generators`` (one block's rows, plus a slack column per
position finger), c_0 the z = 0, f = 0 right-hand side, F f the force
fingers' commands in their finger rows and a_j = [D l_j; 0] (D the
wrench-row scale).  Only (z, f) couple the blocks.  Farkas: a vector rho
with B^T rho <= 0 makes every feasible block satisfy rho^T b_j <= 0, so

    z h(rho) + rho_F^T f <= -rho^T c_0,   h(rho) = max_j rho^T a_j >= 0,     (cut)

holds at every feasible (z, f) of problem (5) (z >= 0, see ``lp_stability``;
h >= 0 because the vertex set is symmetric).  ``CuttingPlane`` is Kelley's
method on these cuts:

1. the *master*: maximise z over the cuts found so far, 0 <= f <= f_max
   (closed form for at most one free command, else a HiGHS LP of 1 + n
   columns);
2. at its optimum (z, f), every block is checked by dual simplex pivots
   (``BlockBases``, all 76 blocks at once in numpy, each from the basis it
   ended in last time): a block with a non-negative basic solution is
   *certified*; a block whose leaving row has no entering column gives
   y = e_p^T B_b^-1 with B^T y >= 0 and y^T b < 0, so rho = -y is a cut -
   and a facet of cone(B), since the other rows - 1 basic columns (linearly
   independent) lie on its hyperplane.
3. Stop when every block is certified: (z, f, k_1..k_N) is feasible, so
   z <= z*, and z is the master's optimum over valid cuts, so z >= z*
   (with the HiGHS master, to its feasibility tolerance: its z is put
   exactly onto the cuts at its f, else a block refuted by less than that
   tolerance would return the same cut for ever).

Facet cuts make this converge fast: on the paper's scenarios the first
master optimum is z* itself in half of the combinations and within 5 % in
the others, and one or two more checks end it.  The
first round *probes* at a large z (every block infeasible, at most
``PROBE_PIVOTS`` pivots each, the blocks' bases left as they were), so that
the master starts bounded.  A ``WarmStart`` carries the blocks' final bases
to the next search of a model of the same dimensions (a drag); the cuts are
the model's own and are not carried.  Whatever the method cannot settle (a block
neither certified nor cut after ``PIVOTS`` pivots and NNLS, a master without
a cut bounding z, ``ROUNDS`` rounds, a numerically singular basis) ends in a
status other than OPTIMAL, and the caller solves the combination by
``vertex_generation`` instead.  So an OPTIMAL answer here always carries its
proof: the certified blocks and the cuts.
"""

from __future__ import annotations

import time
from collections.abc import Generator, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.optimize import nnls

from . import highs
from .errors import SolverError
from .lp import LPAppend, LPResult, LPStatus
from .lp_stability import (
    block_generators,
    block_rhs,
    layout_of,
    relaxation_start,
    stability_block,
    wrench_row_scale,
)
from .model import GraspModel
from .tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Dual simplex pivots per block and check before the block is left to NNLS.
PIVOTS = 12

#: Rounds of the cutting-plane method before the combination is handed to ``vertex_generation``.
ROUNDS = 20

#: The first probe: z = PROBE max(1, |c_0|); multiplied by PROBE while no cut bounds z (at most PROBE_TRIES times).
PROBE = 100.0
PROBE_TRIES = 3

#: Pivots per block at a probe: enough for some cuts that bound z; blocks still open there get no NNLS.
#: 5 (measured against 6: ex2-pinch and ex2-top-side 5 % faster, generated 4 fingers 6 % faster, 6 and 8
#: fingers 6-9 % slower; 2-4 made ex2-pinch slower).
PROBE_PIVOTS = 5


def initial_basis(B: FloatArray, b: FloatArray, tol: Tolerances = DEFAULT) -> IntArray | None:
    """(rows,) columns of B forming a regular basis that contains the NNLS support for ``b`` (None when B
    has not full row rank).

    The support is completed by pivoted QR of the other columns, projected off its span.
    """
    rows, cols = B.shape
    if cols < rows:
        return None
    try:
        x, _ = nnls(B, b, maxiter=50 * cols)
    except RuntimeError:
        x = np.zeros(cols)
    support = np.flatnonzero(x > tol.support)  # NNLS keeps its passive columns independent
    if len(support) > rows:
        support = np.zeros(0, dtype=np.int64)
    need = rows - len(support)
    if need:
        others = np.ones(cols, dtype=bool)
        others[support] = False
        rest = np.flatnonzero(others)
        M = B[:, rest]
        if len(support):
            Q, _ = np.linalg.qr(B[:, support])
            M = M - Q @ (Q.T @ M)
        _, R, piv = scipy.linalg.qr(M, mode="economic", pivoting=True, check_finite=False)
        diag = np.abs(np.diag(R))[:need]
        if len(diag) < need or not diag.min(initial=np.inf) > 1e-9 * max(float(np.abs(B).max()), 1.0):
            return None
        support = np.concatenate([support, rest[piv[:need]]])
    return np.sort(support).astype(np.int64)


def _regular(inverse: NDArray[np.floating], A: NDArray[np.floating]) -> NDArray[np.bool_]:
    """(k,) which of the (k, r, r) ``inverse`` really invert ``A`` (a numerically regular basis)."""
    err = np.abs(inverse @ A - np.eye(A.shape[-1])).reshape(len(A), -1)
    return np.asarray(err[np.arange(len(A)), err.argmax(axis=1)] < 1e-9)  # NaN: not regular


def _inverses(B: FloatArray, bases: IntArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """(inverses (N, rows, rows), regular (N,)) of the bases ``bases`` (N, rows) of B (NaN where singular).

    Blocks share a few bases (about 10 of 76 at an optimum): each distinct one is inverted once.
    """
    N, rows = bases.shape
    width = B.shape[1]
    if float(width) ** rows < 2.0**62:
        key = bases @ (width ** np.arange(rows, dtype=np.int64))  # exact: the basis in base-width digits
        _, first, back = np.unique(key, return_index=True, return_inverse=True)
        distinct = bases[first]
    else:
        distinct, back = bases, np.arange(N)
    A = B[:, distinct].transpose(1, 0, 2)
    try:
        inv = np.asarray(np.linalg.inv(A), dtype=np.float64)
    except np.linalg.LinAlgError:  # an exactly singular one: the others one by one
        inv = np.full(A.shape, np.nan)
        for i, Ai in enumerate(A):
            try:
                inv[i] = np.linalg.inv(Ai)
            except np.linalg.LinAlgError:
                pass  # NaN: not regular
    return inv[back], _regular(inv, A)[back]


class BlockBases:
    """Batched dual simplex on ``B k = b_j, k >= 0`` for N blocks, each keeping its own basis between calls.

    ``B`` (rows, width); every block starts from ``basis`` (rows,) (regular).
    """

    def __init__(self, B: FloatArray, basis: IntArray, N: int, tol: Tolerances = DEFAULT,
                 bases: IntArray | None = None) -> None:
        self._share(B, tol)
        self.basis = np.empty((N, self.rows), dtype=np.int64)
        self.basis[:] = basis
        Bb = B[:, basis]
        try:
            start = np.linalg.inv(Bb)
        except np.linalg.LinAlgError:
            start = np.full((self.rows, self.rows), np.nan)
        self.inverse = np.empty((N, self.rows, self.rows))
        self.inverse[:] = start
        self.regular = bool(_regular(start[None], Bb[None])[0])  # False: the caller hands on
        if bases is not None and bases.shape == self.basis.shape and int(bases.max(initial=0)) < self.width:
            # a warm start: each block from the basis it ended in last time, where that basis is regular here
            inv, good = _inverses(B, bases)
            self.basis[good] = bases[good]
            self.inverse[good] = inv[good]

    @classmethod
    def stored(cls, B: FloatArray, bases: IntArray, tol: Tolerances = DEFAULT) -> BlockBases | None:
        """Every block from its stored basis (a warm start), or None unless all of them are regular here
        (then the caller starts from ``initial_basis``, warm where it can)."""
        if bases.ndim != 2 or bases.shape[1] != B.shape[0] or int(bases.max(initial=0)) >= B.shape[1]:
            return None
        inv, good = _inverses(B, bases)
        if not good.all():
            return None
        out = cls.__new__(cls)
        out._share(B, tol)
        out.basis, out.inverse = bases.copy(), inv
        out.regular = True
        return out

    def _share(self, B: FloatArray, tol: Tolerances) -> None:
        """What every block shares: B, its shape and scale, its columns for batched products."""
        self.B, self.tol = B, tol
        self.rows, self.width = B.shape
        self.big = max(float(np.abs(B).max(initial=0.0)), 1.0)
        self._BT = np.ascontiguousarray(B.T)[:, :, None]  # (width, rows, 1)
        self.pivots = 0

    def check(
        self, b: FloatArray, scale: FloatArray, pivots: int = PIVOTS, keep: bool = True
    ) -> tuple[NDArray[np.bool_], FloatArray, FloatArray]:
        """Certify or cut every block ``b`` (N, rows); ``scale`` (N,) = max(1, |b_j|).

        Returns (ok (N,), K (N, width), rays (N, rows)): K the coefficients of
        the certified blocks (B K_j = b_j within ``tol.certificate`` scale_j,
        K_j >= 0), rays the cut rho (B^T rho <= 0, rho^T b_j > 0) of the
        blocks shown infeasible, zero rows elsewhere.  A block neither
        certified nor cut after ``pivots`` pivots has zero rows in both.  With
        ``keep`` False the blocks keep the bases they had (after a probe far
        out: its bases are a poor start near the optimum, measured).
        """
        return check_together([self], [b], [scale], pivots, keep)[0][:3]


def check_together(
    groups: Sequence[BlockBases], bs: Sequence[FloatArray], scales: Sequence[FloatArray],
    pivots: int = PIVOTS, keep: bool = True,
) -> list[tuple[NDArray[np.bool_], FloatArray, FloatArray, NDArray[np.bool_]]]:
    """``BlockBases.check`` of several groups (mode masks with the same B shape) in one loop of pivots.

    A round is some twenty numpy calls on small arrays: one on 152 blocks
    costs about 1.8x one on 76, so masks checked together share part of it.
    The loop is written for numpy's per-call cost: no reduction along a
    short axis (an argmax and a gather instead), the pivot element and row
    reused, the residual test of the certified blocks once at the end.
    Raises ``SolverError`` when the groups' B differ in shape.
    """
    first = groups[0]
    tol, rows, width = first.tol, first.rows, first.width
    Ns = [len(b) for b in bs]
    if len(groups) == 1:
        one = True
        B, BT = first.B, first._BT
        if not keep:
            basis, inverse = first.basis.copy(), first.inverse.copy()
        else:
            basis, inverse = first.basis, first.inverse
        b_all, scale = bs[0], scales[0]
        ray_floor: FloatArray | float = -tol.cut * first.big  # one group: one scalar
    else:
        one = False
        if any(g.B.shape != first.B.shape for g in groups):
            raise SolverError(f"check_together: the groups' B differ in shape {[g.B.shape for g in groups]}")
        Bs = np.stack([g.B for g in groups])  # (G, rows, width)
        BTs = np.stack([g._BT for g in groups])  # (G, width, rows, 1)
        basis = np.concatenate([g.basis for g in groups])
        inverse = np.concatenate([g.inverse for g in groups])
        b_all, scale = np.concatenate(bs), np.concatenate(scales)
        owner_all = np.repeat(np.arange(len(groups)), Ns)
        ray_floors = -tol.cut * np.repeat([g.big for g in groups], Ns)  # per block, kept with ``owner``
        ray_floor = ray_floors
    N = len(b_all)
    idx = np.arange(N)
    inv, bl = inverse, b_all
    floor = -tol.support * scale  # basic values above this count as non-negative
    owner = None if one else owner_all
    ended: list[IntArray] = []  # blocks out of the loop, with their inverses
    ended_inv: list[FloatArray] = []
    ended_rnd: list[int] = []  # the round each group of ended blocks left in: their pivots
    made = 0
    cert: list[IntArray] = []  # blocks with a non-negative basic solution, and that solution
    cert_x: list[FloatArray] = []
    ray_idx: list[IntArray] = []
    ray_y: list[FloatArray] = []

    def leave(which: NDArray[np.bool_]) -> None:
        """The blocks ``which`` (of those in the loop) end this round: keep their inverses and pivots."""
        ended.append(idx[which])
        ended_inv.append(inv[which])
        ended_rnd.append(rnd)

    for rnd in range(pivots + 1):
        a = idx if rnd == 0 else np.arange(len(idx))
        x = (inv @ bl[:, :, None])[:, :, 0]
        p = x.argmin(axis=1)
        xp = x[a, p]
        done = xp >= floor
        if np.count_nonzero(done):
            cert.append(idx[done])
            cert_x.append(x[done])
            leave(done)
            stay = ~done
            idx, inv, bl, floor, p = idx[stay], inv[stay], bl[stay], floor[stay], p[stay]
            if owner is not None:
                owner, ray_floors = owner[stay], ray_floors[stay]
                ray_floor = ray_floors
            if not len(idx):
                break
            a = np.arange(len(idx))
        y = inv[a, p]  # (a, rows): row p of each basis inverse
        alpha = y @ B if owner is None else (y @ Bs)[owner, a]  # (a, width): row p of the tableau
        # the entering column: the largest pivot among those that raise x_p (alpha_q < 0); none: a ray
        q = alpha.argmin(axis=1)
        pivot = alpha[a, q]
        ay = np.abs(y)
        none = pivot >= ray_floor * ay[a, ay.argmax(axis=1)]
        if np.count_nonzero(none):
            ray_idx.append(idx[none])
            ray_y.append(y[none])
            leave(none)
            stay = ~none
            idx, inv, bl, floor, p, q, y, pivot = (
                idx[stay], inv[stay], bl[stay], floor[stay], p[stay], q[stay], y[stay], pivot[stay])
            if owner is not None:
                owner, ray_floors = owner[stay], ray_floors[stay]
                ray_floor = ray_floors
            if not len(idx):
                break
            a = np.arange(len(idx))
        if rnd == pivots:
            break
        basis[idx, p] = q
        d = ((inv @ BT[q]) if owner is None else (inv @ BTs[owner, q]))[:, :, 0]  # the entering column
        row = y / pivot[:, None]
        inv -= np.einsum("ni,nj->nij", d, row)
        inv[a, p] = row
        made += len(idx)
    if len(idx):
        ended.append(idx)
        ended_inv.append(inv)
        ended_rnd.append(pivots)
    if ended:
        left = np.concatenate(ended)
        inverse[left] = np.concatenate(ended_inv)
    ok = np.zeros(N, dtype=bool)
    K = np.zeros((N, width))
    rays = np.zeros((N, rows))
    cut = np.zeros(N, dtype=bool)
    if ray_idx:
        got = np.concatenate(ray_idx)
        rays[got] = -np.concatenate(ray_y)
        cut[got] = True
    if cert:
        g = np.concatenate(cert)
        xg = np.maximum(np.concatenate(cert_x), 0.0)
        if one:
            Ab = B[:, basis[g]].transpose(1, 0, 2)  # (|g|, rows, rows): each basis's columns
        else:
            Ab = BTs[owner_all[g][:, None], basis[g], :, 0].transpose(0, 2, 1)
        err = np.abs((Ab @ xg[:, :, None])[:, :, 0] - b_all[g])
        residual = err[np.arange(len(g)), err.argmax(axis=1)]
        good = residual <= tol.certificate * scale[g]  # NaN compares false: not certified
        g = g[good]  # a non-negative answer that fails the residual test is left to the caller (NNLS)
        ok[g] = True
        K[g[:, None], basis[g]] = xg[good]
    if one:
        first.pivots += made
        return [(ok, K, rays, cut)]
    per_block = np.repeat(ended_rnd, [len(e) for e in ended])  # a block ended in round r made r pivots
    per_group = np.bincount(owner_all[left], weights=per_block, minlength=len(groups))
    out = []
    start = 0
    for grp, n, made_g in zip(groups, Ns, per_group):
        grp.pivots += int(made_g)
        sl = slice(start, start + n)
        if keep:
            grp.basis, grp.inverse = basis[sl], inverse[sl]
        out.append((ok[sl], K[sl], rays[sl], cut[sl]))
        start += n
    return out


def master_peak(
    c: FloatArray, s: FloatArray, lo: float, hi: float, start: float | None = None
) -> tuple[float, float]:
    """max over f in [lo, hi] of phi(f) = min_e (c_e + s_e f), and the leftmost f attaining it.

    A walk along the concave, piecewise linear phi from ``start`` (lo when
    None; the last master's f is a good one): at f the slope to the right is
    the least slope of the lines attaining the minimum; while it is positive,
    move right to the next crossing of a line with a smaller slope.  Where
    phi does not rise to the right of ``start``, walk left instead while it
    does not fall to the left (the leftmost maximiser).
    """
    with np.errstate(over="ignore"):  # a step past hi or lo may overflow to inf: it is clipped
        return _walk(c, s, lo, hi, start)


def _walk(c: FloatArray, s: FloatArray, lo: float, hi: float, start: float | None) -> tuple[float, float]:
    scale = max(float(np.abs(c).max(initial=0.0)), float(np.abs(s).max(initial=0.0)) * max(abs(lo), abs(hi), 1.0), 1.0)
    eps = 1e-13 * scale
    f = lo if start is None else min(max(float(start), lo), hi)
    if f > lo:
        v = c + s * f
        if float(s[v <= float(v.min()) + eps].min()) <= 0.0:
            return _walk_left(c, s, lo, f, eps)
    for _ in range(len(c) + 2):
        v = c + s * f
        m = float(v.min())
        active = v <= m + eps
        slope = float(s[active].min())
        if slope <= 0.0 or f >= hi:
            return m, f
        lower = s < slope
        if not lower.any():
            return float((c + s * hi).min()), hi
        step = float(((v[lower] - m) / (slope - s[lower])).min())
        f = min(f + max(step, 0.0), hi)
    return float((c + s * f).min()), f


def _walk_left(c: FloatArray, s: FloatArray, lo: float, f: float, eps: float) -> tuple[float, float]:
    """``master_peak`` from a point where phi does not rise to the right: left while it does not fall."""
    for _ in range(len(c) + 2):
        v = c + s * f
        m = float(v.min())
        active = v <= m + eps
        slope = float(s[active].max())  # the slope to the left
        if slope > 0.0 or f <= lo:
            return m, f
        higher = s > slope
        if not higher.any():
            return float((c + s * lo).min()), lo
        step = float(((v[higher] - m) / (s[higher] - slope)).min())
        f = max(f - max(step, 0.0), lo)
    return float((c + s * f).min()), f


@dataclass(frozen=True)
class _Ask:
    """One check a mask's run needs: its blocks' bases, right-hand sides (N, rows), scales (N,), the pivots."""

    bases: BlockBases
    b: FloatArray
    scale: FloatArray
    pivots: int
    keep: bool


_Answer = tuple[NDArray[np.bool_], FloatArray, FloatArray, NDArray[np.bool_]]


class CuttingPlane:
    """Problem (5) of one model by cutting planes in (z, f_com); per mode mask the blocks' bases are kept.

    ``solve(force, f_com)`` returns an ``LPResult`` like
    ``VertexGeneration.solve``: OPTIMAL with ``x`` holding every vertex block,
    or another status when the method could not settle the combination
    (see the module docstring), which the caller then hands on.
    """

    def __init__(self, model: GraspModel, tol: Tolerances = DEFAULT, warm: object | None = None) -> None:
        self.model = model
        self.tol = tol
        self.warm = warm  # a search.WarmStart (duck-typed: get / put): the blocks' bases at the last optimum
        self._dims = (model.n, model.m_k, model.s, len(model.l))
        self.layout = layout_of(model)
        self.N = len(model.l)
        self.d = wrench_row_scale(model)
        self._block = stability_block(model, self.d)
        self._lz = model.l * self.d[None, :]  # (N, 6): a_j's wrench rows
        rows = 6 + model.n
        self._A = np.zeros((self.N, rows))  # b_j = c_0 + F f + z a_j: the a_j
        self._A[:, :6] = self._lz
        # the z = 0, f = 0 right-hand side with every finger position-controlled (f_max in its row)
        self._c_pos = block_rhs(model, np.zeros(model.n, dtype=bool), 0.0, np.zeros(model.n), self.d,
                                np.zeros(1, dtype=np.int64))[0]
        self._bases: dict[tuple[bool, ...], BlockBases | None] = {}

    def _bases_for(self, force: NDArray[np.bool_], B: FloatArray, b_eq: FloatArray) -> BlockBases | None:
        key = tuple(bool(f) for f in force)
        if key not in self._bases:
            stored = self._stored(key)
            warm = None if stored is None or len(stored) != self.N else BlockBases.stored(B, stored, self.tol)
            if warm is not None:  # every block warm: no start basis needed
                self._bases[key] = warm
                return warm
            basis = initial_basis(B, b_eq, self.tol)
            bases = None if basis is None else BlockBases(B, basis, self.N, self.tol, stored)
            self._bases[key] = bases if bases is not None and bases.regular else None
        return self._bases[key]

    def _stored(self, key: tuple[bool, ...]) -> IntArray | None:
        """The blocks' bases at the last optimum of a model of the same dimensions (a warm start)."""
        if self.warm is None:
            return None
        got = self.warm.get(("cutting-plane", self._dims, key))  # type: ignore[attr-defined]
        return got  # type: ignore[no-any-return]

    def _remember(self, key: tuple[bool, ...], bases: BlockBases) -> None:
        if self.warm is not None:
            self.warm.put(("cutting-plane", self._dims, key), bases.basis.copy())  # type: ignore[attr-defined]

    def solve(self, force: NDArray[np.bool_], f_com: FloatArray | None = None) -> LPResult:
        """Problem (5) for mode mask ``force`` (n,) bool; with ``f_com`` (n,) [N] the commands are fixed."""
        return self.solve_many([force], [f_com])[0]

    def solve_many(
        self, forces: Sequence[NDArray[np.bool_]], f_coms: Sequence[FloatArray | None] | None = None
    ) -> list[LPResult]:
        """``solve`` for several mode masks at once: their checks run together (``check_together``).

        Each mask's answer is the one ``solve`` gives it alone (up to
        rounding: the products are grouped differently); only the loops of
        pivots are shared (masks with B of the same shape, as on one level of
        the search, with pivots of the same kind).
        """
        runs = [self._run(np.asarray(force, dtype=bool), fc)
                for force, fc in zip(forces, f_coms if f_coms is not None else [None] * len(forces))]
        results: list[LPResult | None] = [None] * len(runs)
        asks: dict[int, _Ask] = {}

        def advance(i: int, answer: _Answer | None) -> None:
            try:
                asks[i] = runs[i].send(answer) if answer is not None else next(runs[i])
            except StopIteration as stop:
                results[i] = stop.value

        for i in range(len(runs)):
            advance(i, None)
        if len(runs) == 1:  # alone: no batches to form
            while asks:
                ask = asks.pop(0)
                advance(0, check_together([ask.bases], [ask.b], [ask.scale], ask.pivots, ask.keep)[0])
        while asks:
            batches: dict[tuple[int, bool, tuple[int, ...]], list[int]] = {}
            for i, ask in asks.items():
                shared = batches.setdefault((ask.pivots, ask.keep, ask.bases.B.shape), [])
                if any(asks[j].bases is ask.bases for j in shared):  # one mask asked twice: not in one loop
                    batches[(ask.pivots, ask.keep, (i,))] = [i]
                else:
                    shared.append(i)
            pending: dict[int, _Ask] = dict(asks)
            answers: dict[int, _Answer] = {}
            asks.clear()
            for members in batches.values():
                outs = check_together([pending[i].bases for i in members], [pending[i].b for i in members],
                                      [pending[i].scale for i in members], pending[members[0]].pivots,
                                      pending[members[0]].keep)
                answers.update(zip(members, outs))
            for i in sorted(answers):
                advance(i, answers[i])
        done = [r for r in results if r is not None]
        if len(done) != len(runs):
            raise SolverError("cutting planes: a run ended without a result")
        return done

    def _run(self, force: NDArray[np.bool_], f_com: FloatArray | None) -> Generator[_Ask, _Answer, LPResult]:
        """The method for one mask; yields each check it needs (``solve_many`` runs them) and returns the result."""
        t0 = time.perf_counter()
        m, tol, lay = self.model, self.tol, self.layout
        n, N, w = m.n, self.N, lay.width
        fixed = f_com is not None
        f = np.where(force, np.nan_to_num(np.asarray(f_com, dtype=float)) if fixed else m.f_max / 2.0, 0.0)
        free = np.flatnonzero(force) if not fixed else np.zeros(0, dtype=np.int64)
        B = block_generators(m, force, self.d, self._block)
        c0 = self._c_pos.copy()
        c0[6:][force] = 0.0  # a force finger's row: its command, in F f
        rows = np.arange(N)
        A = self._A
        c_f = c0.copy()  # c_0 + F f
        c_f[6:][force] = f[force]
        # a cut rho's numbers in one product rho^T [B | a_1..a_N | -(c_0 + F_fixed f_fixed) | F_free]: its
        # validity (B^T rho <= 0), h = max_j rho^T a_j, the right-hand side, the free commands' coefficients
        fixed_force = force & fixed  # commands given: they move to the cuts' right-hand side
        width = B.shape[1]
        cut_terms = np.zeros((len(c0), width + N + 1 + len(free)))
        cut_terms[:, :width] = B
        cut_terms[:, width : width + N] = self._A.T
        cut_terms[:, width + N] = -c0
        cut_terms[6 + np.flatnonzero(fixed_force), width + N] -= f[fixed_force]
        cut_terms[6 + free, width + N + 1 + np.arange(len(free))] = 1.0
        h_cols = slice(width, width + N)

        def fail(status: LPStatus, why: str) -> LPResult:
            return LPResult(status, np.zeros(0), float("nan"), 0, time.perf_counter() - t0, f"cutting planes: {why}")

        bases = self._bases_for(force, B, c_f.copy())  # the blocks' z = 0 right-hand side
        if bases is None:
            return fail(LPStatus.ERROR, "no regular basis")
        n_cuts = 0
        H = r_e = np.zeros(0)
        G = np.zeros((0, len(free)))
        session: highs.HighsSession | None = None
        done_rows = 0
        key = tuple(bool(v) for v in force)
        # the first probe: far out, so that every block gives a cut (a probe just above the last
        # optimum of a warm start gives few, and the rounds after it take longer: measured)
        z = PROBE * max(1.0, float(np.abs(c0).max()))
        probing, tries = True, 0
        pivots0 = bases.pivots
        for rnd in range(ROUNDS):
            if time.perf_counter() - t0 > tol.lp_time_limit:  # the limit of one LP holds for the whole method
                return fail(LPStatus.TIME_LIMIT, f"time limit after {rnd} rounds")
            b = A * z
            b += c_f
            ab = np.abs(b)
            scale = np.maximum(1.0, ab[rows, ab.argmax(axis=1)])
            ok, K, rays, found = yield (_Ask(bases, b, scale, PROBE_PIVOTS, False) if probing
                                        else _Ask(bases, b, scale, PIVOTS, True))
            new = [rays[found]]
            # left open by the pivots: NNLS decides (at a probe only when the pivots found no cut)
            left_open = ~(ok | found)
            for j in np.flatnonzero(left_open) if left_open.any() and not (probing and found.any()) else ():
                try:
                    xj, res_j = nnls(B, b[j], maxiter=50 * B.shape[1])
                except RuntimeError:
                    return fail(LPStatus.ERROR, "NNLS did not converge")
                if res_j <= tol.certificate * scale[j]:
                    ok[j], K[j] = True, xj
                else:
                    new.append((b[j] - B @ xj)[None, :])
            if ok.all():
                if probing:  # every block holds at the probe: z* is larger still
                    if tries == PROBE_TRIES:
                        return fail(LPStatus.ERROR, "every probe is feasible (z unbounded?)")
                    tries += 1
                    z *= PROBE
                    continue
                x = np.zeros(lay.first + N * w)
                x[0] = z
                x[1 : 1 + n] = f
                x[lay.first :] = K[:, :w].reshape(-1)
                self._remember(key, bases)
                return LPResult(LPStatus.OPTIMAL, x, z, bases.pivots - pivots0, time.perf_counter() - t0,
                                f"cutting planes: {rnd + 1} rounds, {n_cuts} cuts")
            Y = new[0] if len(new) == 1 else np.vstack(new)
            if not len(Y):
                return fail(LPStatus.ERROR, "blocks neither certified nor cut")
            at = np.arange(len(Y))
            aY = np.abs(Y)
            P = Y @ cut_terms
            P /= aY[at, aY.argmax(axis=1)][:, None]  # each cut scaled to max |rho_i| = 1
            PB = P[:, :width]
            P = P[PB[at, PB.argmax(axis=1)] <= tol.cut * bases.big]  # keep only valid cuts
            if not len(P):
                return fail(LPStatus.ERROR, "no valid cut")
            n_cuts += len(P)
            PA = P[:, h_cols]
            H = np.concatenate([H, PA[np.arange(len(P)), PA.argmax(axis=1)]])
            r_e = np.concatenate([r_e, P[:, width + N]])
            G = np.concatenate([G, P[:, width + N + 1 :]])
            if not (H > tol.cut).any():  # no cut bounds z yet
                if not probing or tries == PROBE_TRIES:
                    return fail(LPStatus.ERROR, "no cut bounds z")
                tries += 1
                z *= PROBE
                continue
            probing = False
            # the master: max z  s.t.  z h_e + g_e^T f_free <= r_e,  0 <= f_free <= f_max
            if len(free) <= 1:
                out = self._master_closed(H, G, r_e, free, m.f_max, tol.cut, f[free])
            else:
                if session is None:
                    session = highs.HighsSession(relaxation_start(m, force), tol)
                out = self._master_lp(session, H[done_rows:], G[done_rows:], r_e[done_rows:], free, n)
                done_rows = len(H)
                if out is not None:
                    # HiGHS keeps the cuts to its feasibility tolerance (1e-7): a block refuted by less
                    # would give the same cut again and again (seen on 8 fingers).  So z goes onto the
                    # cuts exactly at HiGHS's command (a z the blocks may still refute is cut further).
                    steep = H > tol.cut
                    on_cuts = float(((r_e - G @ out[1])[steep] / H[steep]).min())
                    out = (max(min(out[0], on_cuts), 0.0), out[1])
            if out is None:
                return fail(LPStatus.INFEASIBLE, "the cuts admit no z >= 0")
            z, f_free = out
            f = f.copy()
            f[free] = f_free
            c_f[6:][free] = f_free
        return fail(LPStatus.ITERATION_LIMIT, f"{ROUNDS} rounds")

    @staticmethod
    def _master_closed(
        H: FloatArray, G: FloatArray, r: FloatArray, free: IntArray, f_max: FloatArray, flat_below: float,
        start: FloatArray | None = None,
    ) -> tuple[float, FloatArray] | None:
        """The master with at most one free command, in closed form (None when infeasible).

        A cut with h_e <= ``flat_below`` is used as g_e f <= r_e (it implies that, as z h_e >= 0).
        ``start`` (the free command's last value) is where ``master_peak`` starts its walk.
        """
        lo, hi = (0.0, float(f_max[free[0]])) if len(free) else (0.0, 0.0)
        g = G[:, 0] if len(free) else np.zeros(len(H))
        flat = H <= flat_below
        if flat.any():
            # cuts without z bound the command alone: g f <= r
            for ge, re in zip(g[flat], r[flat]):
                if ge > 0.0:
                    hi = min(hi, re / ge)
                elif ge < 0.0:
                    lo = max(lo, re / ge)
                elif re < 0.0:
                    return None
            if lo > hi:
                return None
            steep = ~flat
            if not steep.any():
                return None
            H, g, r = H[steep], g[steep], r[steep]
        c = r / H
        f0 = float(start[0]) if start is not None and len(start) else None
        z, f = master_peak(c, -g / H, lo, hi, f0)
        if not z >= -flat_below * max(1.0, float(np.abs(c).max())):
            return None
        z = max(z, 0.0)  # a rounding below the bound z >= 0 (the blocks are checked there all the same)
        return z, np.array([f]) if len(free) else np.zeros(0)

    @staticmethod
    def _master_lp(
        session: highs.HighsSession, H: FloatArray, G: FloatArray, r: FloatArray, free: IntArray, n: int
    ) -> tuple[float, FloatArray] | None:
        """The master as a HiGHS LP over [z, f_com_1..n] (the new cuts appended as rows)."""
        coef = np.zeros((len(H), 1 + n))
        coef[:, 0] = H
        coef[:, 1 + free] = G
        nz = coef != 0.0
        starts = np.zeros(len(H), dtype=np.int32)
        np.cumsum(nz.sum(axis=1)[:-1], out=starts[1:])
        session.append(LPAppend(
            first_row=session.shape[0], row_lower=np.full(len(H), -np.inf), row_upper=r,
            row_starts=starts, row_index=np.nonzero(nz)[1].astype(np.int32), row_value=coef[nz],
            col_lower=np.zeros(0), col_upper=np.zeros(0), col_starts=np.zeros(0, dtype=np.int32),
            col_index=np.zeros(0, dtype=np.int32), col_value=np.zeros(0),
        ))
        res = session.solve()
        if not res.ok:
            return None
        lo, hi = session.lp.col_lower[1 + free], session.lp.col_upper[1 + free]
        return max(float(res.x[0]), 0.0), np.clip(res.x[1 + free], lo, hi)  # HiGHS keeps bounds to 1e-7


__all__ = ["PIVOTS", "ROUNDS", "BlockBases", "CuttingPlane", "initial_basis", "master_peak"]
