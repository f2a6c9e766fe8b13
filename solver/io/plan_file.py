"""The ``graspless-plan/1`` file: its vocabulary (statuses, choices, numbers) and reading one back, typed.

A plan file holds the scenario as read (defaults filled in), the status, ``best`` and its ``equivalent``
choices, every combination of the search in search order (or a compact listing), the contacts and the
solver's counts (``docs/guide/file-formats.md``; writing: ``solver.plan_writer``).  Numbers are strict JSON: a
value that is not finite (an unbounded z) is written as null, with ``stability_unbounded: true`` beside it.

``read_plan`` checks a file's format, its required keys, the types of what it reads and its scenario, and
returns a frozen ``PlanFile``: the scenario (``Scenario``), the status, ``best`` and ``equivalent``
(``Choice``), the combinations (``ListedCombination``) and how it was solved; ``PlanFile.to_dict()`` gives
the file's JSON data back exactly as read.
"""

from __future__ import annotations

import copy
import enum
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from solver.errors import PlanFormatError, ScenarioError
from solver.io.scenario import Scenario, load_scenario
from solver.modes import Mode

PLAN_FORMAT = "graspless-plan/1"
"""The ``format`` key of a plan file."""
#: Keys every plan file has.
REQUIRED_KEYS = ("scenario", "status", "best", "equivalent", "combinations")


class PlanStatus(enum.StrEnum):
    """Status of a plan.  ``time-limit``: an LP hit its time limit, the plan may be incomplete."""

    STABLE = "stable"
    NO_STABLE_MODE = "no-stable-mode"
    TIME_LIMIT = "time-limit"


def number(x: float | None) -> float | None:
    """Return ``x`` as a float for the file: None for None, NaN and +-inf; no negative zero."""
    if x is None or not math.isfinite(x):
        return None
    return float(x) + 0.0


@dataclass(frozen=True)
class Choice:
    """A combination of modes with its commanded forces [N] and stability value z.

    ``stability`` is None for the ``best`` of a plan with no stable mode; ``math.inf`` when problem (5)
    is unbounded.
    """

    modes: tuple[Mode, ...]
    f_com: tuple[float | None, ...]
    stability: float | None

    def to_dict(self) -> dict[str, Any]:
        """Write this choice as in the plan file's ``best`` and ``equivalent``."""
        return {
            "modes": [m.value for m in self.modes],
            "f_com": [number(f) for f in self.f_com],
            "stability": number(self.stability),
            **({"stability_unbounded": True} if self.stability == math.inf else {}),
        }


@dataclass(frozen=True)
class ListedCombination:
    """One combination as a plan file lists it.

    ``stability``: z of problem (5), None where it was not solved or has no solution, ``math.inf`` when
    unbounded; ``f_com`` [N] per finger (None for position fingers).  ``pruned``: None, or the position
    in ``combinations`` of the admissible combination this one is a superset of.  ``stability_lp``:
    problem (5)'s status where it is not "optimal".  ``index``: the position in search order (compact
    listings only).
    """

    modes: tuple[Mode, ...]
    internal_force: bool
    stability: float | None
    f_com: tuple[float | None, ...]
    pruned: int | None = None
    stability_lp: str | None = None
    index: int | None = None


@dataclass(frozen=True, eq=False)
class PlanFile:
    """A ``graspless-plan/1`` file as read by ``read_plan``.

    ``scenario``: the plan's scenario, read and checked (give it to ``solver.plan`` to plan again);
    ``best``, ``equivalent``, ``combinations``: as the plan's; ``method`` and ``search`` (``"pruned"``
    or ``"exhaustive"``): how it was solved, None where the file does not say; ``best_index``: the
    position of ``best`` in ``combinations`` (None when not stable or not said).
    """

    scenario: Scenario
    status: PlanStatus
    best: Choice
    equivalent: tuple[Choice, ...]
    combinations: tuple[ListedCombination, ...]
    method: str | None
    search: str | None
    best_index: int | None
    data: dict[str, Any] = field(repr=False)

    @property
    def stable(self) -> bool:
        """Whether the plan found a stable combination of modes."""
        return self.status is PlanStatus.STABLE

    def to_dict(self) -> dict[str, Any]:
        """Return the file's JSON data exactly as read (a copy: changing it changes nothing here)."""
        return copy.deepcopy(self.data)


def read_plan(source: str | os.PathLike[str] | Mapping[str, Any]) -> PlanFile:
    """Read a plan file (path or parsed JSON data): check its format, keys, types and scenario.

    Raises
    ------
    PlanFormatError
        Naming the key (``best.modes[1]``, ``scenario.fingers``, ...) and the reason.
    """
    if isinstance(source, Mapping):
        data = copy.deepcopy(dict(source))
    else:
        try:
            data = json.loads(Path(source).read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise PlanFormatError("file", f"cannot read the plan: {exc}") from None
    if not isinstance(data, dict):
        raise PlanFormatError("file", "the top level must be a JSON object")
    if data.get("format") != PLAN_FORMAT:
        raise PlanFormatError("format", f"must be {PLAN_FORMAT!r}, got {data.get('format')!r}")
    for key in REQUIRED_KEYS:
        if key not in data:
            raise PlanFormatError(key, "is required")
    try:
        scenario = load_scenario(data["scenario"])
    except ScenarioError as exc:
        raise PlanFormatError(f"scenario.{exc.key}", exc.reason) from None
    solved = _object(data.get("solver", {}), "solver")
    return PlanFile(
        scenario=scenario,
        status=_status(data["status"]),
        best=_choice(data["best"], "best"),
        equivalent=tuple(_choice(c, f"equivalent[{i}]") for i, c in enumerate(_list(data["equivalent"], "equivalent"))),
        combinations=tuple(
            _combination(c, f"combinations[{i}]") for i, c in enumerate(_list(data["combinations"], "combinations"))
        ),
        method=_optional(solved.get("method"), str, "solver.method"),
        search=_optional(solved.get("search"), str, "solver.search"),
        best_index=_optional(solved.get("best_index"), int, "solver.best_index"),
        data=data,
    )


def _status(value: Any) -> PlanStatus:
    try:
        return PlanStatus(value)
    except ValueError:
        raise PlanFormatError("status", f"must be one of {[s.value for s in PlanStatus]}, got {value!r}") from None


def _object(value: Any, key: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise PlanFormatError(key, f"must be an object, got {type(value).__name__}")
    return value


def _list(value: Any, key: str) -> list[Any]:
    if not isinstance(value, list):
        raise PlanFormatError(key, f"must be a list, got {type(value).__name__}")
    return value


def _optional(value: Any, kind: type, key: str) -> Any:
    """``value`` when it is None or of ``kind`` (a bool is no int here), else ``PlanFormatError``."""
    if value is None or (isinstance(value, kind) and not isinstance(value, bool)):
        return value
    raise PlanFormatError(key, f"must be {kind.__name__} or null, got {value!r}")


def _modes(value: Any, key: str) -> tuple[Mode, ...]:
    out = []
    for i, m in enumerate(_list(value, key)):
        if m not in ("position", "force"):
            raise PlanFormatError(f"{key}[{i}]", f"must be 'position' or 'force', got {m!r}")
        out.append(Mode(m))
    return tuple(out)


def _number(value: Any, key: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise PlanFormatError(key, f"must be a number or null, got {value!r}")
    return float(value)


def _forces(value: Any, key: str, n: int) -> tuple[float | None, ...]:
    forces = _list(value, key)
    if len(forces) != n:
        raise PlanFormatError(key, f"must have one entry per finger ({n}), got {len(forces)}")
    return tuple(_number(f, f"{key}[{i}]") for i, f in enumerate(forces))


def _stability(d: dict[str, Any], key: str) -> float | None:
    """z, or ``math.inf`` where the file flags it unbounded (written as null)."""
    if d.get("stability_unbounded") is True:
        return math.inf
    return _number(d.get("stability"), f"{key}.stability")


def _choice(value: Any, key: str) -> Choice:
    d = _object(value, key)
    modes = _modes(d.get("modes"), f"{key}.modes")
    return Choice(modes, _forces(d.get("f_com"), f"{key}.f_com", len(modes)), _stability(d, key))


def _combination(value: Any, key: str) -> ListedCombination:
    d = _object(value, key)
    modes = _modes(d.get("modes"), f"{key}.modes")
    internal = d.get("internal_force")
    if not isinstance(internal, bool):
        raise PlanFormatError(f"{key}.internal_force", f"must be true or false, got {internal!r}")
    pruned = d.get("pruned")
    parent = None
    if pruned is not None:
        parent = _object(pruned, f"{key}.pruned").get("superset_of")
        if isinstance(parent, bool) or not isinstance(parent, int):
            raise PlanFormatError(f"{key}.pruned.superset_of", f"must be an integer, got {parent!r}")
    return ListedCombination(
        modes=modes,
        internal_force=internal,
        stability=_stability(d, key),
        f_com=_forces(d.get("f_com"), f"{key}.f_com", len(modes)),
        pruned=parent,
        stability_lp=_optional(d.get("stability_lp"), str, f"{key}.stability_lp"),
        index=_optional(d.get("index"), int, f"{key}.index"),
    )


__all__ = [
    "PLAN_FORMAT",
    "REQUIRED_KEYS",
    "Choice",
    "ListedCombination",
    "PlanFile",
    "PlanStatus",
    "number",
    "read_plan",
]
