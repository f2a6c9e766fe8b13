"""The fast method: the accelerated chain behind ``formulation.method.Method``.

Problem (8): over the lattice of combinations, the frontier is found from few problems (8)
(``lattice``); a certificate (``internal_force_certificates.decide_by_certificate``) settles most of those
without an LP, the rest are solved by one LP loaded into HiGHS once and hot-started (moving between masks
changes bounds only).  Problem (5): the masks of a level go to cutting planes together (``cutting_plane``:
block simplex, master problem, symmetries); a mask they cannot settle goes to constraint generation over
the sphere vertices (``vertex_generation``, one loaded relaxation for every such mask).  Either way the result's ``x``
is a solution of the full problem (5), every block included, so it equals the reference method's answer.
``warm`` (``warm.FastStore``) carries the block bases, vertex set, relaxation basis and supports across
searches of similar models.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from solver.backends import highs
from solver.exact.cutting_plane import PROVED_INFEASIBLE, CuttingPlane
from solver.exact.internal_force_certificates import decide_by_certificate
from solver.exact.lattice import InternalForceLattice
from solver.exact.shared_block import NO_EQUILIBRIUM
from solver.exact.vertex_generation import VertexGeneration
from solver.exact.warm import FastStore, WarmStart
from solver.formulation.checks import check_internal_force
from solver.formulation.internal_force import build_internal_force_lp, internal_force_bounds, scaled_internal_force_rows
from solver.formulation.lp import LPResult
from solver.formulation.method import Stability, checked, stability_of
from solver.formulation.stability import layout_of
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


#: Cutting-plane answers other than OPTIMAL that are final (proved with margin), not handed on.
SETTLED = (PROVED_INFEASIBLE, NO_EQUILIBRIUM)


class FastMethod:
    """``formulation.method.Method`` by certificates, cutting planes and constraint generation.

    ``warm``: a ``WarmStart`` (its ``fast`` store is used) or a ``FastStore``, or None to start cold.
    """

    name = "fast"

    def __init__(self, model: GraspModel, tol: Tolerances = DEFAULT, warm: WarmStart | FastStore | None = None) -> None:
        self.model, self.tol = model, tol
        self.warm = warm.fast if isinstance(warm, WarmStart) else warm
        self.layout = layout_of(model)
        self.handed_on = 0  # problems (5) that cutting planes handed to constraint generation
        self._lp8: highs.HighsSession | None = None
        self._lp8_rows: FloatArray | None = None
        self._cutting: CuttingPlane | None = None
        self._generation: VertexGeneration | None = None

    def internal_force(self, force: BoolArray) -> LPResult:
        """Problem (8): OPTIMAL (feasible) means excessive internal force is possible."""
        m = self.model
        if self._lp8_rows is None:
            self._lp8_rows = scaled_internal_force_rows(m)
        res = decide_by_certificate(m, force, self.tol, self._lp8_rows)
        if res is None:
            if self._lp8 is None:
                self._lp8 = highs.HighsSession(build_internal_force_lp(m, force), self.tol)
            else:
                self._lp8.set_bounds(*internal_force_bounds(m, force))
            res = checked(self._lp8.solve(), self._lp8.lp.shape)
        if self.tol.strict and res.ok:
            check_internal_force(m, force, res.x, self.tol)
        return res

    def admissibility(self) -> InternalForceLattice:
        """Return the lattice of problem (8): the frontier from few problems (8) (``exact.lattice``)."""
        return InternalForceLattice(self.model, self.internal_force, self.tol)

    def solve_many(
        self, forces: Sequence[BoolArray], f_coms: Sequence[FloatArray | None] | None = None
    ) -> list[Stability]:
        """Problem (5) for several masks.

        Their cutting planes check their blocks together (a level of the search shares only the loops of pivots,
        see ``block_simplex.check_groups``).
        """
        given = list(f_coms) if f_coms is not None else [None] * len(forces)
        if self._cutting is None:
            self._cutting = CuttingPlane(self.model, self.tol, self.warm)
        out = []
        for force, f_com, res in zip(forces, given, self._cutting.solve_many(forces, given)):
            if not res.ok and res.detail not in SETTLED:  # not settled: constraint generation decides
                self.handed_on += 1
                if self._generation is None:
                    self._generation = VertexGeneration(self.model, self.tol, self.warm)
                res = self._generation.solve(force, f_com)
            out.append(stability_of(self.model, np.asarray(force, dtype=bool), res, self.layout, self.tol))
        return out


__all__ = ["FastMethod"]
