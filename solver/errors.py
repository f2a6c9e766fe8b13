"""The project's own exceptions.

Expected outcomes of the method (no stable mode, excessive internal force, an
infeasible LP) are *statuses* on frozen results, never exceptions.  The
exceptions below are for misuse: a scenario that breaks the file contract, or
an internal failure of the numerics that the caller cannot fix.
"""

from __future__ import annotations


class GrasplessError(Exception):
    """Base class of every exception raised by graspless."""


class ScenarioError(GrasplessError, ValueError):
    """A scenario breaks the contract of ``graspless-scenario/1``.

    ``key`` names the offending field in the file's own terms
    (``fingers[1].point``); ``reason`` says what is wrong with it.
    """

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


class PlanFormatError(GrasplessError, ValueError):
    """A plan file that cannot be read back (wrong format or missing keys)."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


class SolverError(GrasplessError, RuntimeError):
    """The LP solver failed in a way that is neither a result nor bad input."""


class PostConditionError(SolverError):
    """A strict post-condition (wrench balance, cone membership) failed."""


class MethodError(GrasplessError, ValueError):
    """A method name that is not in ``solver.methods.METHODS`` (``solver.plan(..., method=...)``)."""

    def __init__(self, name: str, reason: str) -> None:
        self.name = name
        self.reason = reason
        super().__init__(f"method {name!r}: {reason}")


class ClusterError(GrasplessError, RuntimeError):
    """The Dask cluster of a study cannot be used (an unreachable scheduler, a cluster that fails to start).

    ``key`` names the setting (``scheduler``, ``workers``); ``reason`` says what went wrong.
    """

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")
