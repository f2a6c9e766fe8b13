"""graspless solver: Maeda & Arai's determination of finger control modes.

Data flows scenario -> contacts -> model -> LPs (8) and (5) -> search -> plan::

    import solver
    scenario = solver.load_scenario(solver.preset("ex1-pinch"))   # or a path, or a dict
    p = solver.plan(scenario)
    p.best.modes, p.best.f_com, p.best.stability
    p.to_dict()          # the graspless-plan/1 file

``import solver`` is cheap: each public name below is imported from its module on first use (PEP 562
module ``__getattr__``), so ``graspless --version`` and ``--help`` load no numpy, and a box is solved
without trimesh.

The packages and modules, lowest layer first (each package's docstring lists its modules and what it may
import; ``tests/unit/test_import_rules.py`` pins the rules):

- ``errors``, ``tolerances``, ``modes``, ``kept``, ``_version``: the exceptions, the one tolerance object,
  finger modes and the search order, the bounded cache shared by threads, the version string; they import
  nothing else of the solver;
- ``io`` (scenario files in, plan files read back, atomic writes) and ``mechanics`` (geometry, contacts,
  the model of Section II): one layer;
- ``formulation``: the paper's problems (8) and (5) as LP data, the search, the checks, the reference
  method; ``backends``: HiGHS, NNLS and OSQP behind one module each;
- ``exact``: the fast method, behind ``formulation.method.Method``;
- ``methods``: the table of methods by name, and ``search`` with a method named;
- ``analysis``: reading a plan (bands, brackets, limiting disturbance, witnesses, least force);
- ``planning``: ``plan()``, ``Plan`` and the choice of ``best``; ``plan_writer``: a plan as the
  ``graspless-plan/1`` file;
- ``studies``: sweeps, schedules, maps, placements and batches on the executor;
- ``sim`` (the physics check in MuJoCo) and ``task`` (whole manipulations on the floor): rooms of their
  own on top of the rest, which imports neither.

Nothing in the solver imports ``app``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from solver._version import __version__

#: Public name -> the module that defines it.
_EXPORTS: dict[str, str] = {
    "__version__": "solver._version",  # (imported above too: `graspless --version` needs nothing else)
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
    "search": "solver.methods",
    "FORMAT": "solver.io.scenario",
    "Scenario": "solver.io.scenario",
    "load_scenario": "solver.io.scenario",
    "preset": "solver.io.presets",
    "presets": "solver.io.presets",
    "PLAN_FORMAT": "solver.io.plan_file",
    "read_plan": "solver.io.plan_file",
    "PlanFile": "solver.io.plan_file",
    "ListedCombination": "solver.io.plan_file",
    "GraspModel": "solver.mechanics.model",
    "build_model": "solver.mechanics.model",
    "Mode": "solver.modes",
    "Choice": "solver.io.plan_file",
    "Plan": "solver.planning",
    "PlanStatus": "solver.io.plan_file",
    "plan": "solver.planning",
    "plan_model": "solver.planning",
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
    "Manipulation": "solver.task.manipulation",
    "Task": "solver.task.task_file",
    "TaskError": "solver.task.task_file",
    "TaskCancelled": "solver.task.evaluator",
    "read_task": "solver.task.task_file",
    "plan_task": "solver.task.search",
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
    "ListedCombination",
    "Manipulation",
    "MethodError",
    "Mode",
    "NominalForces",
    "NominalStatus",
    "Placement",
    "Plan",
    "PlanFile",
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
    "StabilityMap",
    "SweepError",
    "SweepResult",
    "Task",
    "TaskCancelled",
    "TaskError",
    "Tolerances",
    "WarmStart",
    "__version__",
    "build_model",
    "load_scenario",
    "place",
    "plan",
    "plan_model",
    "plan_task",
    "preset",
    "presets",
    "read_plan",
    "read_sweep",
    "read_task",
    "search",
    "simulate",
    "stability_map",
    "sweep",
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
    from solver.formulation.search import Combination, SearchResult
    from solver.io.plan_file import PLAN_FORMAT, Choice, ListedCombination, PlanFile, PlanStatus, read_plan
    from solver.io.presets import preset, presets
    from solver.io.scenario import FORMAT, Scenario, load_scenario
    from solver.mechanics.model import GraspModel, build_model
    from solver.methods import METHODS, search
    from solver.modes import Mode
    from solver.planning import Plan, plan, plan_model
    from solver.sim.errors import SimulationError
    from solver.sim.result import SimStatus, Simulation
    from solver.sim.settings import SimSettings
    from solver.sim.simulate import SimOptions, simulate
    from solver.studies.placement import Placement, place
    from solver.studies.stability_map import StabilityMap, stability_map
    from solver.studies.sweep import SweepError, SweepResult, read_sweep, sweep
    from solver.task.evaluator import TaskCancelled
    from solver.task.manipulation import Manipulation
    from solver.task.search import plan_task
    from solver.task.task_file import Task, TaskError, read_task
    from solver.tolerances import DEFAULT, Tolerances


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'solver' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # bound once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
