"""Constraint generation over the sphere vertices of problem (5).

The search tries ``cutting_plane`` first; the combinations it cannot settle
(no regular start basis, no equilibrium, a block left open, ...) come here.

Problem (5) has one block of rows and columns per vertex l_j of eq. (9), and
only one to three of the N = 76 blocks bind at the optimum.  So
``VertexGeneration`` keeps problem (5) over a *subset* J of the vertices
loaded in HiGHS (a relaxation: its optimum z_J bounds z from above) and
*certifies* every other vertex at the relaxed optimum (z_J, f_com_J):
vertex j is certified when its block alone is feasible,

    k_j >= 0,   B k_j = b_j(z_J, f_com_J)

(B: one vertex's rows of (5), with a slack column for each position finger's
f_max row; b_j = b_0(f_com) + z [D l_j; 0], D the wrench-row scale).  When
every vertex outside J is certified, (z_J, f_com_J, k_1, ..., k_N) is
feasible for the full problem, so z_J = z exactly and the assembled solution
is a solution of (5).  Otherwise some uncertified vertices join J - their
rows and columns are appended to the loaded LP, whose basis HiGHS keeps, so
the next solve is a hot start - and the relaxation is solved again.  J only
grows, and one loaded LP serves every combination of a search (moving
between combinations changes bounds only), so each vertex that ever bound
stays in for the next combination.

Certification (``Certifier``, numpy and ``scipy.optimize.nnls``, no LP):

- *supports*: a library of column sets that solved some block before (from
  the relaxation's own blocks and from earlier certificates); for each, one
  least-squares solve on those columns answers every pending vertex at once;
  an answer counts only when it is non-negative with residual at most
  ``tol.certificate`` times max(1, |b_j|);
- *NNLS* for a vertex no support answers: zero residual is a certificate,
  and otherwise the residual rho = b_j - B k* of the NNLS optimum satisfies
  B^T rho <= 0 and rho^T b_j > 0 (the NNLS optimality conditions), a Farkas
  *cut*: every vertex with rho^T b > 0 is infeasible too.  The relaxation's
  row duals give such cuts as well.  Cuts only choose which vertices join J
  (the most violated vertex of each cut); correctness never rests on them,
  since only certified vertices stay outside J.  A round that a cut already
  settles stops there: its certificates would be thrown away with (z_J,
  f_com_J) anyway, so only the last round certifies every vertex.

A ``WarmStart`` carries J, the relaxation's basis and the support libraries
from one search to the next (a drag), so a re-solve starts where the last one
ended.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.errors import SolverError
from solver.exact.blocks import (
    block_generators,
    block_pattern,
    block_rhs,
    command_bounds,
    finger_row_bounds,
    relaxation_start,
    vertex_blocks,
)
from solver.exact.certifier import Certifier
from solver.exact.warm import Dims, FastStore, mask_key
from solver.formulation.equilibrium import no_equilibrium
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import layout_of, stability_block, wrench_row_scale
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: The first vertices taken in: the 12 axis vertices k (+-e_i) of eq. (9).
INITIAL = np.arange(12)


def with_slacks(model: GraspModel, force: NDArray[np.bool_], K: FloatArray) -> FloatArray:
    """Blocks ``K`` (S, m_k + n s) with their position-finger slacks appended (columns of ``block_generators``)."""
    n_cols = model.m_k + model.n * model.s
    k_rob = K[:, model.m_k : n_cols].reshape(len(K), model.n, model.s)
    normal = (k_rob * model.rob_edges_normal[None]).sum(axis=2)  # (S, n) normal force of each finger
    slack = np.maximum(model.f_max[None, ~force] - normal[:, ~force], 0.0)
    return np.hstack([K, slack])


class VertexGeneration:
    """Problem (5) of one model by constraint generation; one loaded LP for every combination.

    Not thread-safe (one per search).  ``solve(force)`` returns the result of
    the *full* problem (5): its ``x`` holds every vertex block.
    """

    def __init__(self, model: GraspModel, tol: Tolerances = DEFAULT, warm: FastStore | None = None) -> None:
        self.model = model
        self.tol = tol
        self.warm = warm  # J, the relaxation's basis and the support libraries of the last search
        self.layout = layout_of(model)
        self.N = len(model.l)
        self.d = wrench_row_scale(model)
        self._block = stability_block(model, self.d)  # wrench rows scaled by self.d
        self._pattern = block_pattern(model, tol.matrix_noise, self.d, self._block)
        self.J: list[int] = []
        self._session: highs.HighsSession | None = None
        self._certifiers: dict[tuple[bool, ...], Certifier] = {}
        self._dims: Dims = (model.n, model.m_k, model.s, self.N)

    # -- the loaded relaxation -------------------------------------------------------------

    def _take_in(self, vertices: list[int], force: NDArray[np.bool_]) -> None:
        assert self._session is not None
        blocks = vertex_blocks(
            self.model, np.asarray(vertices, dtype=np.int64), force, self._session.shape[0], pattern=self._pattern
        )
        self._session.append(blocks)
        self.J.extend(int(j) for j in vertices)

    def _start(self, force: NDArray[np.bool_]) -> None:
        self._session = highs.HighsSession(relaxation_start(self.model, force), self.tol)
        # These LPs are small and grow by a few blocks at a time: Devex pricing suits them better than
        # HiGHS's default choice, and without the simplex's cost / bound perturbations a hot start after
        # new blocks or bounds takes a few pivots instead of a perturb-and-clean-up pass.  (HiGHS's
        # retries after numerical trouble switch the perturbations back on: ``highs._run``.)
        self._session.set_option("simplex_dual_edge_weight_strategy", 1)
        self._session.set_option("dual_simplex_cost_perturbation_multiplier", 0.0)
        self._session.set_option("primal_simplex_bound_perturbation_multiplier", 0.0)
        first: list[int] = [int(j) for j in INITIAL]
        if self.warm is not None and (stored := self.warm.vertices.get(self._dims)) is not None:
            first = list(stored)
        self._take_in(first, force)
        if self.warm is not None and (basis := self.warm.relaxation_bases.get((self._dims, tuple(self.J)))) is not None:
            self._session.start_from(basis)

    def _set_mask(self, force: NDArray[np.bool_], f_com: FloatArray | None) -> None:
        assert self._session is not None
        n, rb = self.model.n, self.layout.rows_per_block
        lo, hi = command_bounds(self.model, force, f_com)
        lo_r, hi_r = finger_row_bounds(self.model, force)
        q = len(self.J)
        rows = (np.arange(q)[:, None] * rb + 6 + np.arange(n)[None, :]).reshape(-1)
        self._session.change_bounds(
            cols=(np.arange(1, 1 + n), lo, hi),
            rows=(rows, np.tile(lo_r, q), np.tile(hi_r, q)),
        )

    def _certifier(self, force: NDArray[np.bool_]) -> Certifier:
        key = mask_key(force)
        c = self._certifiers.get(key)
        if c is None:
            stored = self.warm.supports.get((self._dims, key)) if self.warm is not None else None
            c = Certifier(block_generators(self.model, force, self.d, self._block), self.tol, stored)
            self._certifiers[key] = c
        return c

    # -- one combination -------------------------------------------------------------------

    def solve(self, force: NDArray[np.bool_], f_com: FloatArray | None = None) -> LPResult:
        """Problem (5) for mode mask ``force`` (n,) bool; with ``f_com`` (n,) [N] the commands are fixed."""
        m, lay = self.model, self.layout
        n, N, w = m.n, self.N, lay.width
        t0 = time.perf_counter()
        if self._session is None:
            self._start(force)
        assert self._session is not None
        self._set_mask(force, f_com)
        cert = self._certifier(force)
        iterations = 0
        while True:
            res = self._session.solve()
            iterations += res.iterations
            if res.status is LPStatus.ERROR:
                if no_equilibrium(m, force, f_com, self.tol):
                    return LPResult(
                        LPStatus.INFEASIBLE,
                        np.zeros(0),
                        float("nan"),
                        iterations,
                        time.perf_counter() - t0,
                        "no equilibrium (Farkas certificate)",
                    )
                raise SolverError(f"HiGHS could not solve problem (5) over {len(self.J)} vertices: {res.detail}")
            if res.status is LPStatus.UNBOUNDED and len(self.J) < N:
                # the relaxation may be unbounded where (5) is not: take every vertex in
                self._take_in([j for j in range(N) if j not in set(self.J)], force)
                continue
            if not res.ok:
                return LPResult(
                    res.status,
                    np.zeros(0),
                    res.objective,
                    iterations,
                    time.perf_counter() - t0,
                    f"{res.detail} ({len(self.J)} of {N} vertices)",
                )
            z = float(res.x[0])
            f = res.x[1 : 1 + n]
            blocks = res.x[lay.first :].reshape(len(self.J), w)
            if len(res.row_dual) == len(self.J) * lay.rows_per_block:
                cert.add_cuts(res.row_dual.reshape(len(self.J), lay.rows_per_block))
            inside = np.zeros(N, dtype=bool)
            inside[self.J] = True
            others = np.flatnonzero(~inside)
            b = block_rhs(m, force, z, f, self.d, others)
            ok, K, bad = cert.certify(b, stop_at_cut=True, seeds=with_slacks(m, force, blocks))
            if ok.all():
                break
            self._take_in(self._next_vertices(cert, b, ok, bad, others), force)
        self._remember(force)
        x = np.zeros(lay.first + N * w)
        x[: lay.first] = res.x[: lay.first]
        full = np.zeros((N, w))
        full[self.J] = blocks
        full[others] = K[:, :w]
        x[lay.first :] = full.reshape(-1)
        return LPResult(LPStatus.OPTIMAL, x, z, iterations, time.perf_counter() - t0, f"{len(self.J)} of {N} vertices")

    def _next_vertices(
        self, cert: Certifier, b: FloatArray, ok: NDArray[np.bool_], bad: NDArray[np.bool_], others: IntArray
    ) -> list[int]:
        """Return the vertices to take in.

        The most violated uncertified vertex of each cut, else those shown infeasible, else every uncertified
        one.
        """
        scale = np.maximum(1.0, np.abs(b).max(axis=1, initial=0.0))
        chosen: set[int] = set()
        if len(cert.cuts):
            V = cert.violation(b) - self.tol.cut * scale[:, None]
            V[ok] = -np.inf
            best = np.argmax(V, axis=0)
            chosen = {int(others[j]) for c, j in enumerate(best) if V[j, c] > 0.0}
        if not chosen:
            chosen = {int(j) for j in others[bad if bad.any() else ~ok]}
        return sorted(chosen)

    def _remember(self, force: NDArray[np.bool_]) -> None:
        if self.warm is None or self._session is None:
            return
        self.warm.vertices.put(self._dims, tuple(self.J))
        self.warm.relaxation_bases.put((self._dims, tuple(self.J)), self._session.basis())
        key = mask_key(force)
        self.warm.supports.put((self._dims, key), list(self._certifiers[key].supports))


__all__ = ["INITIAL", "VertexGeneration", "with_slacks"]
