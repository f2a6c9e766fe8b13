"""One protocol for a method that solves the paper's two LPs for the search (Section III-D).

A *method* answers, for one model (``GraspModel``), problem (8) for one mode mask, problem (8) over the
whole lattice of combinations (``admissibility``: the frontier of minimal admissible sets) and problem (5)
for the admissible masks of a level together (``solve_many``).  Two implement it (the table is
``solver.methods.METHODS``):

- ``reference`` (``formulation.reference``): every LP built densely as the paper writes it and solved
  directly, problem (8) decided combination by combination in search order, nothing kept between
  combinations: the readable method, and the yardstick of the tests and the benchmark;
- ``fast`` (``solver.exact.fast``): certificates, the lattice of problem (8), cutting planes, a master
  problem, symmetries, constraint generation and warm starts: the same answers, many times faster.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from solver.errors import SolverError
from solver.formulation.admissibility import Admissibility
from solver.formulation.checks import check_stability
from solver.formulation.lp import LPResult, LPStatus
from solver.formulation.stability import StabilityLayout
from solver.mechanics.model import GraspModel
from solver.tolerances import Tolerances

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class Stability(NamedTuple):
    """Problem (5) of one mask: the LP's result, z and f_com.

    z is None where (5) has no solution, ``math.inf`` when unbounded; f_com [N] per finger, None for position
    fingers and where (5) has no solution.

    ``result.x`` is a solution of the full problem (5) (layout ``StabilityLayout``) when OPTIMAL.
    """

    result: LPResult
    z: float | None
    f_com: tuple[float | None, ...]


class Method(Protocol):
    """What the search (``formulation.search``) asks of a method for one model.

    ``model``: the model the method was made for.  ``handed_on``: problems (5) the method's first way
    could not settle, so that a second one decided them (the fast method's cutting planes -> constraint
    generation; 0 for the reference).
    """

    model: GraspModel
    handed_on: int

    def internal_force(self, force: BoolArray) -> LPResult:
        """Decide problem (8) for mode mask ``force`` (n,) bool.

        OPTIMAL (feasible) means excessive internal force is possible.
        """
        ...

    def admissibility(self) -> Admissibility:
        """Return how this method decides problem (8) over the lattice of combinations (one per search)."""
        ...

    def solve_many(
        self, forces: Sequence[BoolArray], f_coms: Sequence[FloatArray | None] | None = None
    ) -> list[Stability]:
        """Problem (5) for each mode mask of ``forces``; ``f_coms[i]`` (n,) [N] given fixes mask i's commands.

        Each answer is the one the mask gets alone (z to rounding; where (5) has several optimal f_com,
        another of them may be reported).
        """
        ...


def checked(res: LPResult, shape: tuple[int, int]) -> LPResult:
    """``res`` unless the solver failed (ERROR): then ``SolverError`` naming the LP's shape."""
    if res.status is LPStatus.ERROR:
        raise SolverError(f"HiGHS could not solve an LP of shape {shape}: {res.detail}")
    return res


def stability_of(
    model: GraspModel, force: BoolArray, res: LPResult, layout: StabilityLayout, tol: Tolerances
) -> Stability:
    """Return the ``Stability`` of a problem (5) result whose ``x`` has the ``StabilityLayout``.

    With ``tol.strict`` the solution's balance and cones are checked (``checks.check_stability``).
    """
    none: tuple[float | None, ...] = (None,) * model.n
    if res.status is LPStatus.UNBOUNDED:
        return Stability(res, math.inf, none)
    if not res.ok:
        return Stability(res, None, none)
    if tol.strict:
        check_stability(model, force, res.x, layout, tol)
    f_com = tuple(float(res.x[1 + i]) + 0.0 if force[i] else None for i in range(model.n))
    return Stability(res, float(res.x[0]), f_com)


__all__ = ["Method", "Stability", "checked", "stability_of"]
