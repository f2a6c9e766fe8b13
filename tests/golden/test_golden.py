"""The seven paper scenarios give their golden plans (tests/golden/, see tests/golden_plans.py).

The paper table (test_paper_table.py) pins the answers to the paper's printed
rounding; these pin them to 1e-6, so a refactoring that changes an answer in
the fourth decimal is caught.  Regenerate with ``python -m tests.golden_plans``.
"""

from __future__ import annotations

import copy
import json

import pytest

from tests.golden_plans import GOLDEN_TOL, PAPER_SCENARIOS, differences, fresh_plan, golden_path


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_plan_matches_golden(name: str) -> None:
    want = json.loads(golden_path(name).read_text())
    got = fresh_plan(name)
    assert differences(got, want) == []
    assert got["scenario"] == want["scenario"]


def test_comparison_sees_a_change_beyond_the_tolerance() -> None:
    """The comparison is not vacuous: a stability off by 10x the tolerance, a changed mode, are reported."""
    want = json.loads(golden_path("ex1-pinch").read_text())
    got = copy.deepcopy(want)
    assert differences(got, want) == []
    got["best"]["stability"] += 10 * GOLDEN_TOL * (1 + abs(got["best"]["stability"]))
    assert [d for d in differences(got, want) if d.startswith("best.stability")]
    got = copy.deepcopy(want)
    got["combinations"][0]["modes"] = ["force"] * len(got["combinations"][0]["modes"])
    assert [d for d in differences(got, want) if d.startswith("combinations[0].modes")]
    got = copy.deepcopy(want)
    got["best"]["f_com"] = [None if f is not None else 1.0 for f in got["best"]["f_com"]]
    assert [d for d in differences(got, want) if d.startswith("best.f_com")]
    got = copy.deepcopy(want)
    got["best"]["stability"] += 0.1 * GOLDEN_TOL
    assert differences(got, want) == []
