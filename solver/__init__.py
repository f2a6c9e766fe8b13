"""graspless solver: Maeda & Arai's determination of finger control modes.

Data flows scenario -> contacts -> model -> LPs (8) and (5) -> search -> plan::

    import solver
    scenario = solver.load_scenario("assets/scenarios/ex1-pinch.json")
    p = solver.plan(scenario)
    p.best.modes, p.best.f_com, p.best.stability
    p.to_dict()          # the graspless-plan/1 file

``import solver`` is cheap: each public name below is imported from its module
on first use (PEP 562 module ``__getattr__``), so ``graspless --version`` and
``--help`` load no numpy, and a box is solved without trimesh.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

from solver._version import __version__

#: Public name -> the module that defines it.
_EXPORTS: dict[str, str] = {
    "NominalForces": "solver.backends.nominal",
    "NominalStatus": "solver.backends.nominal",
    "GrasplessError": "solver.errors",
    "MethodError": "solver.errors",
    "PlanFormatError": "solver.errors",
    "PostConditionError": "solver.errors",
    "ScenarioError": "solver.errors",
    "SolverError": "solver.errors",
    "LPStatus": "solver.formulation.lp",
    "Combination": "solver.formulation.search",
    "SearchResult": "solver.formulation.search",
    "WarmStart": "solver.exact.warm",
    "METHODS": "solver.methods",
    "search": "solver.formulation.search",
    "FORMAT": "solver.io.scenario",
    "Scenario": "solver.io.scenario",
    "load_scenario": "solver.io.scenario",
    "PLAN_FORMAT": "solver.io.plan_file",
    "read_plan": "solver.io.plan_file",
    "GraspModel": "solver.mechanics.model",
    "build_model": "solver.mechanics.model",
    "Mode": "solver.modes",
    "Choice": "solver.plan",
    "Plan": "solver.plan",
    "PlanStatus": "solver.plan",
    "plan": "solver.plan",
    "plan_model": "solver.plan",
    "Placement": "solver.studies.placement",
    "place": "solver.studies.placement",
    "StabilityMap": "solver.studies.stability_map",
    "stability_map": "solver.studies.stability_map",
    "SimOptions": "solver.sim.simulate",
    "SimSettings": "solver.sim.settings",
    "SimStatus": "solver.sim.result",
    "Simulation": "solver.sim.result",
    "SimulationError": "solver.sim.errors",
    "simulate": "solver.sim.simulate",
    "SweepError": "solver.studies.sweep",
    "SweepResult": "solver.studies.sweep",
    "read_sweep": "solver.studies.sweep",
    "sweep": "solver.studies.sweep",
    "DEFAULT": "solver.tolerances",
    "Tolerances": "solver.tolerances",
}

__all__ = [
    "DEFAULT",
    "FORMAT",
    "METHODS",
    "PLAN_FORMAT",
    "Choice",
    "Combination",
    "GraspModel",
    "GrasplessError",
    "LPStatus",
    "MethodError",
    "Mode",
    "NominalForces",
    "NominalStatus",
    "Plan",
    "PlanFormatError",
    "PlanStatus",
    "PostConditionError",
    "Scenario",
    "ScenarioError",
    "SearchResult",
    "SimOptions",
    "SimSettings",
    "SimStatus",
    "Simulation",
    "SimulationError",
    "SolverError",
    "SweepError",
    "SweepResult",
    "Tolerances",
    "WarmStart",
    "__version__",
    "build_model",
    "load_scenario",
    "plan",
    "plan_model",
    "read_plan",
    "read_sweep",
    "search",
    "simulate",
    "sweep",
    "Placement",
    "StabilityMap",
    "place",
    "stability_map",
]

if TYPE_CHECKING:  # the names as mypy and editors see them
    from solver.backends.nominal import NominalForces, NominalStatus
    from solver.errors import (
        GrasplessError,
        MethodError,
        PlanFormatError,
        PostConditionError,
        ScenarioError,
        SolverError,
    )
    from solver.exact.warm import WarmStart
    from solver.formulation.lp import LPStatus
    from solver.formulation.search import Combination, SearchResult, search
    from solver.io.plan_file import PLAN_FORMAT, read_plan
    from solver.io.scenario import FORMAT, Scenario, load_scenario
    from solver.mechanics.model import GraspModel, build_model
    from solver.methods import METHODS
    from solver.modes import Mode
    from solver.plan import Choice, Plan, PlanStatus, plan, plan_model
    from solver.sim.errors import SimulationError
    from solver.sim.result import SimStatus, Simulation
    from solver.sim.settings import SimSettings
    from solver.sim.simulate import SimOptions, simulate
    from solver.studies.placement import Placement, place
    from solver.studies.stability_map import StabilityMap, stability_map
    from solver.studies.sweep import SweepError, SweepResult, read_sweep, sweep
    from solver.tolerances import DEFAULT, Tolerances


class _Package(types.ModuleType):
    """The ``solver`` package, where ``solver.plan`` stays the function when its submodule is imported.

    Importing ``solver.plan`` (the module) sets the package attribute ``plan``
    to the module; an eager ``__init__`` rebound it to the function right after.
    Here the import system's binding is declined: the module stays reachable as
    ``sys.modules["solver.plan"]`` and by ``from solver.plan import ...``.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "plan" and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'solver' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # bound once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
