"""The physics check's own exception: an option or a plan that does not fit the scenario."""

from __future__ import annotations

from solver.errors import GrasplessError


class SimulationError(GrasplessError, ValueError):
    """A request the physics check cannot carry out as asked.

    ``key`` names the option or the plan's key (``disturbances``,
    ``plan.best.modes``, ``plan.scenario.fingers``); ``reason`` says what is
    wrong.  A scenario MuJoCo cannot represent raises ``ScenarioError`` instead,
    naming the scenario's key.
    """

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")
