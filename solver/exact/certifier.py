"""Feasibility of the vertex blocks of problem (5) without an LP: certificates and Farkas cuts.

For one mode mask every vertex block is ``B k = b_j, k >= 0`` (``B``: ``blocks.block_generators``).
``Certifier`` answers many blocks at once (``vertex_generation`` asks it at each relaxed optimum):

- *supports* (``SupportLibrary``): column sets that solved some block before; one least-squares solve on
  each answers every pending block, an answer counting only when it is non-negative with residual at most
  ``tol.certificate`` max(1, |b_j|);
- *NNLS* for a block no support answers: zero residual is a certificate (and its support joins the
  library), otherwise the residual rho = b_j - B k* of the NNLS optimum satisfies B^T rho <= 0 and
  rho^T b_j > 0, a Farkas *cut*: every block with rho^T b > 0 is infeasible too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: At most this many supports are kept per mode mask (a ring: the oldest goes first).
SUPPORT_LIBRARY = 32


class SupportLibrary:
    """Column sets of ``B`` that solved some block before, each with its least-squares solver.

    A ring of ``SUPPORT_LIBRARY`` slots (the oldest goes first): columns (-1 padded), the column block
    A = B[:, idx] zero-padded, and P = (A^T A)^-1 A^T (zero where the columns are dependent), so that one
    batched product answers every pending block on every support at once (``solve_all``).
    """

    def __init__(self, B: FloatArray, tol: Tolerances = DEFAULT, supports: list[IntArray] | None = None) -> None:
        self.B, self.tol = B, tol
        self.rows, self.width = B.shape
        r, cap = self.rows, SUPPORT_LIBRARY
        self._cols = np.full((cap, r), -1, dtype=np.int64)
        self._A = np.zeros((cap, r, r))
        self._P = np.zeros((cap, r, r))
        self._dirty = np.zeros(cap, dtype=bool)  # P not yet computed
        self._slots: dict[bytes, int] = {}
        self._count = 0
        self._next = 0
        for idx in supports or []:
            if len(idx) and int(np.max(idx)) < self.width:
                self.remember(np.asarray(idx, dtype=np.int64))

    @property
    def supports(self) -> list[IntArray]:
        """The column sets in the library."""
        return [c[c >= 0] for c in self._cols[: self._count]]

    def _key(self, idx: IntArray) -> bytes:
        mask = np.zeros(self.width, dtype=bool)
        mask[idx] = True
        return np.packbits(mask).tobytes()

    def remember(self, idx: IntArray, key: bytes | None = None) -> int | None:
        """Put a support in the library (at most ``rows`` columns); its slot, None when not kept."""
        key = self._key(idx) if key is None else key
        if key in self._slots:
            return self._slots[key]
        p = len(idx)
        if not 0 < p <= self.rows:
            return None
        q = self._next
        old = self._cols[q]
        if q < self._count:
            self._slots.pop(self._key(old[old >= 0]), None)
        self._cols[q] = -1
        self._cols[q, :p] = idx
        self._A[q] = 0.0
        self._A[q, :, :p] = self.B[:, idx]
        self._dirty[q] = True
        self._slots[key] = q
        self._next = (q + 1) % len(self._cols)
        self._count = max(self._count, q + 1)
        return q

    def add_supports(self, X: FloatArray) -> None:
        """Remember the supports of solved blocks ``X`` (S, width)."""
        masks = X > self.tol.support
        keys = np.packbits(masks, axis=1)
        for q in range(len(X)):
            key = keys[q].tobytes()
            if key not in self._slots:
                self.remember(np.flatnonzero(masks[q]), key)

    def _solvers(self) -> None:
        """Compute P of the slots added since the last call, in one batched solve."""
        q = np.flatnonzero(self._dirty)
        if not len(q):
            return
        A = self._A[q]
        At = np.transpose(A, (0, 2, 1))
        pad = (self._cols[q] < 0).astype(float)  # identity on padding: M stays regular, P's padding rows 0
        M = At @ A + pad[:, :, None] * np.eye(self.rows)[None]
        try:
            P = np.linalg.solve(M, At)
        except np.linalg.LinAlgError:
            P = np.zeros_like(A)
            for k in range(len(q)):
                try:
                    P[k] = np.linalg.solve(M[k], At[k])
                except np.linalg.LinAlgError:
                    pass
        P[~np.all(np.isfinite(P), axis=(1, 2))] = 0.0
        self._P[q] = P
        self._dirty[q] = False

    def solve_all(
        self, b: FloatArray, scale: FloatArray, only: int | None = None
    ) -> tuple[NDArray[np.bool_], FloatArray]:
        """Every block of ``b`` (t, rows) solved on every support in the library (or on slot ``only``).

        One batched product for all: Y = P b, certified where Y >= 0 and
        |A Y - b| <= ``tol.certificate`` max(1, |b|); the first support that
        certifies a block gives its coefficients.  Returns (certified (t,), K (t, width)).
        """
        K = np.zeros((len(b), self.width))
        if not self._count or not len(b):
            return np.zeros(len(b), dtype=bool), K
        self._solvers()
        sl = slice(0, self._count) if only is None else slice(only, only + 1)
        P, A, cols = self._P[sl], self._A[sl], self._cols[sl]
        Y = P @ b.T  # (L, r, t)
        good = self._accepted(A, Y, b, scale)  # (L, t)
        ok: NDArray[np.bool_] = np.asarray(good.any(axis=0))
        t = np.flatnonzero(ok)
        if len(t):
            q = np.argmax(good[:, t], axis=0)  # the first support that certifies block t
            c = cols[q]  # (|t|, r)
            vals = Y[q, :, t]  # (|t|, r)
            keep = c >= 0
            K[np.broadcast_to(t[:, None], c.shape)[keep], c[keep]] = vals[keep]
        return ok, K

    def solve_on_basis(self, idx: IntArray, b: FloatArray, scale: FloatArray) -> tuple[NDArray[np.bool_], FloatArray]:
        """``solve_all`` for one square support ``idx`` (rows,): one LAPACK solve, no library bookkeeping."""
        A = self.B[:, idx]
        K = np.zeros((len(b), self.width))
        try:
            Y = np.linalg.solve(A, b.T)  # (r, t)
        except np.linalg.LinAlgError:
            return np.zeros(len(b), dtype=bool), K
        good = self._accepted(A, Y, b, scale)
        K[np.ix_(good, idx)] = Y[:, good].T
        return good, K

    def _accepted(self, A: FloatArray, Y: NDArray[np.floating], b: FloatArray, scale: FloatArray) -> NDArray[np.bool_]:
        """Which columns of ``Y`` (..., r, t) certify blocks ``b`` (t, rows) on supports ``A`` (..., rows, r).

        Y >= 0 (tiny negatives set to 0 in place) and |A Y - b| <= ``tol.certificate`` max(1, |b|).
        """
        Y[(Y < 0.0) & (Y >= -self.tol.support * scale)] = 0.0
        residual = np.abs(A @ Y - b.T).max(axis=-2)
        # NaN compares false: a non-finite answer certifies nothing
        return (Y.min(axis=-2) >= 0.0) & (residual <= self.tol.certificate * scale)


class Certifier:
    """Feasibility of vertex blocks ``B k = b, k >= 0`` for one mode mask, keeping what it learns across calls.

    The supports that solved a block (``library``) and the Farkas cuts (``cuts`` (c, rows)).
    """

    def __init__(self, B: FloatArray, tol: Tolerances = DEFAULT, supports: list[IntArray] | None = None) -> None:
        self.B, self.tol = B, tol
        self.rows, self.width = B.shape
        self.library = SupportLibrary(B, tol, supports)
        self.cuts = np.zeros((0, self.rows))
        self._big = max(float(np.abs(B).max(initial=0.0)), 1.0)
        self.nnls_calls = 0
        self._yield = 2  # blocks the last new support answered (steers trying new supports)

    @property
    def supports(self) -> list[IntArray]:
        """The column sets in the support library."""
        return self.library.supports

    def add_cut(self, rho: FloatArray) -> bool:
        """Keep ``rho`` or ``-rho`` (rows,) as a cut if it satisfies B^T rho <= 0 (within ``tol.cut``)."""
        return bool(self.add_cuts(rho[None, :]))

    def add_cuts(self, Y: FloatArray) -> int:
        """``add_cut`` for every row of ``Y`` (t, rows) at once; how many were kept."""
        s = np.abs(Y).max(axis=1, initial=0.0)
        usable = (s > 0.0) & np.isfinite(s)
        if not usable.any():
            return 0
        Y = Y[usable] / s[usable, None]
        G = Y @ self.B  # (t, width): B^T y of each
        limit = self.tol.cut * self._big
        plus = G.max(axis=1, initial=0.0) <= limit
        minus = ~plus & ((-G).max(axis=1, initial=0.0) <= limit)
        kept = np.vstack([Y[plus], -Y[minus]])
        if len(kept):
            self.cuts = np.vstack([self.cuts, kept])
        return len(kept)

    def violation(self, b: FloatArray) -> FloatArray:
        """(u, K) rho_c^T b_j of every cut for blocks ``b`` (u, rows); > 0 flags an infeasible block."""
        return b @ self.cuts.T

    def _flagged(self, b: FloatArray, scale: FloatArray, cuts: FloatArray) -> NDArray[np.bool_]:
        return (b @ cuts.T).max(axis=1, initial=-np.inf) > self.tol.cut * scale

    def certify(
        self, b: FloatArray, stop_at_cut: bool = False, seeds: FloatArray | None = None
    ) -> tuple[BoolArray, FloatArray, BoolArray]:
        """Certify blocks ``b`` (u, rows).

        ``seeds`` (S, width): solved blocks whose supports join the library before it is tried (skipped when a
        cut already settles the call).

        Returns ``(ok, K, infeasible)``: ``ok`` (u,) certified, ``K`` (u, width) their coefficients (zero
        rows elsewhere), ``infeasible`` (u,) shown infeasible by NNLS or flagged by a cut.  Every block
        ends in exactly one of ``ok`` and ``infeasible`` - unless ``stop_at_cut``, which returns as soon as
        some block is known infeasible (the caller only wants to know which vertices to take in).
        """
        scale = np.maximum(1.0, np.abs(b).max(axis=1, initial=0.0))
        ok = np.zeros(len(b), dtype=bool)
        K = np.zeros((len(b), self.width))
        bad = self._flagged(b, scale, self.cuts)
        if stop_at_cut and bad.any():
            return ok, K, bad
        if seeds is not None:
            self.library.add_supports(seeds)
        todo = np.flatnonzero(~bad)
        good, Kt = self.library.solve_all(b[todo], scale[todo])
        ok[todo[good]] = True
        K[todo[good]] = Kt[good]
        while len(todo := np.flatnonzero(~ok & ~bad)):
            if not self._by_nnls(b, scale, todo, ok, K, bad) and stop_at_cut:
                break
        return ok, K, bad

    def _by_nnls(
        self, b: FloatArray, scale: FloatArray, todo: IntArray, ok: BoolArray, K: FloatArray, bad: BoolArray
    ) -> bool:
        """NNLS on the first block of ``todo``; ``ok``, ``K`` and ``bad`` updated in place.

        True when it is certified (its support then tried on the rest), False when shown infeasible (its cut
        kept).
        """
        q = int(todo[0])
        if self.width == 0:
            x, r = np.zeros(0), float(np.linalg.norm(b[q]))
        else:
            x, r = nnls(self.B, b[q], maxiter=50 * self.width)
            self.nnls_calls += 1
        if r > self.tol.certificate * scale[q]:
            bad[q] = True
            if self.add_cut(b[q] - self.B @ x):
                bad |= ~ok & self._flagged(b, scale, self.cuts[-1:])
            return False
        ok[q] = True
        K[q] = x
        support = np.flatnonzero(x > self.tol.support)
        slot = self.library.remember(support)
        rest = todo[1:]
        # try the new support on the rest, while supports keep answering several blocks each
        basis = len(support) == self.rows  # a basis is cheap to try (one solve)
        if len(rest) and slot is not None and (basis or self._yield >= 2):
            if basis:
                good, Kr = self.library.solve_on_basis(support, b[rest], scale[rest])
            else:
                good, Kr = self.library.solve_all(b[rest], scale[rest], only=slot)
            ok[rest[good]] = True
            K[rest[good]] = Kr[good]
            self._yield = int(good.sum())
        else:
            self._yield += 1
        return True


__all__ = ["SUPPORT_LIBRARY", "Certifier", "SupportLibrary"]
