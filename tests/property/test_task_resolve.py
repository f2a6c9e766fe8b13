"""Every step of every returned manipulation, re-solved independently from the file alone, meets the least
stability: the example tasks' manipulations, and those of generated tasks (boxes slid, turned and tumbled)."""

from __future__ import annotations

import json
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import solver
from tests.schemas import validate
from tests.task_cases import document, resolve_problems

EXAMPLES = ["ex2-tumble", "ex1-slide", "ex2-next-face", "ex2-area", "ex1-turn", "ex2-regrasp"]


def test_every_sample_of_the_example_manipulations_resolves_to_its_stability() -> None:
    for name in EXAMPLES:
        doc = document(name)
        assert doc["status"] == "planned", name
        assert resolve_problems(doc) == [], name


def test_the_check_would_catch_a_sample_that_does_not_hold() -> None:
    doc = document("ex1-slide")
    bad = json.loads(json.dumps(doc))
    sample = bad["steps"][0]["samples"][0]
    sample["stability"] *= 1.01
    assert any("re-solved z" in p for p in resolve_problems(bad))
    bad["task_file"]["min_stability"] = 1e3
    assert any("below min_stability" in p for p in resolve_problems(bad))


@st.composite
def box_tasks(draw: st.DrawFn) -> dict[str, object]:
    """A box on the floor with two fingers, to be slid (and maybe turned, or tumbled onto its next face)."""
    size = [draw(st.floats(0.6, 2.0)) for _ in range(3)]
    goal_face = draw(st.sampled_from([2, 2, 5]))  # as the box's face indices: 2 (-z) where it stands, 5 (+x)
    yaw = draw(st.sampled_from([0.0, 0.0, 25.0]))
    d = draw(st.floats(0.2, 1.0))
    t = draw(st.floats(0.0, 2.0 * math.pi))
    x, y = d * math.cos(t), d * math.sin(t)
    if goal_face == 5:  # a tumble about the +x edge leaves the origin at x = a/2 + c/2
        x += size[0] / 2 + size[2] / 2
        yaw = 0.0
    return {
        "format": "graspless-task/1",
        "scenario": {
            "format": "graspless-scenario/1",
            "object": {"shape": {"box": size}, "mass": 1.0},
            "environment": {"floor": {"mu": draw(st.floats(0.1, 0.4))}},
            "finger_defaults": {"mu": draw(st.floats(0.4, 1.0)), "f_max": 10.0},
            "fingers": [{"point": [0, size[1] / 2, 0]}, {"point": [0, -size[1] / 2, 0]}],
        },
        "goal": {"face": goal_face, "yaw_deg": yaw, "position": [x, y]},
        "primitives": ["slide", "tumble", "pivot"],
        "min_stability": draw(st.sampled_from([0.0, 0.1])),
        "budget": {"placements": 20, "primitives": 3, "solves": 3000},
        "seed": draw(st.integers(0, 3)),
    }


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(box_tasks())
def test_every_sample_of_a_generated_manipulation_resolves_to_its_stability(task: dict[str, object]) -> None:
    m = solver.plan_task(task)
    doc = json.loads(m.to_json())
    validate(doc, "manipulation")
    if m.status != "planned":
        assert m.reason and doc["steps"] == []
        return
    assert resolve_problems(doc) == []
    assert m.totals is not None and m.totals.least_stability >= m.task.min_stability
