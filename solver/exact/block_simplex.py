"""A batched dual simplex on the vertex blocks of problem (5): certify each block feasible, or cut it.

For one mode mask every vertex block j of problem (5) is the system ``B k = b_j, k >= 0`` with the same
B (``blocks.block_generators``).  ``BlockBases`` keeps one simplex basis per block (N of them, all in
numpy at once) and ``check_groups`` runs dual simplex pivots on all of them: a block whose basic solution
is non-negative is *certified* (its coefficients are returned), a block whose leaving row has no entering
column is *cut* (y = e_p^T B_b^-1 gives the Farkas ray rho = -y with B^T rho <= 0 and rho^T b_j > 0, a facet
of cone(B)).  Several masks' blocks can run in one loop (``Columns``: masks of one model take their B from
the same columns).  ``cutting_plane`` builds its method on these answers.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import NamedTuple, TypeVar

import numpy as np
from numpy.typing import NDArray

from solver.backends import lapack
from solver.backends.nnls import nnls
from solver.errors import SolverError
from solver.exact.blocks import block_generators
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
_T = TypeVar("_T", bound=np.generic)

#: Dual simplex pivots per block and check before the block is left to NNLS.
PIVOTS = 12


def initial_basis(B: FloatArray, b: FloatArray, tol: Tolerances = DEFAULT) -> IntArray | None:
    """Return a regular basis of B, its (rows,) columns, that contains the NNLS support for ``b``.

    None when B has not full row rank.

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
        # LAPACK directly (what np.linalg.qr and scipy.linalg.qr call, the same numbers; their wrappers'
        # checks cost more than the factorisation of such small matrices)
        if len(support):
            qr, tau, _, _ = lapack.dgeqrf(B[:, support])
            Q, _, _ = lapack.dorgqr(qr, tau)
            M = M - Q @ (Q.T @ M)
        R, jpvt, _, _, _ = lapack.dgeqp3(M)
        piv = jpvt - 1  # LAPACK counts from 1
        diag = np.abs(np.diag(R))[:need]
        if len(diag) < need or not diag.min(initial=np.inf) > tol.rank * max(float(np.abs(B).max()), 1.0):
            return None
        support = np.concatenate([support, rest[piv[:need]]])
    support = support.astype(np.int64)
    support.sort()
    return support


@functools.lru_cache(maxsize=16)
def _eye(rows: int) -> FloatArray:
    """Return the identity (rows, rows), shared (read-only)."""
    eye = np.eye(rows)
    eye.setflags(write=False)
    return eye


def _regular(inverse: NDArray[np.floating], A: NDArray[np.floating], tol: Tolerances) -> BoolArray:
    """(k,) which of the (k, r, r) ``inverse`` really invert ``A`` (to ``tol.regular``: a regular basis)."""
    err = np.abs(inverse @ A - _eye(A.shape[-1])).reshape(len(A), -1)
    return np.asarray(err[np.arange(len(A)), err.argmax(axis=1)] < tol.regular)  # NaN: not regular


def _inverses(B: FloatArray, bases: IntArray, tol: Tolerances) -> tuple[FloatArray, BoolArray]:
    """(inverses (N, rows, rows), regular (N,)) of the bases ``bases`` (N, rows) of B (NaN where singular).

    Blocks share a few bases (at an optimum most blocks end in one of a handful): each distinct one is
    inverted once.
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
    return inv[back], _regular(inv, A, tol)[back]


class Columns:
    """The columns ``P`` (rows, W) that every mask's B of one model is taken from (B = P[:, columns]).

    P = ``block_generators`` with every finger position-controlled: the
    block's columns and every finger's slack column; a mask's B has the
    block's columns and the slack columns of its position fingers.  Groups
    of one ``Columns`` are checked together on P itself (``check_groups``),
    each barred from the columns its B lacks.
    """

    def __init__(self, model: GraspModel, d: FloatArray, block: FloatArray, P: FloatArray | None = None) -> None:
        self.P = block_generators(model, np.zeros(model.n, dtype=bool), d, block) if P is None else P
        self.PT = np.ascontiguousarray(self.P.T)[:, :, None]  # (W, rows, 1)
        self._core = block.shape[1]

    def of(self, force: NDArray[np.bool_]) -> tuple[Columns, IntArray]:
        """``within`` for mask ``force``: its B = ``block_generators(model, force, ...)`` = P[:, columns]."""
        return self, np.concatenate([np.arange(self._core), self._core + (~force).nonzero()[0]])


class BlockBases:
    """Batched dual simplex on ``B k = b_j, k >= 0`` for N blocks, each keeping its own basis between calls.

    ``B`` (rows, width); every block starts from ``basis`` (rows,) (regular).  ``within``:
    ``(Columns, columns)`` with B = P[:, columns] (columns increasing), when B is one of several taken
    from the same columns (the masks of one model); else B is its own.
    """

    def __init__(
        self,
        B: FloatArray,
        basis: IntArray,
        N: int,
        tol: Tolerances = DEFAULT,
        bases: IntArray | None = None,
        within: tuple[Columns, IntArray] | None = None,
    ) -> None:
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
        self.regular = bool(np.abs(start @ Bb - _eye(self.rows)).max() < tol.regular)  # False: handed on
        if bases is not None and bases.shape == self.basis.shape and int(bases.max(initial=0)) < self.width:
            # a warm start: each block from the basis it ended in last time, where that basis is regular here
            inv, good = _inverses(B, bases, tol)
            self.basis[good] = bases[good]
            self.inverse[good] = inv[good]

    @classmethod
    def stored(
        cls, B: FloatArray, bases: IntArray, tol: Tolerances = DEFAULT, within: tuple[Columns, IntArray] | None = None
    ) -> BlockBases | None:
        """Start every block from its stored basis (a warm start).

        None unless all of them are regular here (then the caller starts from ``initial_basis``, warm where it
        can).
        """
        if bases.ndim != 2 or bases.shape[1] != B.shape[0] or int(bases.max(initial=0)) >= B.shape[1]:
            return None
        inv, good = _inverses(B, bases, tol)
        if not good.all():
            return None
        out = cls.__new__(cls)
        out._share(B, tol, within)
        out.basis, out.inverse = bases.copy(), inv
        out.regular = True
        return out

    def _share(self, B: FloatArray, tol: Tolerances, within: tuple[Columns, IntArray] | None) -> None:
        """Keep what every block shares: B, its shape and scale, its columns for batched products."""
        self.B, self.tol, self.within = B, tol, within
        self.rows, self.width = B.shape
        self.big = max(float(np.maximum.reduce(np.abs(B), axis=None, initial=0.0)), 1.0)
        self.BT = np.ascontiguousarray(B.T)[:, :, None]  # (width, rows, 1)
        self.pivots = 0

    def check(
        self,
        b: FloatArray,
        scale: FloatArray,
        pivots: int = PIVOTS,
        keep: bool = True,
        enough: tuple[int, float] | None = None,
    ) -> tuple[NDArray[np.bool_], FloatArray, FloatArray]:
        """Certify or cut every block ``b`` (N, rows); ``scale`` (N,) = max(1, |b_j|).

        Returns (ok (N,), K (N, width), rays (N, rows)): K the coefficients of
        the certified blocks (B K_j = b_j within ``tol.certificate`` scale_j,
        K_j >= 0), rays the cut rho (B^T rho <= 0, rho^T b_j > 0) of the
        blocks shown infeasible, zero rows elsewhere.  A block neither
        certified nor cut after ``pivots`` pivots has zero rows in both.  With
        ``keep`` False the blocks keep the bases they had (after a probe far
        out: its bases are a poor start near the optimum).
        """
        answer = check_groups([self], [b], [scale], pivots, keep, enough)[0]
        return answer.ok, answer.K, answer.rays


class BlockAnswer(NamedTuple):
    """One group's answer of a check (a named tuple: built every round of the method, cheaply).

    ``ok`` (N,): certified blocks; ``K`` (N, W): their coefficients in the loop's columns (zero rows
    elsewhere); ``rays`` (N, rows): the cut rho of each block shown infeasible; ``cut`` (N,): which have one;
    ``columns``: the group's own columns in K (None: K is in them already).
    """

    ok: BoolArray
    K: FloatArray
    rays: FloatArray
    cut: BoolArray
    columns: IntArray | None


class _Stack(NamedTuple):
    """The blocks of every group of a check stacked for one loop of pivots.

    ``P`` (rows, W) the columns pivoted on, ``PT`` (W, rows, 1) its columns for batched products;
    ``columns``: per group its B's columns in P (empty for one group: P is its B); ``barred`` (groups, W)
    +inf where a group's B lacks the column (None for one group); ``basis`` (N, rows), ``inverse``
    (N, rows, rows), ``rhs`` (N, rows), ``scale`` (N,) per block; ``owner`` (N,) each block's group (None
    for one group); ``ray_floor``: -tol.cut max|B| (one scalar, or per block).
    """

    P: FloatArray
    PT: FloatArray
    columns: list[IntArray]
    barred: FloatArray | None
    basis: IntArray
    inverse: FloatArray
    rhs: FloatArray
    scale: FloatArray
    owner: IntArray | None
    ray_floor: FloatArray | float


def _stack(groups: Sequence[BlockBases], bs: Sequence[FloatArray], scales: Sequence[FloatArray], keep: bool) -> _Stack:
    """Return the groups' blocks side by side: on their shared ``Columns`` where they have them, else each B."""
    first = groups[0]
    if len(groups) == 1:
        basis, inverse = (first.basis, first.inverse) if keep else (first.basis.copy(), first.inverse.copy())
        return _Stack(first.B, first.BT, [], None, basis, inverse, bs[0], scales[0], None, -first.tol.cut * first.big)
    if any(g.rows != first.rows for g in groups):
        raise SolverError(f"check_groups: the groups' B differ in rows {[g.B.shape for g in groups]}")
    shared = first.within[0] if first.within is not None else None
    withins = [g.within for g in groups]
    if shared is not None and all(w is not None and w[0] is shared for w in withins):
        P, PT = shared.P, shared.PT
        cols = [w[1] for w in withins if w is not None]
    else:
        P = np.concatenate([g.B for g in groups], axis=1)
        PT = np.ascontiguousarray(P.T)[:, :, None]
        ends = np.cumsum([g.width for g in groups])
        cols = [np.arange(e - g.width, e) for g, e in zip(groups, ends)]
    barred = np.full((len(groups), P.shape[1]), np.inf)
    for i, c in enumerate(cols):
        barred[i, c] = 0.0
    basis = np.concatenate([c[g.basis] for g, c in zip(groups, cols)])
    owner = np.arange(len(groups)).repeat([len(b) for b in bs])
    ray_floor = (-first.tol.cut * np.array([g.big for g in groups]))[owner]
    return _Stack(
        P,
        PT,
        cols,
        barred,
        basis,
        np.concatenate([g.inverse for g in groups]),
        np.concatenate(bs),
        np.concatenate(scales),
        owner,
        ray_floor,
    )


class _Active:
    """The blocks still in the loop of pivots: their indices, inverses, right-hand sides, floors and owners.

    Shrunk with ``take`` at integer positions (boolean masks cost twice the time on the 3-d inverses).
    """

    def __init__(self, stack: _Stack, tol: Tolerances) -> None:
        self.index = np.arange(len(stack.rhs))
        self.inverse = stack.inverse
        self.rhs = stack.rhs[:, :, None]  # (a, rows, 1): the right-hand sides as columns for the batched product
        self.floor = -tol.support * stack.scale  # basic values above this count as non-negative
        self.owner = stack.owner
        self.ray_floor = stack.ray_floor

    def keep(self, stay: IntArray) -> None:
        self.index, self.inverse = self.index.take(stay), self.inverse.take(stay, axis=0)
        self.rhs, self.floor = self.rhs.take(stay, axis=0), self.floor.take(stay)
        if self.owner is not None:
            self.owner = self.owner.take(stay)
            self.ray_floor = np.asarray(self.ray_floor).take(stay)


class _Ended:
    """What the loop of pivots leaves.

    Blocks certified (and their basic solutions), blocks cut (and the rows y of their inverses), every block that
    left with its inverse and the round it left in.
    """

    def __init__(self, keep: bool) -> None:
        self.keep_inverses = keep
        self.blocks: list[IntArray] = []
        self.inverses: list[FloatArray] = []
        self.pivoted: list[IntArray] = []  # the blocks whose inverses ``inverses`` holds
        self.rounds: list[int] = []
        self.certified: list[IntArray] = []
        self.solutions: list[FloatArray] = []
        self.cut: list[IntArray] = []
        self.rows_y: list[FloatArray] = []
        self.pivots = 0

    def finish(self, active: _Active, rnd: int) -> None:
        """End the blocks still in the loop (open) in round ``rnd``, with their inverses."""
        if len(active.index):
            self.blocks.append(active.index)
            self.inverses.append(active.inverse)
            self.pivoted.append(active.index)
            self.rounds.append(rnd)

    def leave(self, active: _Active, which: IntArray, rnd: int) -> IntArray:
        """Blocks at positions ``which`` end in round ``rnd``: keep their inverses; their indices.

        Those of round 0 had no pivot: their inverses are still the stack's own.
        """
        gone = active.index.take(which)
        self.blocks.append(gone)
        if self.keep_inverses and rnd:
            self.inverses.append(active.inverse.take(which, axis=0))
            self.pivoted.append(gone)
        self.rounds.append(rnd)
        return gone


def _pivot(stack: _Stack, tol: Tolerances, pivots: int, keep: bool, enough: tuple[int, float] | None = None) -> _Ended:
    """Up to ``pivots`` dual simplex pivots on every block of ``stack`` (its ``basis`` updated in place).

    Each round: the basic solution x = B_b^-1 b of every block; non-negative (to ``tol.support`` scale):
    certified.  Else its most negative row p leaves; the entering column q is the largest pivot among
    those that raise x_p (alpha_q < 0); none below ``ray_floor`` max|y|: a ray (a cut).  ``enough``
    (pivots, share): after that many pivots, a group with at most that share of its blocks still open
    ends (a probe's early end).  Written for numpy's per-call cost: no reduction along a short axis (an
    argmax and a gather instead), the blocks that stay taken out once a round, and gathers by ``take``
    (fancy indexing costs two to three times as much on these arrays).
    """
    active, ended = _Active(stack, tol), _Ended(keep)
    last = pivots  # the round the blocks still open end in
    positions = np.arange(len(stack.rhs))  # positions[: len(active.index)]: the blocks in the loop
    for rnd in range(pivots + 1):
        x = (active.inverse @ active.rhs)[:, :, 0]
        p = x.argmin(axis=1)
        done = x[positions[: len(x)], p] >= active.floor
        stay: IntArray | None = None  # the positions in ``active`` that stay this round (None: all)
        if np.count_nonzero(done):
            leaving, stay = done.nonzero()[0], (~done).nonzero()[0]
            ended.certified.append(ended.leave(active, leaving, rnd))
            ended.solutions.append(x.take(leaving, axis=0))
            p = p.take(stay)
        if stay is None or len(stay):
            stay, (p, q, y, pivot) = _rays(stack, active, ended, (rnd, positions), stay, p)
        if stay is not None:
            active.keep(stay)
        if not len(active.index):
            break
        if rnd == pivots:
            break
        a = positions[: len(active.index)]
        if enough is not None and rnd >= enough[0]:  # groups whose blocks have answered enough end
            stop, (p, q, y, pivot) = _early_end(stack, active, ended, enough[1], rnd, (p, q, y, pivot))
            if stop:
                last = rnd
                break
            a = positions[: len(active.index)]
        stack.basis[active.index, p] = q
        entering = (active.inverse @ stack.PT.take(q, axis=0))[:, :, 0]
        row = y / pivot[:, None]
        active.inverse -= np.einsum("ni,nj->nij", entering, row)
        active.inverse[a, p] = row
        ended.pivots += len(active.index)
    ended.finish(active, last)
    return ended


def _rays(
    stack: _Stack,
    active: _Active,
    ended: _Ended,
    rnd_positions: tuple[int, IntArray],
    stay: IntArray | None,
    p: IntArray,
) -> tuple[IntArray | None, tuple[IntArray, IntArray, FloatArray, FloatArray]]:
    """End as cut the blocks at positions ``stay`` of ``active`` (None: all) whose leaving row ``p`` is a ray.

    ``rnd_positions``: the round, and 0, 1, ... for every block of the check (a slice of it indexes the rows).
    Returns the positions that stay (None: all) and their (p, q, y, pivot): row p of each basis inverse y,
    the entering column q and its pivot.
    """
    rnd, positions = rnd_positions
    at = positions[: len(p)]
    rows = active.inverse.shape[-1]  # row p of each basis inverse, (a, rows): a take on the rows of all of them
    y = active.inverse.reshape(-1, rows).take((at if stay is None else stay) * rows + p, axis=0)
    owner = active.owner if stay is None or active.owner is None else active.owner.take(stay)
    alpha = _tableau_row(stack, owner, y)
    q = alpha.argmin(axis=1)
    pivot = alpha[at, q]
    floor = active.ray_floor if stay is None or active.owner is None else np.asarray(active.ray_floor).take(stay)
    # first screened with the largest |y| of all (a superset of the rays; the exact test only if any)
    ay = np.abs(y)
    ray = pivot >= floor * float(np.maximum.reduce(ay, axis=None, initial=0.0))
    if np.count_nonzero(ray):
        ray = pivot >= floor * ay[at, ay.argmax(axis=1)]
    if not np.count_nonzero(ray):
        return stay, (p, q, y, pivot)
    cut, left = ray.nonzero()[0], (~ray).nonzero()[0]
    ended.cut.append(ended.leave(active, cut if stay is None else stay.take(cut), rnd))
    ended.rows_y.append(y.take(cut, axis=0))
    return (left if stay is None else stay.take(left)), (
        p.take(left),
        q.take(left),
        y.take(left, axis=0),
        pivot.take(left),
    )


def _tableau_row(stack: _Stack, owner: IntArray | None, y: FloatArray) -> FloatArray:
    """Return (a, W) row p of each block's tableau, y P, +inf on the columns its group (``owner``) lacks."""
    alpha = y @ stack.P
    if owner is not None and stack.barred is not None:
        alpha += stack.barred.take(owner, axis=0)  # never a column of another group
    return np.asarray(alpha)


def _early_end(
    stack: _Stack,
    active: _Active,
    ended: _Ended,
    share: float,
    rnd: int,
    arrays: tuple[IntArray, IntArray, FloatArray, FloatArray],
) -> tuple[bool, tuple[IntArray, IntArray, FloatArray, FloatArray]]:
    """End open in round ``rnd`` the blocks of every group with at most ``share`` of its blocks open.

    Returns whether every block in the loop ends so, and the loop's (p, q, y, pivot) of the blocks that stay.
    """
    done = _enough(stack, active, share)
    if done is None:
        return False, arrays
    if done.all():
        return True, arrays
    ended.leave(active, done.nonzero()[0], rnd)
    stay = (~done).nonzero()[0]
    active.keep(stay)
    p, q, y, pivot = arrays
    return False, (p.take(stay), q.take(stay), y.take(stay, axis=0), pivot.take(stay))


def _enough(stack: _Stack, active: _Active, share: float) -> BoolArray | None:
    """Which blocks in ``active`` belong to a group with at most ``share`` of its blocks still open (None: none do)."""
    if active.owner is None:
        return np.ones(len(active.index), dtype=bool) if len(active.index) <= share * len(stack.rhs) else None
    assert stack.owner is not None
    size = np.bincount(stack.owner)
    done = np.bincount(active.owner, minlength=len(size)) <= share * size
    return done[active.owner] if done.any() else None


def _one(parts: Sequence[NDArray[_T]]) -> NDArray[_T]:
    """Return the parts joined (the part itself when there is one: no copy)."""
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _answers(stack: _Stack, ended: _Ended, tol: Tolerances) -> tuple[BoolArray, FloatArray, FloatArray, BoolArray]:
    """(ok, K, rays, cut) of every block of the loop.

    A certified block must also pass the residual test |B K_j - b_j| <= ``tol.certificate`` scale_j (else it is left
    to the caller, NNLS: its row of K is zero again).  The coefficients are written into K at once and the residual
    taken from K's rows of the certified blocks (the same rows in the same order as a matrix of their own).
    """
    N, W, rows = len(stack.rhs), stack.P.shape[1], stack.P.shape[0]
    ok, cut = np.zeros(N, dtype=bool), np.zeros(N, dtype=bool)
    K, rays = np.zeros((N, W)), np.zeros((N, rows))
    if ended.cut:
        got = _one(ended.cut)
        rays[got] = -_one(ended.rows_y)
        cut[got] = True
    if ended.certified:
        g = _one(ended.certified)
        at = np.arange(len(g))
        K[g[:, None], stack.basis.take(g, axis=0)] = np.maximum(_one(ended.solutions), 0.0)
        err = np.abs(K.take(g, axis=0) @ stack.P.T - stack.rhs.take(g, axis=0))
        fine = err[at, err.argmax(axis=1)] <= tol.certificate * stack.scale.take(g)  # NaN compares false
        ok[g] = fine
        if np.count_nonzero(fine) < len(g):
            K[g.take((~fine).nonzero()[0])] = 0.0
    return ok, K, rays, cut


def check_groups(
    groups: Sequence[BlockBases],
    bs: Sequence[FloatArray],
    scales: Sequence[FloatArray],
    pivots: int = PIVOTS,
    keep: bool = True,
    enough: tuple[int, float] | None = None,
) -> list[BlockAnswer]:
    """``BlockBases.check`` of several groups (mode masks with B of as many rows) in one loop of pivots.

    A round is some twenty numpy calls on small arrays, whose cost is mostly per call rather than per
    block, so masks checked together share part of it.  Groups taken from the same ``Columns`` pivot on its P, each
    barred from the columns its B lacks (others: on their B side by side); the pivots are those each group
    makes alone.  With ``keep`` False the groups keep the bases they had.  ``enough`` (pivots, share): a
    group ends once, after that many pivots, at most that share of its blocks is still open (each group
    by its own blocks, as alone).  Raises ``SolverError`` when the groups' B differ in rows.
    """
    first = groups[0]
    stack = _stack(groups, bs, scales, keep)
    ended = _pivot(stack, first.tol, pivots, keep, enough)
    if keep and ended.inverses:  # else the bases stay as they were
        stack.inverse[_one(ended.pivoted)] = _one(ended.inverses)
    ok, K, rays, cut = _answers(stack, ended, first.tol)
    if stack.owner is None:
        first.pivots += ended.pivots
        return [BlockAnswer(ok, K, rays, cut, None)]
    left = np.concatenate(ended.blocks) if ended.blocks else np.zeros(0, dtype=np.int64)
    per_block = np.array(ended.rounds).repeat([len(e) for e in ended.blocks])  # a block ended in round r: r pivots
    per_group = np.bincount(stack.owner[left], weights=per_block, minlength=len(groups))
    out: list[BlockAnswer] = []
    start = 0
    for group, b, pivots_made, cols in zip(groups, bs, per_group, stack.columns):
        group.pivots += int(pivots_made)
        sl = slice(start, start + len(b))
        if keep:
            local = np.empty(stack.P.shape[1], dtype=np.int64)
            local[cols] = np.arange(len(cols))
            group.basis, group.inverse = local[stack.basis[sl]], stack.inverse[sl]
        out.append(BlockAnswer(ok[sl], K[sl], rays[sl], cut[sl], cols))
        start += len(b)
    return out


def check_together(
    groups: Sequence[BlockBases],
    bs: Sequence[FloatArray],
    scales: Sequence[FloatArray],
    pivots: int = PIVOTS,
    keep: bool = True,
    enough: tuple[int, float] | None = None,
) -> list[tuple[BoolArray, FloatArray, FloatArray, BoolArray]]:
    """``check_groups`` with K in each group's own columns (N, width): per group (ok, K, rays, cut)."""
    return [
        (a.ok, a.K if a.columns is None else a.K[:, a.columns], a.rays, a.cut)
        for a in check_groups(groups, bs, scales, pivots, keep, enough)
    ]


__all__ = ["PIVOTS", "BlockAnswer", "BlockBases", "Columns", "check_groups", "check_together", "initial_basis"]
