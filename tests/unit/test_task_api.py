"""The Python API the planner's worker calls: ``solver.plan_task`` with a progress callback and a cancel check,
the lazy exports, and a frozen result."""

from __future__ import annotations

import dataclasses

import pytest

import solver
from tests.task_cases import TASKS


def test_the_api_is_exported_lazily() -> None:
    for name in ("plan_task", "read_task", "Manipulation", "Task", "TaskError", "TaskCancelled"):
        assert name in solver.__all__ and getattr(solver, name) is not None


def test_progress_is_reported_and_a_cancel_stops_the_search() -> None:
    task = solver.read_task(TASKS / "ex1-slide.json")
    seen: list[tuple[int, int]] = []
    with pytest.raises(solver.TaskCancelled):
        solver.plan_task(task, progress=lambda done, total: seen.append((done, total)), cancelled=lambda: bool(seen))
    assert seen and all(total == task.budget.solves and 0 <= done <= total for done, total in seen)


def test_the_result_is_frozen_and_carries_every_sample_for_playback() -> None:
    m = solver.plan_task(solver.read_task(TASKS / "ex1-slide.json"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.status = "budget"  # type: ignore[misc]
    (s0, s1) = m.samples()
    assert s0.rotation.shape == (3, 3) and len(s0.points) == m.task.scenario.n
    assert s0.modes == s1.modes and s0.stability == s1.stability  # a slide: one scenario in the object frame
    assert s1.position == pytest.approx(m.task.goal.position)
