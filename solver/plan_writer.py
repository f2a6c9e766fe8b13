"""Writing a plan as the ``graspless-plan/1`` file (``Plan.to_dict()``, ``Plan.to_json()``).

The file (``docs/guide/file-formats.md``; its vocabulary and reading: ``solver.io.plan_file``): the scenario as
read (defaults filled in), the status, ``best`` and its ``equivalent`` choices, every combination of the
search in search order (a compact listing says where each stands in the order, and counts the rest), the
contacts with the best's modes and nominal forces, the solver's counts, and the objective and analysis
where the plan has them, and the fingers no fingertip can reach where there are any
(``unreachable_fingers``: ``solver.mechanics.reach``).  Numbers are strict JSON (``plan_file.number``: no
NaN, no infinity, no negative zero).
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from solver.io.plan_file import PLAN_FORMAT, number

if TYPE_CHECKING:
    from solver.formulation.search import Combination, CombinationSummary
    from solver.planning import Plan


def vector(v: np.ndarray) -> list[float]:
    """Return a (3,) array as a list of floats, no negative zero."""
    return [float(x) + 0.0 for x in v]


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
    """Return the ``combinations_summary`` key of a compact plan: what the listing leaves out, counted."""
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


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    """Return the plan file, ``graspless-plan/1``, as JSON data."""
    out: dict[str, Any] = {
        "format": PLAN_FORMAT,
        "scenario": plan.scenario.to_dict(),
        "status": plan.status.value,
        "best": plan.best.to_dict(),
        "equivalent": [e.to_dict() for e in plan.equivalent],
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
    if plan.unreachable:  # a fingertip cannot get under the table: the plan says so, its numbers as they are
        out["unreachable_fingers"] = [u.to_dict() for u in plan.unreachable]
    if plan.nominal is not None:
        out["nominal_forces"] = {
            "status": plan.nominal.status.value,
            "residual": number(plan.nominal.residual),
            "frame": "object",
            "unit": "N",
        }
    return out


def plan_to_json(plan: Plan, indent: int | None = 2) -> str:
    """Return the plan file as JSON text (strict JSON: no NaN or Infinity)."""
    return json.dumps(plan_to_dict(plan), indent=indent, allow_nan=False)


__all__ = ["plan_to_dict", "plan_to_json", "summary_dict", "vector"]
