"""Mirror images among the mode masks of a level: a mask that a symmetry maps another onto takes its answer.

Mode masks that a symmetry of the model maps onto each other (``symmetry``: a pinch and its mirror image,
checked on problem (5)'s own rows) have the same z.  ``Mirrors`` finds, among the masks of one call, which
are images of an earlier one (``images``), and maps that one's answer onto the image (``answer``), every
block checked again as a certificate; the caller solves the image as usual where the check fails.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from solver.exact import symmetry
from solver.exact.block_simplex import Columns
from solver.exact.blocks import block_rhs
from solver.exact.symmetry import Symmetry
from solver.exact.warm import Mask, mask_key
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import layout_of
from solver.mechanics.model import GraspModel
from solver.tolerances import Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


class Mirrors:
    """The symmetries of one model's problem (5), found when first asked for and each verified once.

    ``columns``: the model's ``Columns``; ``d`` (6,): the wrench-row scale; ``block`` (6 + n, m_k + n s):
    one vertex block's columns (``stability.stability_block``).
    """

    def __init__(self, model: GraspModel, columns: Columns, d: FloatArray, block: FloatArray, tol: Tolerances) -> None:
        self.model, self.columns, self.d, self.block, self.tol = model, columns, d, block, tol
        self.layout = layout_of(model)
        self._candidates: tuple[symmetry.Candidate, ...] | None = None
        self._verified: dict[int, Symmetry | None] = {}

    def images(self, masks: list[BoolArray]) -> dict[int, tuple[int, Symmetry]]:
        """{i: (j, symmetry)}: mask i is the image of mask j (itself no image) by a symmetry of the model."""
        if self._candidates is None:
            self._candidates = symmetry.candidates(self.model, self.tol)
        if not self._candidates:
            return {}
        keys = [mask_key(m) for m in masks]
        out: dict[int, tuple[int, Symmetry]] = {}
        for i, key in enumerate(keys):
            for j in range(i):
                if j not in out and keys[j] != key and (sym := self._between(keys[j], key)) is not None:
                    out[i] = (j, sym)
                    break
        return out

    def _between(self, source: Mask, image: Mask) -> Symmetry | None:
        """Return a symmetry of the model that maps mask ``source`` onto mask ``image``, or None."""
        for c in self._candidates or ():
            if c.image(source) != image:
                continue
            if c.index not in self._verified:
                self._verified[c.index] = symmetry.verify(self.model, self.columns.P, self.d, c, self.tol)
            if (sym := self._verified[c.index]) is not None:
                return sym
        return None

    def answer(self, answer: LPResult, image: BoolArray, sym: Symmetry) -> LPResult | None:
        """Mask ``image``'s answer from its source's ``answer``: OPTIMAL with x mapped, or None.

        x' has z, f'[fingers[i]] = f[i], and block vertices[j] holding block j's coefficients in the mapped
        columns.  Problem (5) of the image is that of the source with its rows, columns and vertices
        permuted, so it has the same optimum z; x' is checked as a certificate of every block (wrench and
        force rows to ``tol.certificate``, position rows within f_max), and None is given where it is not
        one, or where the source has no OPTIMAL answer (then the image is solved).
        """
        if answer.status is not LPStatus.OPTIMAL:
            return None
        t0 = time.perf_counter()
        m, lay, tol = self.model, self.layout, self.tol
        n, w, first, N = m.n, lay.width, lay.first, lay.N
        f = np.empty(n)
        f[sym.fingers] = answer.x[1 : 1 + n]
        # block vertices[j] is block j's image, column columns[c] its column c (the block columns map onto
        # themselves): two gathers
        K = answer.x[first:].reshape(N, w).take(sym.back_vertices, axis=0).take(sym.back_columns, axis=1)
        z = float(answer.x[0])
        b = block_rhs(m, image, z, f, self.d)
        left = b - K @ self.block.T  # (N, rows): what B K leaves of b_j
        ab = np.abs(b)
        room = tol.certificate * np.maximum(1.0, ab[np.arange(N), ab.argmax(axis=1)])  # (quicker than a max)
        equal = np.concatenate([np.ones(6, dtype=bool), image])  # wrench and force rows: =; position rows: <=
        if (np.abs(left[:, equal]) > room[:, None]).any() or (left[:, ~equal] < -room[:, None]).any():
            return None
        x = np.empty_like(answer.x)
        x[0] = z
        x[1 : 1 + n] = np.where(image, f, 0.0)
        x[first:] = K.reshape(-1)
        return LPResult(
            LPStatus.OPTIMAL,
            x,
            answer.objective,
            0,
            time.perf_counter() - t0,
            "cutting planes: the mirror image of another mask's answer (a symmetry of the model)",
        )

    def bases(self, source: BoolArray, source_bases: IntArray, image: BoolArray, sym: Symmetry) -> IntArray | None:
        """Map the source's block bases (N, rows) onto the image's (each in its own B's columns).

        None where a mapped column is not one of the image's B.
        """
        mine, theirs = self.columns.of(source)[1], self.columns.of(image)[1]
        local = np.full(self.columns.P.shape[1], -1, dtype=np.int64)
        local[theirs] = np.arange(len(theirs))
        mapped = local[sym.columns[mine[source_bases]]].take(sym.back_vertices, axis=0)
        return mapped if int(mapped.min(initial=0)) >= 0 else None


__all__ = ["Mirrors"]
