"""What is executed: the plan's best, a plan file's best, or a combination asked for, checked against the scenario.

A plan file must belong to the scenario it is executed in: its ``scenario``
must read (a point off the surface is refused with the reader's reason) and be
the same scenario, key by key (names aside); its ``best`` must give one mode
per finger and a command in (0, f_max] for each force finger.  Every refusal is
a ``SimulationError`` naming the plan's key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from solver.errors import ScenarioError
from solver.io.plan_file import PLAN_FORMAT
from solver.io.scenario import Scenario, load_scenario
from solver.modes import Mode
from solver.sim.errors import SimulationError

#: Numbers of the plan's scenario and the scenario's may differ by this much, relative.
SAME = 1e-9


def _mapping_difference(a: Mapping[str, Any], b: Mapping[str, Any], path: str) -> str | None:
    for key in sorted(set(a) | set(b)):
        if key == "name" and not path:
            continue
        where = f"{path}.{key}" if path else str(key)
        found = where if key not in a or key not in b else _difference(a[key], b[key], where)
        if found:
            return found
    return None


def _list_difference(a: Sequence[Any], b: Sequence[Any], path: str) -> str | None:
    if len(a) != len(b):
        return path
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        found = _difference(x, y, f"{path}[{i}]")
        if found:
            return found
    return None


def _difference(a: Any, b: Any, path: str) -> str | None:
    """Find the dotted path of the first place where ``a`` and ``b`` differ (None when they do not)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return _mapping_difference(a, b, path)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return _list_difference(a, b, path)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return None if math.isclose(float(a), float(b), rel_tol=SAME, abs_tol=SAME) else path
    return None if a == b else path


def _plan_scenario(plan: Mapping[str, Any], scenario: Scenario) -> Scenario:
    if plan.get("format") != PLAN_FORMAT:
        raise SimulationError("plan.format", f"must be {PLAN_FORMAT!r}, got {plan.get('format')!r}")
    if not isinstance(plan.get("scenario"), Mapping):
        raise SimulationError("plan.scenario", "is required (the scenario the plan was made for)")
    try:
        theirs = load_scenario(plan["scenario"], base_dir=scenario.base_dir)
    except ScenarioError as exc:
        raise SimulationError(f"plan.scenario.{exc.key}", exc.reason) from None
    if theirs.n != scenario.n:
        raise SimulationError(
            "plan.scenario.fingers", f"the plan has {theirs.n} fingers, the scenario {scenario.n}: another scenario"
        )
    where = _difference(theirs.to_dict(), scenario.to_dict(), "")
    if where is not None:
        raise SimulationError(f"plan.scenario.{where}", "differs from the scenario's: the plan is for another scenario")
    return theirs


def plan_choice(plan: Mapping[str, Any], scenario: Scenario) -> tuple[tuple[Mode, ...], tuple[float | None, ...]]:
    """(modes, f_com) of a plan file's ``best``, checked against ``scenario``."""
    _plan_scenario(plan, scenario)
    best = plan.get("best")
    if not isinstance(best, Mapping):
        raise SimulationError("plan.best", "is required")
    modes = parse_modes(best.get("modes"), scenario.n, "plan.best.modes")
    f_com = best.get("f_com")
    if not isinstance(f_com, Sequence) or isinstance(f_com, str) or len(f_com) != scenario.n:
        raise SimulationError("plan.best.f_com", f"must be a list of {scenario.n} commands (null for position fingers)")
    out: list[float | None] = []
    for i, (mode, f) in enumerate(zip(modes, f_com, strict=True)):
        key = f"plan.best.f_com[{i}]"
        if mode is Mode.POSITION:
            if f is not None:
                raise SimulationError(key, "must be null for a position finger")
            out.append(None)
            continue
        if f is None:  # a force finger without a command: a plan with no stable mode
            out.append(None)
            continue
        f_max = scenario.fingers[i].f_max
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not 0.0 < float(f) <= f_max * (1 + SAME):
            raise SimulationError(key, f"must be a force in (0, f_max = {f_max:g}] N, got {f!r}")
        out.append(float(f))
    return modes, tuple(out)


def parse_modes(modes: Any, n: int, key: str) -> tuple[Mode, ...]:
    """One ``Mode`` per finger from a list of ``position`` / ``force`` (or P / F) strings."""
    names = {"position": Mode.POSITION, "p": Mode.POSITION, "force": Mode.FORCE, "f": Mode.FORCE}
    if isinstance(modes, str):
        modes = [m.strip() for m in modes.split(",")] if modes.strip() else []
    if not isinstance(modes, Sequence) or len(modes) != n:
        got = len(modes) if isinstance(modes, Sequence) else type(modes).__name__
        raise SimulationError(key, f"needs one mode per finger ({n}), got {got}")
    out = []
    for i, m in enumerate(modes):
        mode = names.get(str(m).lower()) if isinstance(m, (str, Mode)) else None
        if mode is None:
            raise SimulationError(f"{key}[{i}]", f"must be position (P) or force (F), got {m!r}")
        out.append(mode)
    return tuple(out)
