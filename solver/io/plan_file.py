"""The ``graspless-plan/1`` file: writing a ``Plan`` as JSON data, reading one back.

``plan_to_dict(plan)`` is ``Plan.to_dict()``: the scenario as read (defaults
filled in), the status, ``best`` and its ``equivalent`` choices, every
combination of the search in search order, the contacts with the best's modes
and nominal forces, and the solver's counts.  Numbers are strict JSON: a value
that is not finite (an unbounded z) is written as null, with
``stability_unbounded: true`` beside it.  ``read_plan`` checks a file's format,
its required keys and its scenario.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from solver.errors import PlanFormatError, ScenarioError
from solver.io.scenario import load_scenario

if TYPE_CHECKING:
    from solver.formulation.search import Combination, CombinationSummary
    from solver.planning import Choice, Plan

PLAN_FORMAT = "graspless-plan/1"
#: Keys every plan file has.
REQUIRED_KEYS = ("scenario", "status", "best", "equivalent", "combinations")


def number(x: float | None) -> float | None:
    """A float for the file: None for None, NaN and +-inf; no negative zero."""
    if x is None or not math.isfinite(x):
        return None
    return float(x) + 0.0


def vector(v: np.ndarray) -> list[float]:
    """A (3,) array as a list of floats, no negative zero."""
    return [float(x) + 0.0 for x in v]


def choice_to_dict(choice: Choice) -> dict[str, Any]:
    """``best`` or an ``equivalent`` entry: modes, f_com [N], stability (null and a flag when unbounded)."""
    return {
        "modes": [m.value for m in choice.modes],
        "f_com": [number(f) for f in choice.f_com],
        "stability": number(choice.stability),
        **({"stability_unbounded": True} if choice.stability == math.inf else {}),
    }


def _combination(plan: Plan, c: Combination) -> dict[str, Any]:
    d: dict[str, Any] = {
        "modes": [m.value for m in c.modes],
        "internal_force": c.internal_force,
        "stability": number(c.stability),
        "f_com": [number(f) for f in c.f_com],
    }
    if c.stability == math.inf:
        d["stability_unbounded"] = True
    if c.pruned is not None:
        parent = plan.combinations[c.pruned]
        d["pruned"] = {
            "superset_of": c.pruned,
            "reason": "properties 1 and 2: adds force fingers to the admissible combination "
            + "/".join(m.value for m in parent.modes),
        }
    if c.lp5_status is not None and c.lp5_status.value != "optimal":
        d["stability_lp"] = c.lp5_status.value
    if plan.summary is not None:  # a compact listing: each combination says where it stands in the order
        d["index"] = c.index
    return d


def _contacts(plan: Plan) -> dict[str, list[dict[str, Any]]]:
    """Environment contacts (with their states) and fingers (with the best's modes and f_com)."""
    nominal = plan.nominal
    env = []
    for i, contact in enumerate(plan.model.env):
        e: dict[str, Any] = {
            "point": vector(contact.point),
            "normal": vector(contact.normal),
            "mu": contact.mu,
            "state": contact.state.value,
        }
        if nominal is not None:
            e["nominal_force"] = vector(nominal.env[i])
        env.append(e)
    fingers = []
    for i, f in enumerate(plan.model.fingers):
        fd: dict[str, Any] = {
            "point": vector(f.point),
            "normal": vector(f.normal),
            "mu": f.mu,
            "f_max": f.f_max,
            "mode": plan.best.modes[i].value,
            "f_com": number(plan.best.f_com[i]),
        }
        if nominal is not None:
            fd["nominal_force"] = vector(nominal.fingers[i])
        fingers.append(fd)
    return {"environment": env, "fingers": fingers}


def summary_dict(s: CombinationSummary) -> dict[str, Any]:
    """The ``combinations_summary`` key of a compact plan: what the listing leaves out, counted."""
    return {
        "total": s.total,
        "listed": s.listed,
        "admissible": s.admissible,
        "pruned": s.pruned,
        "internal_force": s.internal_force,
        "internal_force_decided": s.internal_force_decided,
        "internal_force_by_witness": s.internal_force - s.internal_force_decided,
        "witnesses": [list(w) for w in s.witnesses],
        "refutations": s.refutations,
    }


def _num(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x) + 0.0  # no negative zero in files


def _vec(v: np.ndarray) -> list[float]:
    return [float(x) + 0.0 for x in v]


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    """The plan file, ``graspless-plan/1``, as JSON data."""
    out: dict[str, Any] = {
        "format": PLAN_FORMAT,
        "scenario": plan.scenario.to_dict(),
        "status": plan.status.value,
        "best": choice_to_dict(plan.best),
        "equivalent": [choice_to_dict(e) for e in plan.equivalent],
        "combinations": [_combination(plan, c) for c in plan.combinations],
        "contacts": _contacts(plan),
        "solver": {
            "search": "exhaustive" if plan.exhaustive else "pruned",
            "lp8_solved": plan.stats.lp8_solved,
            "lp5_solved": plan.stats.lp5_solved,
            "lp5_by_constraint_generation": plan.stats.lp5_by_generation,
            "seconds": plan.stats.seconds,
            "best_index": plan.best_index,
            "lp8_by_lp": plan.stats.lp8_by_lp,
            "method": plan.method,
        },
    }
    if plan.summary is not None:
        out["combinations_summary"] = summary_dict(plan.summary)
    if plan.objective.kind != "max-stability":
        out["objective"] = plan.objective.to_dict()
    if plan.analysis is not None:
        from solver.analysis import analysis_keys

        analysis_keys(out, plan.analysis)
    if plan.nominal is not None:
        out["nominal_forces"] = {
            "status": plan.nominal.status.value,
            "residual": number(plan.nominal.residual),
            "frame": "object",
            "unit": "N",
        }
    return out


def plan_to_json(plan: Plan, indent: int | None = 2) -> str:
    """The plan file as JSON text (strict JSON: no NaN or Infinity)."""
    return json.dumps(plan_to_dict(plan), indent=indent, allow_nan=False)


def read_plan(source: str | os.PathLike[str] | Mapping[str, Any]) -> dict[str, Any]:
    """Read a plan file (path or parsed dict), check its format and required keys.

    Returns the plan as a dict; its ``scenario`` can be given to
    ``load_scenario`` to re-plan and compare.  Raises ``PlanFormatError``
    naming the key.
    """
    if isinstance(source, Mapping):
        data = dict(source)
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
        load_scenario(data["scenario"])
    except ScenarioError as exc:
        raise PlanFormatError(f"scenario.{exc.key}", exc.reason) from None
    return data
