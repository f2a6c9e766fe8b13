"""The planner's cost is never worse than that of a sequence built by hand for the same task: another order
of the same primitives, more primitives, the scenario's own grasp, a grasp known to hold, a split slide."""

from __future__ import annotations

import json

import numpy as np
import pytest

import solver
from solver.task.evaluator import Evaluator
from solver.task.primitives import slide, tumble
from solver.task.search import plan_sequence
from solver.task.sequences import candidates
from tests.task_cases import TASKS, planned, resolve_problems


def cost(m: solver.Manipulation) -> float:
    assert m.totals is not None, m.reason
    return m.totals.cost


def tumble_grasp() -> np.ndarray:
    """The grasp the planner found for the cuboid's tumble: known to hold the whole tumble."""
    first = planned("ex2-tumble").steps[0].samples[0]
    return np.array(first.points, dtype=float)


@pytest.mark.parametrize("name", ["ex2-next-face", "ex2-area"])
def test_no_other_sequence_of_as_many_primitives_or_one_more_is_cheaper(name: str) -> None:
    best = planned(name)
    task = best.task
    others = [c for c in candidates(task) if c.count <= best.totals.primitives + 1]  # type: ignore[union-attr]
    assert len(others) >= 1
    memo = Evaluator(task, None)  # the sequences share their primitives' plans
    for c in others:
        m = plan_sequence(task, c.primitives, evaluator=memo)
        if m.planned:
            assert cost(m) >= cost(best) - 1e-9, [p.kind for p in c.primitives]


def test_the_scenarios_own_grasp_for_a_slide_is_no_cheaper() -> None:
    task = solver.read_task(TASKS / "ex1-slide.json")
    pinch = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    hand = plan_sequence(task, [slide(task.body, task.start, (-0.5, 0.2))], [pinch])
    assert hand.planned and resolve_problems(json.loads(hand.to_json())) == []
    assert cost(planned("ex1-slide")) <= cost(hand)


def test_a_grasp_known_to_hold_in_either_order_and_a_split_slide_are_no_cheaper() -> None:
    task = solver.read_task(TASKS / "ex2-next-face.json")
    G = tumble_grasp()
    t = tumble(task.body, task.start, 1, task.step)  # about the +x edge of the face it stands on
    assert t.end.face == task.goal.face
    then_slide = [t, slide(task.body, t.end, (0.5, 0.0))]
    first = slide(task.body, task.start, (0.5, 0.0))
    slide_first = [first, tumble(task.body, first.end, 1, task.step)]
    half = slide(task.body, task.start, (0.25, 0.0))
    t2 = tumble(task.body, half.end, 1, task.step)
    split = [half, t2, slide(task.body, t2.end, (0.25, 0.0))]
    best = cost(planned("ex2-next-face"))
    tried, memo = 0, Evaluator(task, None)
    for prims in (then_slide, slide_first, split):
        hand = plan_sequence(task, prims, [G] * len(prims), evaluator=memo)
        if hand.planned:
            tried += 1
            assert best <= cost(hand), [p.kind for p in prims]
    assert tried >= 1  # the known grasp holds the tumble then the slide at least


def test_keeping_the_start_grasp_or_regrasping_by_hand_is_no_cheaper() -> None:
    task = solver.read_task(TASKS / "ex2-regrasp.json")
    t = tumble(task.body, task.start, 1, task.step)
    keep = plan_sequence(task, [t], [np.array([f.point for f in task.scenario.fingers])])
    assert not keep.planned  # the paper's pinch cannot lift the cuboid off its face
    moved = plan_sequence(task, [t], [tumble_grasp()])  # both fingers moved to a grasp that holds
    assert moved.planned and moved.totals is not None and moved.totals.regrasps == 2
    assert cost(planned("ex2-regrasp")) <= cost(moved)
