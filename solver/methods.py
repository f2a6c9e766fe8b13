"""The table of methods: a name -> the class that implements ``formulation.method.Method``.

``solver.plan(scenario, method=...)`` and ``formulation.search.search`` take a name from ``METHODS``:

- ``"fast"`` (the default): ``exact.fast.FastMethod``, the accelerated chain;
- ``"reference"``: ``formulation.reference.ReferenceMethod``, the dense LPs as the paper writes them.

Both give the same plan (the tests compare them on the hypothesis strategies); the reference is the
benchmark's baseline.
"""

from __future__ import annotations

from collections.abc import Callable

from solver.errors import MethodError
from solver.exact.fast import FastMethod
from solver.exact.warm import WarmStart
from solver.formulation.method import Method
from solver.formulation.reference import ReferenceMethod
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

MethodFactory = Callable[[GraspModel, Tolerances, WarmStart | None], Method]

METHODS: dict[str, MethodFactory] = {
    "fast": FastMethod,
    "reference": ReferenceMethod,
}

DEFAULT_METHOD = "fast"


def method_for(name: str, model: GraspModel, tol: Tolerances = DEFAULT, warm: WarmStart | None = None) -> Method:
    """The method ``name`` of ``METHODS`` for ``model``; ``MethodError`` for a name not in the table."""
    factory = METHODS.get(name)
    if factory is None:
        raise MethodError(name, f"is not a method; choose one of {sorted(METHODS)}")
    return factory(model, tol, warm)


__all__ = ["DEFAULT_METHOD", "METHODS", "MethodFactory", "method_for"]
