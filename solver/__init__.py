"""graspless solver: Maeda & Arai's determination of finger control modes.

Data flows scenario -> contacts -> model -> LPs (8) and (5) -> search -> plan::

    import solver
    scenario = solver.load_scenario("assets/scenarios/ex1-pinch.json")
    p = solver.plan(scenario)
    p.best.modes, p.best.f_com, p.best.stability
    p.to_dict()          # the graspless-plan/1 file
"""

from solver.backends.nominal import NominalForces, NominalStatus
from solver.errors import GrasplessError, PlanFormatError, PostConditionError, ScenarioError, SolverError
from solver.formulation.lp import LPStatus
from solver.formulation.search import Combination, SearchResult, WarmStart, search
from solver.io.scenario import FORMAT, Scenario, load_scenario
from solver.mechanics.model import GraspModel, build_model
from solver.modes import Mode
from solver.plan import PLAN_FORMAT, Choice, Plan, PlanStatus, plan, read_plan
from solver.studies.placement import Placement, place
from solver.studies.stability_map import StabilityMap, stability_map
from solver.tolerances import DEFAULT, Tolerances

__version__ = "0.1.0"

__all__ = [
    "DEFAULT", "FORMAT", "PLAN_FORMAT", "Choice", "Combination", "GraspModel", "GrasplessError",
    "LPStatus", "Mode", "NominalForces", "NominalStatus", "Plan", "PlanFormatError", "PlanStatus",
    "PostConditionError", "Scenario", "ScenarioError", "SearchResult", "SolverError", "Tolerances", "WarmStart",
    "build_model", "load_scenario", "plan", "read_plan", "search",
    "Placement", "StabilityMap", "place", "stability_map",
]
