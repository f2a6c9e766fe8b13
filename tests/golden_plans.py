"""Golden plans of the paper's seven scenarios: tests/golden/NAME.plan.json.

Each golden file is the plan file (``Plan.to_dict()``) the solver wrote for
assets/scenarios/NAME.json with the strict tolerances, default search, minus
the run's wall time.  ``tests/golden/test_golden.py`` compares a fresh plan with it:
status, modes, internal force, pruning and LP statuses exactly; stability and
f_com within ``GOLDEN_TOL`` (absolute, plus as much relative).

Regenerate them (only after a change that is meant to change the answers, and
say why in the commit)::

    python -m tests.golden_plans
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import solver
from tests.helpers import SCENARIOS, STRICT

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
#: The seven scenarios of the paper's Section IV.
PAPER_SCENARIOS = (
    "ex1-push",
    "ex1-pinch",
    "ex1-drag",
    "ex2-pinch",
    "ex2-top-side",
    "ex3-pinch-x",
    "ex3-pinch-y",
)
#: Agreement asked of stability z and f_com [N]: absolute, plus as much relative.
GOLDEN_TOL = 1e-6


def golden_path(name: str) -> Path:
    return GOLDEN_DIR / f"{name}.plan.json"


def fresh_plan(name: str) -> dict[str, Any]:
    """The plan file of assets/scenarios/NAME.json as the solver writes it now, without its wall time."""
    p = solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json"), tol=STRICT)
    d = json.loads(p.to_json())
    d["solver"].pop("seconds", None)
    return d


def _close(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=GOLDEN_TOL, abs_tol=GOLDEN_TOL)


def _choice_differences(where: str, got: dict[str, Any], want: dict[str, Any]) -> list[str]:
    out = []
    if got["modes"] != want["modes"]:
        out.append(f"{where}.modes: {got['modes']} != {want['modes']}")
    if not _close(got["stability"], want["stability"]):
        out.append(f"{where}.stability: {got['stability']} != {want['stability']}")
    if got.get("stability_unbounded") != want.get("stability_unbounded"):
        out.append(f"{where}.stability_unbounded differs")
    if len(got["f_com"]) != len(want["f_com"]) or not all(map(_close, got["f_com"], want["f_com"])):
        out.append(f"{where}.f_com: {got['f_com']} != {want['f_com']}")
    return out


def differences(got: dict[str, Any], want: dict[str, Any]) -> list[str]:
    """What differs between two plan files in the fields a golden plan pins (empty: they agree)."""
    out = []
    if got["status"] != want["status"]:
        out.append(f"status: {got['status']} != {want['status']}")
    out += _choice_differences("best", got["best"], want["best"])
    if len(got["equivalent"]) != len(want["equivalent"]):
        out.append(f"equivalent: {len(got['equivalent'])} != {len(want['equivalent'])} choices")
    else:
        for i, (g, w) in enumerate(zip(got["equivalent"], want["equivalent"])):
            out += _choice_differences(f"equivalent[{i}]", g, w)
    if len(got["combinations"]) != len(want["combinations"]):
        return [*out, f"combinations: {len(got['combinations'])} != {len(want['combinations'])}"]
    for i, (g, w) in enumerate(zip(got["combinations"], want["combinations"])):
        out += _choice_differences(f"combinations[{i}]", g, w)
        for key in ("internal_force", "pruned", "stability_lp"):
            if g.get(key) != w.get(key):
                out.append(f"combinations[{i}].{key}: {g.get(key)!r} != {w.get(key)!r}")
    if got["solver"]["best_index"] != want["solver"]["best_index"]:
        out.append(f"solver.best_index: {got['solver']['best_index']} != {want['solver']['best_index']}")
    return out


def regenerate() -> None:
    GOLDEN_DIR.mkdir(exist_ok=True)
    for name in PAPER_SCENARIOS:
        golden_path(name).write_text(json.dumps(fresh_plan(name), indent=2, allow_nan=False) + "\n")
        print(f"wrote {golden_path(name)}")


if __name__ == "__main__":
    regenerate()
