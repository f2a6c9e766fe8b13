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
   (``master``: closed form for at most one free command, else a dense dual
   simplex whose vertex is solved for and checked, or where it gives no
   answer a HiGHS LP at feasibility tolerance ``tol.master`` whose optimal
   basis's vertex is then solved for exactly);
2. at its optimum (z, f), every block is checked by dual simplex pivots
   (``BlockBases``, all 76 blocks at once in numpy, each from the basis it
   ended in last time): a block with a non-negative basic solution is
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
the master starts bounded.  A ``WarmStart`` carries the blocks' final bases
to the next search of a model of the same dimensions (a drag); the cuts are
the model's own and are not carried.  Whatever the method cannot settle (a block
neither certified nor cut after ``PIVOTS`` pivots and NNLS, a master without
a cut bounding z or without an exact vertex, ``ROUNDS`` rounds, a numerically
singular basis) ends in a
status other than OPTIMAL, and the caller solves the combination by
``vertex_generation`` instead.  So an OPTIMAL answer here always carries its
proof: the certified blocks and the cuts.

Mode masks that a symmetry of the model maps onto each other (``symmetry``:
a pinch and its mirror image, checked on problem (5)'s own rows) have the
same z: of each such pair on a level only the first is solved, and the
other takes its answer mapped, each of its blocks checked as a certificate
again (``CuttingPlane._mirror``; solved as usual where one fails).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Generator, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.errors import SolverError
from solver.exact import master, symmetry
from solver.exact.symmetry import Symmetry
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import (
    block_generators,
    block_rhs,
    layout_of,
    stability_block,
    wrench_row_scale,
)
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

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
    support = (x > tol.support).nonzero()[0]  # NNLS keeps its passive columns independent
    if len(support) > rows:
        support = np.zeros(0, dtype=np.int64)
    need = rows - len(support)
    if need:
        others = np.ones(cols, dtype=bool)
        others[support] = False
        rest = others.nonzero()[0]
        M = B[:, rest]
        # LAPACK directly (what np.linalg.qr and scipy.linalg.qr call, the same numbers; their wrappers
        # cost ten times the work on an 8 x 25 matrix).  Imported here: most plans never complete a
        # basis, and importing scipy.linalg is a third of a box's start-up (issue 21).
        from scipy.linalg import lapack

        if len(support):
            qr, tau, _, _ = lapack.dgeqrf(B[:, support])
            Q, _, _ = lapack.dorgqr(qr, tau)
            M = M - Q @ (Q.T @ M)
        R, jpvt, _, _, _ = lapack.dgeqp3(M)
        piv = jpvt - 1  # LAPACK counts from 1
        diag = np.abs(np.diag(R))[:need]
        if len(diag) < need or not diag.min(initial=np.inf) > 1e-9 * max(float(np.abs(B).max()), 1.0):
            return None
        support = np.concatenate([support, rest[piv[:need]]])
    support = support.astype(np.int64)
    support.sort()
    return support


@functools.lru_cache(maxsize=16)
def _eye(rows: int) -> FloatArray:
    """The identity (rows, rows), shared (read-only)."""
    eye = np.eye(rows)
    eye.setflags(write=False)
    return eye


def _regular(inverse: NDArray[np.floating], A: NDArray[np.floating]) -> NDArray[np.bool_]:
    """(k,) which of the (k, r, r) ``inverse`` really invert ``A`` (a numerically regular basis)."""
    err = np.abs(inverse @ A - _eye(A.shape[-1])).reshape(len(A), -1)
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


class Columns:
    """The columns ``P`` (rows, W) that every mask's B of one model is taken from (B = P[:, columns]).

    P = ``block_generators`` with every finger position-controlled: the
    block's columns and every finger's slack column; a mask's B has the
    block's columns and the slack columns of its position fingers.  Groups
    of one ``Columns`` are checked together on P itself (``check_together``),
    each barred from the columns its B lacks.
    """

    def __init__(self, model: GraspModel, d: FloatArray, block: FloatArray) -> None:
        self.P = block_generators(model, np.zeros(model.n, dtype=bool), d, block)
        self.PT = np.ascontiguousarray(self.P.T)[:, :, None]  # (W, rows, 1)
        self._core = block.shape[1]

    def of(self, force: NDArray[np.bool_]) -> tuple[Columns, IntArray]:
        """``within`` for mask ``force``: its B = ``block_generators(model, force, ...)`` = P[:, columns]."""
        return self, np.concatenate([np.arange(self._core), self._core + (~force).nonzero()[0]])


#: One group's answer of a check: ok (N,), K, rays (N, rows), cut (N,), the group's columns in K (see
#: ``_check_together``).
_Answer = tuple[NDArray[np.bool_], FloatArray, FloatArray, NDArray[np.bool_], IntArray | None]


class BlockBases:
    """Batched dual simplex on ``B k = b_j, k >= 0`` for N blocks, each keeping its own basis between calls.

    ``B`` (rows, width); every block starts from ``basis`` (rows,) (regular).  ``within``:
    ``(Columns, columns)`` with B = P[:, columns] (columns increasing), when B is one of several taken
    from the same columns (the masks of one model); else B is its own.
    """

    def __init__(self, B: FloatArray, basis: IntArray, N: int, tol: Tolerances = DEFAULT,
                 bases: IntArray | None = None, within: tuple[Columns, IntArray] | None = None) -> None:
        self._share(B, tol, within)
        self.basis = np.empty((N, self.rows), dtype=np.int64)
        self.basis[:] = basis
        Bb = B[:, basis]
        try:
            start = np.linalg.inv(Bb)
        except np.linalg.LinAlgError:
            start = np.full((self.rows, self.rows), np.nan)
        self.inverse = np.empty((N, self.rows, self.rows))
        self.inverse[:] = start
        self.regular = bool(np.abs(start @ Bb - _eye(self.rows)).max() < 1e-9)  # as ``_regular``; False: handed on
        if bases is not None and bases.shape == self.basis.shape and int(bases.max(initial=0)) < self.width:
            # a warm start: each block from the basis it ended in last time, where that basis is regular here
            inv, good = _inverses(B, bases)
            self.basis[good] = bases[good]
            self.inverse[good] = inv[good]

    @classmethod
    def stored(cls, B: FloatArray, bases: IntArray, tol: Tolerances = DEFAULT,
               within: tuple[Columns, IntArray] | None = None) -> BlockBases | None:
        """Every block from its stored basis (a warm start), or None unless all of them are regular here
        (then the caller starts from ``initial_basis``, warm where it can)."""
        if bases.ndim != 2 or bases.shape[1] != B.shape[0] or int(bases.max(initial=0)) >= B.shape[1]:
            return None
        inv, good = _inverses(B, bases)
        if not good.all():
            return None
        out = cls.__new__(cls)
        out._share(B, tol, within)
        out.basis, out.inverse = bases.copy(), inv
        out.regular = True
        return out

    def _share(self, B: FloatArray, tol: Tolerances, within: tuple[Columns, IntArray] | None) -> None:
        """What every block shares: B, its shape and scale, its columns for batched products."""
        self.B, self.tol, self.within = B, tol, within
        self.rows, self.width = B.shape
        self.big = max(float(np.maximum.reduce(np.abs(B), axis=None, initial=0.0)), 1.0)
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
        ok, K, rays, _ = check_together([self], [b], [scale], pivots, keep)[0]
        return ok, K, rays


def _check_together(
    groups: Sequence[BlockBases], bs: Sequence[FloatArray], scales: Sequence[FloatArray],
    pivots: int = PIVOTS, keep: bool = True,
) -> list[_Answer]:
    """``BlockBases.check`` of several groups (mode masks with B of as many rows) in one loop of pivots.

    Per group (ok, K, rays, cut, columns): K in the loop's columns, the group's
    own columns being K[:, columns] (columns None: K is in them already).

    A round is some twenty numpy calls on small arrays: one on 152 blocks
    costs about 1.8x one on 76, so masks checked together share part of it.
    Groups taken from the same ``Columns`` pivot on its P, each barred from
    the columns its B lacks (others: on their B side by side); the pivots
    are those each group makes alone.  The loop is written for numpy's
    per-call cost: no reduction along a short axis (an argmax and a gather
    instead), the pivot element and row reused, the residual test of the
    certified blocks once at the end.  Raises ``SolverError`` when the
    groups' B differ in rows.
    """
    first = groups[0]
    tol, rows = first.tol, first.rows
    Ns = [len(b) for b in bs]
    cols: list[IntArray] = []
    if len(groups) == 1:
        one = True
        P, PT = first.B, first._BT
        if not keep:
            basis, inverse = first.basis.copy(), first.inverse.copy()
        else:
            basis, inverse = first.basis, first.inverse
        b_all, scale = bs[0], scales[0]
        ray_floor: FloatArray | float = -tol.cut * first.big  # one group: one scalar
    else:
        one = False
        if any(g.rows != rows for g in groups):
            raise SolverError(f"check_together: the groups' B differ in rows {[g.B.shape for g in groups]}")
        shared = first.within[0] if first.within is not None else None
        if shared is not None and all(g.within is not None and g.within[0] is shared for g in groups):
            P, PT = shared.P, shared.PT
            cols = [g.within[1] for g in groups]  # type: ignore[index]
        else:  # each its own B: side by side
            P = np.concatenate([g.B for g in groups], axis=1)
            PT = np.ascontiguousarray(P.T)[:, :, None]
            ends = np.cumsum([g.width for g in groups])
            cols = [np.arange(e - g.width, e) for g, e in zip(groups, ends)]
        bar = np.full((len(groups), P.shape[1]), np.inf)  # +inf: a column the group's B lacks
        for i, c in enumerate(cols):
            bar[i, c] = 0.0
        basis = np.concatenate([c[g.basis] for g, c in zip(groups, cols)])
        inverse = np.concatenate([g.inverse for g in groups])
        b_all, scale = np.concatenate(bs), np.concatenate(scales)
        owner_all = np.arange(len(groups)).repeat(Ns)  # the array methods: no Python layer
        ray_floors = (-tol.cut * np.array([g.big for g in groups]))[owner_all]  # per block, kept with ``owner``
        ray_floor = ray_floors
    N = len(b_all)
    every = np.arange(N)
    idx = every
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

    def leave(which: IntArray) -> IntArray:
        """The blocks ``which`` (positions in the loop) end this round: keep their inverses and pivots;
        returns their indices."""
        gone = idx.take(which)
        ended.append(gone)
        if keep:
            ended_inv.append(inv.take(which, axis=0))
        ended_rnd.append(rnd)
        return gone

    # the loop's arrays shrink with ``take`` at integer positions (boolean masks: twice the time on 3-d ones)
    for rnd in range(pivots + 1):
        a = every[: len(idx)]  # 0 .. blocks in the loop - 1
        x = (inv @ bl[:, :, None])[:, :, 0]
        p = x.argmin(axis=1)
        xp = x[a, p]
        done = xp >= floor
        if np.count_nonzero(done):
            out_i, in_i = done.nonzero()[0], (~done).nonzero()[0]
            cert.append(leave(out_i))
            cert_x.append(x.take(out_i, axis=0))
            idx, inv, bl, floor, p = (idx.take(in_i), inv.take(in_i, axis=0), bl.take(in_i, axis=0),
                                      floor.take(in_i), p.take(in_i))
            if owner is not None:
                owner, ray_floors = owner.take(in_i), ray_floors.take(in_i)
                ray_floor = ray_floors
            if not len(idx):
                break
            a = every[: len(idx)]
        y = inv[a, p]  # (a, rows): row p of each basis inverse
        alpha = y @ P  # (a, W): row p of the tableau
        if owner is not None:
            alpha += bar[owner]  # never a column of another group
        # the entering column: the largest pivot among those that raise x_p (alpha_q < 0); none: a ray
        q = alpha.argmin(axis=1)
        pivot = alpha[a, q]
        # a ray where the pivot is above ray_floor max|y|; first screened with the largest |y| of all
        # (a superset of the rays; the exact test only when it is not empty)
        ay = np.abs(y)
        none = pivot >= ray_floor * float(np.maximum.reduce(ay, axis=None, initial=0.0))
        if np.count_nonzero(none):
            none = pivot >= ray_floor * ay[a, ay.argmax(axis=1)]
        if np.count_nonzero(none):
            out_i, in_i = none.nonzero()[0], (~none).nonzero()[0]
            ray_idx.append(leave(out_i))
            ray_y.append(y.take(out_i, axis=0))
            idx, inv, bl, floor, p, q, y, pivot = (
                idx.take(in_i), inv.take(in_i, axis=0), bl.take(in_i, axis=0), floor.take(in_i), p.take(in_i),
                q.take(in_i), y.take(in_i, axis=0), pivot.take(in_i))
            if owner is not None:
                owner, ray_floors = owner.take(in_i), ray_floors.take(in_i)
                ray_floor = ray_floors
            if not len(idx):
                break
            a = every[: len(idx)]
        if rnd == pivots:
            break
        basis[idx, p] = q
        d = (inv @ PT[q])[:, :, 0]  # the entering column
        row = y / pivot[:, None]
        inv -= np.einsum("ni,nj->nij", d, row)
        inv[a, p] = row
        made += len(idx)
    if len(idx):
        ended.append(idx)
        ended_inv.append(inv)
        ended_rnd.append(pivots)
    left = np.concatenate(ended) if ended else np.zeros(0, dtype=np.int64)  # none: no blocks at all
    if keep and ended_inv:  # else the bases stay as they were
        inverse[left] = np.concatenate(ended_inv)
    ok = np.zeros(N, dtype=bool)
    K = np.zeros((N, P.shape[1]))
    rays = np.zeros((N, rows))
    cut = np.zeros(N, dtype=bool)
    if ray_idx:
        got = np.concatenate(ray_idx)
        rays[got] = -np.concatenate(ray_y)
        cut[got] = True
    if cert:
        g = np.concatenate(cert)
        Kg = np.zeros((len(g), P.shape[1]))
        Kg[np.arange(len(g))[:, None], basis[g]] = np.maximum(np.concatenate(cert_x), 0.0)
        err = np.abs(Kg @ P.T - b_all[g])
        residual = err[np.arange(len(g)), err.argmax(axis=1)]
        good = residual <= tol.certificate * scale[g]  # NaN compares false: not certified
        fine = good.nonzero()[0]
        ok[g.take(fine)] = True  # a non-negative answer that fails the residual test is left to the caller (NNLS)
        K[g.take(fine)] = Kg.take(fine, axis=0)
    if one:
        first.pivots += made
        return [(ok, K, rays, cut, None)]
    per_block = np.array(ended_rnd).repeat([len(e) for e in ended])  # a block ended in round r made r pivots
    per_group = np.bincount(owner_all[left], weights=per_block, minlength=len(groups))
    out: list[_Answer] = []
    start = 0
    for grp, n, made_g, c in zip(groups, Ns, per_group, cols):
        grp.pivots += int(made_g)
        sl = slice(start, start + n)
        if keep:
            local = np.empty(P.shape[1], dtype=np.int64)
            local[c] = np.arange(len(c))
            grp.basis, grp.inverse = local[basis[sl]], inverse[sl]
        out.append((ok[sl], K[sl], rays[sl], cut[sl], c))
        start += n
    return out


def check_together(
    groups: Sequence[BlockBases], bs: Sequence[FloatArray], scales: Sequence[FloatArray],
    pivots: int = PIVOTS, keep: bool = True,
) -> list[tuple[NDArray[np.bool_], FloatArray, FloatArray, NDArray[np.bool_]]]:
    """``BlockBases.check`` of several groups in one loop of pivots: per group (ok, K, rays, cut).

    See ``_check_together``; K here is in each group's own columns (N, width).
    """
    return [(ok, K if cols is None else K[:, cols], rays, cut)
            for ok, K, rays, cut, cols in _check_together(groups, bs, scales, pivots, keep)]


class _Ask(NamedTuple):
    """One check a mask's run needs: its blocks' bases, right-hand sides (N, rows), scales (N,), the pivots.

    A named tuple, not a frozen dataclass (a message inside the method, made every round: a third of the
    time).
    """

    bases: BlockBases
    b: FloatArray
    scale: FloatArray
    pivots: int
    keep: bool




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
        self._columns = Columns(model, self.d, self._block)  # every mask's B is taken from these
        self._candidates: tuple[symmetry.Candidate, ...] | None = None  # the model's symmetries: when asked
        self._verified: dict[int, Symmetry | None] = {}

    def _bases_for(self, force: NDArray[np.bool_], B: FloatArray, b_eq: FloatArray) -> BlockBases | None:
        key = tuple(bool(f) for f in force)
        if key not in self._bases:
            within = self._columns.of(force)
            stored = self._stored(key)
            warm = (None if stored is None or len(stored) != self.N
                    else BlockBases.stored(B, stored, self.tol, within))
            if warm is not None:  # every block warm: no start basis needed
                self._bases[key] = warm
                return warm
            basis = initial_basis(B, b_eq, self.tol)
            bases = None if basis is None else BlockBases(B, basis, self.N, self.tol, stored, within)
            self._bases[key] = bases if bases is not None and bases.regular else None
        return self._bases[key]

    def _stored(self, key: tuple[bool, ...]) -> IntArray | None:
        """The blocks' bases at the last optimum of a model of the same dimensions (a warm start)."""
        if self.warm is None:
            return None
        got = self.warm.get(("cutting-plane", self._dims, key))  # type: ignore[attr-defined]
        return got  # type: ignore[no-any-return]

    def _remember(self, key: tuple[bool, ...], basis: IntArray) -> None:
        """Keep the blocks' bases (N, rows) of mask ``key`` at its optimum for the next search (a warm start)."""
        if self.warm is not None:
            self.warm.put(("cutting-plane", self._dims, key), basis.copy())  # type: ignore[attr-defined]

    def solve(self, force: NDArray[np.bool_], f_com: FloatArray | None = None) -> LPResult:
        """Problem (5) for mode mask ``force`` (n,) bool; with ``f_com`` (n,) [N] the commands are fixed."""
        return self.solve_many([force], [f_com])[0]

    def solve_many(
        self, forces: Sequence[NDArray[np.bool_]], f_coms: Sequence[FloatArray | None] | None = None
    ) -> list[LPResult]:
        """``solve`` for several mode masks at once: their checks run together (``check_together``).

        Each mask's answer is the one ``solve`` gives it alone (up to
        rounding: the products are grouped differently, which on a
        near-degenerate case can take a mask past ``ROUNDS``, and so to
        constraint generation, where alone it is not); only the loops of
        pivots are shared (masks with B of the same shape, as on one level of
        the search, with pivots of the same kind).  A mask that a symmetry of
        the model maps another one onto (``symmetry``: a pinch and its mirror
        image) takes that one's answer, mapped and checked (``_mirror``).
        """
        masks = [np.asarray(force, dtype=bool) for force in forces]
        given = list(f_coms) if f_coms is not None else [None] * len(masks)
        images = self._images(masks) if len(masks) > 1 and all(fc is None for fc in given) else {}
        first = [i for i in range(len(masks)) if i not in images]
        out = dict(zip(first, self._drive([self._run(masks[i], given[i]) for i in first])))
        for i, (j, sym) in images.items():
            mirrored = self._mirror(masks[j], out[j], masks[i], sym)
            out[i] = mirrored if mirrored is not None else self._drive([self._run(masks[i], None)])[0]
        return [out[i] for i in range(len(masks))]

    def _images(self, masks: list[NDArray[np.bool_]]) -> dict[int, tuple[int, Symmetry]]:
        """{i: (j, symmetry)}: mask i is the image of mask j (itself no image) by a symmetry of the model
        (``symmetry.verify``: each candidate verified once per model, and only when asked)."""
        if self._candidates is None:
            self._candidates = symmetry.candidates(self.model)
        if not self._candidates:
            return {}
        keys = [tuple(bool(v) for v in m) for m in masks]
        out: dict[int, tuple[int, Symmetry]] = {}
        for i, key in enumerate(keys):
            for j in range(i):
                if j not in out and keys[j] != key and (sym := self._symmetry_between(keys[j], key)) is not None:
                    out[i] = (j, sym)
                    break
        return out

    def _symmetry_between(self, source: tuple[bool, ...], image: tuple[bool, ...]) -> Symmetry | None:
        """A symmetry of the model that maps mask ``source`` onto mask ``image``, or None."""
        for c in self._candidates or ():
            if c.image(source) != image:
                continue
            if c.index not in self._verified:
                self._verified[c.index] = symmetry.verify(self.model, self._columns.P, self.d, c)
            if (sym := self._verified[c.index]) is not None:
                return sym
        return None

    def _mirror(self, source: NDArray[np.bool_], answer: LPResult, image: NDArray[np.bool_], sym: Symmetry
                ) -> LPResult | None:
        """Mask ``image``'s answer from ``source``'s: OPTIMAL with x mapped, or None (then it is solved).

        x' has z, f'[fingers[i]] = f[i], and block vertices[j] holding block j's coefficients in the
        mapped columns.  Problem (5) of the image is that of the source with its rows, columns and
        vertices permuted (``symmetry``: P, c_0 and the vertices mapped onto themselves to 1e-12 of
        their scale), so it has the same optimum z; x' is checked as a certificate of every block
        (wrench and force rows to ``tol.certificate``, position rows within f_max), and None is given
        where it is not one, or where the source has no OPTIMAL answer.
        """
        if answer.status is not LPStatus.OPTIMAL:
            return None
        t0 = time.perf_counter()
        m, lay, N, tol = self.model, self.layout, self.N, self.tol
        n, w, first = m.n, lay.width, lay.first
        f = np.empty(n)
        f[sym.fingers] = answer.x[1 : 1 + n]
        K = np.empty((N, w))
        K[:, sym.columns[:w]] = answer.x[first:].reshape(N, w)  # the block columns map onto themselves
        K = K.take(sym.back_vertices, axis=0)  # block vertices[j] is block j's image
        z = float(answer.x[0])
        b = block_rhs(m, image, z, f, self.d, np.arange(N))
        r = b - K @ self._block.T  # (N, rows): what B K leaves of b_j
        ab = np.abs(b)
        room = tol.certificate * np.maximum(1.0, ab[np.arange(N), ab.argmax(axis=1)])
        equal = np.concatenate([np.ones(6, dtype=bool), image])  # wrench and force rows: =; position rows: <=
        if (np.abs(r[:, equal]) > room[:, None]).any() or (r[:, ~equal] < -room[:, None]).any():
            return None
        x = np.empty_like(answer.x)
        x[0] = z
        x[1 : 1 + n] = np.where(image, f, 0.0)
        x[first:] = K.reshape(-1)
        bases = self._bases.get(tuple(bool(v) for v in source))
        if self.warm is not None and bases is not None:  # the image's bases for the next search (a drag)
            mine, theirs = self._columns.of(source)[1], self._columns.of(image)[1]
            local = np.full(self._columns.P.shape[1], -1, dtype=np.int64)
            local[theirs] = np.arange(len(theirs))
            mapped = local[sym.columns[mine[bases.basis]]].take(sym.back_vertices, axis=0)
            if int(mapped.min(initial=0)) >= 0:
                self._remember(tuple(bool(v) for v in image), mapped)
        return LPResult(LPStatus.OPTIMAL, x, answer.objective, 0, time.perf_counter() - t0,
                        "cutting planes: the mirror image of another mask's answer (a symmetry of the model)")

    def _drive(self, runs: list[Generator[_Ask, _Answer, LPResult]]) -> list[LPResult]:
        """Run the methods of several masks to their ends, their checks batched."""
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
                advance(0, _check_together([ask.bases], [ask.b], [ask.scale], ask.pivots, ask.keep)[0])
        while asks:
            batches: dict[tuple[object, ...], list[int]] = {}
            for i, ask in asks.items():
                within = ask.bases.within  # masks of one model: one loop on their shared columns
                shared = batches.setdefault((ask.pivots, ask.keep, ask.bases.rows,
                                             id(within[0]) if within is not None else id(ask.bases)), [])
                if any(asks[j].bases is ask.bases for j in shared):  # one mask asked twice: not in one loop
                    batches[(ask.pivots, ask.keep, (i,))] = [i]
                else:
                    shared.append(i)
            pending: dict[int, _Ask] = dict(asks)
            answers: dict[int, _Answer] = {}
            asks.clear()
            for members in batches.values():
                outs = _check_together([pending[i].bases for i in members], [pending[i].b for i in members],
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
        free = force.nonzero()[0] if not fixed else np.zeros(0, dtype=np.int64)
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
        if fixed:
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
        several: master.SeveralCommands | None = None  # the master of two or more free commands
        key = tuple(bool(v) for v in force)
        # the first probe: far out, so that every block gives a cut (a probe just above the last
        # optimum of a warm start gives few, and the rounds after it take longer: measured)
        z = PROBE * max(1.0, float(np.abs(c0).max()))
        probing, tries, bounded = True, 0, False
        stalled = False  # the last master gave the point before it again
        settled_master = True  # the last master's optimum is exact (``master``)
        pivots0 = bases.pivots
        for rnd in range(ROUNDS):
            if time.perf_counter() - t0 > tol.lp_time_limit:  # the limit of one LP holds for the whole method
                return fail(LPStatus.TIME_LIMIT, f"time limit after {rnd} rounds")
            b = A * z
            b += c_f
            ab = np.abs(b)
            scale = np.maximum(1.0, ab[rows, ab.argmax(axis=1)])
            ok, K, rays, found, in_K = yield (_Ask(bases, b, scale, PROBE_PIVOTS, False) if probing
                                              else _Ask(bases, b, scale, PIVOTS, True))
            n_found = np.count_nonzero(found)
            new = [rays.take(found.nonzero()[0], axis=0)]
            # left open by the pivots: NNLS decides (at a probe only when the pivots found no cut); after a
            # master that did not move, the cut blocks too: their cuts were broken by less than the master
            # can see (its rounding), so they are infeasible by at most that, and NNLS may certify them
            settled = ok if stalled else ok | found
            open_ = () if np.count_nonzero(settled) == N or (probing and n_found) else (~settled).nonzero()[0]
            for j in open_:
                try:
                    xj, res_j = nnls(B, b[j], maxiter=50 * B.shape[1])
                except RuntimeError:
                    return fail(LPStatus.ERROR, "NNLS did not converge")
                if res_j <= tol.certificate * scale[j]:
                    ok[j] = True
                    K[j, slice(None) if in_K is None else in_K] = xj
                elif not found[j]:  # (a cut block's own cut is among ``new`` already)
                    new.append((b[j] - B @ xj)[None, :])
            if np.count_nonzero(ok) == N:
                if probing:  # every block holds at the probe: z* is larger still
                    if tries == PROBE_TRIES:
                        return fail(LPStatus.ERROR, "every probe is feasible (z unbounded?)")
                    tries += 1
                    z *= PROBE
                    continue
                if not settled_master:  # feasible, but z is not known to be the master's optimum
                    return fail(LPStatus.ERROR, "the HiGHS master's vertex could not be solved for exactly")
                x = np.zeros(lay.first + N * w)
                x[0] = z
                x[1 : 1 + n] = f
                x[lay.first :] = (K[:, :w] if in_K is None else K[:, in_K[:w]]).reshape(-1)  # the block's columns
                self._remember(key, bases.basis)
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
            valid = PB[at, PB.argmax(axis=1)] <= tol.cut * bases.big
            n_valid = int(np.count_nonzero(valid))
            if n_valid < len(P):  # keep only valid cuts
                if not n_valid:
                    return fail(LPStatus.ERROR, "no valid cut")
                P, at = P[valid], at[:n_valid]
            n_cuts += n_valid
            PA = P[:, h_cols]
            h_new = PA[at, PA.argmax(axis=1)]
            H = np.concatenate([H, h_new])
            r_e = np.concatenate([r_e, P[:, width + N]])
            G = np.concatenate([G, P[:, width + N + 1 :]])
            bounded = bounded or float(np.maximum.reduce(h_new)) > tol.cut
            if not bounded:  # no cut bounds z yet
                if not probing or tries == PROBE_TRIES:
                    return fail(LPStatus.ERROR, "no cut bounds z")
                tries += 1
                z *= PROBE
                continue
            probing = False
            # the master: max z  s.t.  z h_e + g_e^T f_free <= r_e,  0 <= f_free <= f_max
            if len(free) <= 1:
                out = master.closed_form(H, G, r_e, free, m.f_max, tol.cut, f[free])
            else:
                if several is None:
                    several = master.SeveralCommands(m, force, free, tol)
                out, settled_master = several.solve(H, G, r_e)
            if out is None:
                return fail(LPStatus.INFEASIBLE, "the cuts admit no z >= 0")
            stalled = out[0] == z and np.array_equal(out[1], f[free])  # the new cuts did not move it
            z, f_free = out
            f = f.copy()
            f[free] = f_free
            c_f[6:][free] = f_free
        return fail(LPStatus.ITERATION_LIMIT, f"{ROUNDS} rounds")


__all__ = ["PIVOTS", "ROUNDS", "BlockBases", "Columns", "CuttingPlane", "initial_basis"]
