"""The table of methods, and the paper's problems and search with a method chosen by its name.

``METHODS`` maps a name to the class that implements ``formulation.method.Method``:

- ``"fast"`` (the default): ``exact.fast.FastMethod``, the accelerated chain;
- ``"reference"``: ``formulation.reference.ReferenceMethod``, the dense LPs as the paper writes them.

Both give the same plan (the tests compare them on the hypothesis strategies); the reference is the
benchmark's baseline.  ``search`` (``solver.search``), ``internal_force_possible`` (problem (8)) and
``maximise_stability`` (problem (5)) take the method's name; ``solver.plan(scenario, method=...)`` too.
This module stands above both ``formulation`` and ``exact``, which know nothing of each other's methods.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from solver.backends.blas import for_fingers
from solver.errors import MethodError
from solver.exact.fast import FastMethod
from solver.exact.warm import WarmStart
from solver.formulation.lp import LPResult
from solver.formulation.method import Method, Stability
from solver.formulation.reference import ReferenceMethod
from solver.formulation.search import SearchResult, search_combinations
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

MethodFactory = Callable[[GraspModel, Tolerances, WarmStart | None], Method]

METHODS: dict[str, MethodFactory] = {
    "fast": FastMethod,
    "reference": ReferenceMethod,
}
"""The methods by name: ``"fast"`` (exact, accelerated: the default) and ``"reference"`` (the paper's
procedure as written); each builds a ``Method`` for a model."""

DEFAULT_METHOD = "fast"


def method_for(name: str, model: GraspModel, tol: Tolerances = DEFAULT, warm: WarmStart | None = None) -> Method:
    """Make the method ``name`` of ``METHODS`` for ``model``.

    Raises
    ------
    MethodError
        For a name not in the table.
    """
    factory = METHODS.get(name)
    if factory is None:
        raise MethodError(name, f"is not a method; choose one of {sorted(METHODS)}")
    return factory(model, tol, warm)


def search(
    model: GraspModel,
    *,
    exhaustive: bool = False,
    tol: Tolerances = DEFAULT,
    warm: WarmStart | None = None,
    method: str = DEFAULT_METHOD,
    all_combinations: bool | None = None,
) -> SearchResult:
    """Determine every combination's admissibility and stability (Section III-D) by the method ``method``.

    ``method``: a name of ``METHODS`` (``"fast"`` or ``"reference"``; ``MethodError`` for another).  The
    reference decides problem (8) for every combination in order; the fast method decides it over the
    lattice from few LPs (``exact.lattice``).  ``warm`` carries what earlier searches of similar models
    learnt (see ``WarmStart``); without it every search starts cold.  ``exhaustive``, ``all_combinations``:
    as ``formulation.search.search_combinations``.
    """
    with for_fingers(model.n):
        return search_combinations(
            method_for(method, model, tol, warm), exhaustive=exhaustive, all_combinations=all_combinations
        )


def internal_force_possible(
    model: GraspModel, force: NDArray[np.bool_], tol: Tolerances = DEFAULT, method: str = DEFAULT_METHOD
) -> LPResult:
    """Solve problem (8) for one combination: OPTIMAL (feasible) means internal force is possible."""
    return method_for(method, model, tol).internal_force(force)


def maximise_stability(
    model: GraspModel,
    force: NDArray[np.bool_],
    tol: Tolerances = DEFAULT,
    f_com: NDArray[np.float64] | None = None,
    method: str = DEFAULT_METHOD,
) -> Stability:
    """Solve problem (5) for one combination; return (result, z, f_com per finger).

    With ``f_com`` (n,) [N] given, the force fingers' commands are fixed to it and z is the stability at
    that command.
    """
    return method_for(method, model, tol).solve_many([force], [f_com])[0]


__all__ = [
    "DEFAULT_METHOD",
    "METHODS",
    "MethodFactory",
    "internal_force_possible",
    "maximise_stability",
    "method_for",
    "search",
]
