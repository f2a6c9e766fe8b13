"""Physics checks with known answers: a static hold succeeds, a scenario with no stable mode fails, the bisection
finds a box's sliding threshold mu M g, the same seed gives the same result, a cancelled check says so."""

from __future__ import annotations

import numpy as np
import pytest

import solver
from solver.sim.controller import Command
from solver.sim.scene import scene_of
from solver.sim.simulate import SimOptions, simulate
from solver.sim.study import ThresholdJob, threshold
from tests.helpers import asset, box_scenario
from tests.schemas import validate

#: Short runs: the tests check outcomes, not durations.
SHORT = 0.5


def test_a_pinched_box_held_still_succeeds() -> None:
    data = asset("ex1-pinch")
    data["motion"] = {}
    sim = simulate(solver.load_scenario(data), options=SimOptions(seconds=SHORT, compare=False))
    run = sim.executed
    assert run is not None and sim.plan_status == "stable"
    assert [m.value for m in run.modes] == ["force", "position"]
    assert run.success and run.measures.followed
    assert run.measures.displacement_max < 1e-3  # 2 m box: well within the 1 cm tolerance
    assert not any(run.measures.lost_contact)
    assert all(s.planned == "static" and s.static == 1.0 for s in run.measures.supports)
    assert run.measures.peak_finger_force[0] == pytest.approx(run.f_com[0], rel=0.05)
    validate(sim.to_dict(), "simulation")


def test_a_box_nothing_slides_fails() -> None:
    """No fingers, a box that should slide: the plan has no stable mode, and the box stays where it is."""
    scenario = solver.load_scenario(box_scenario([2, 2, 1], []))
    sim = simulate(scenario, options=SimOptions(seconds=SHORT))
    assert sim.plan_status == "no-stable-mode"
    run = sim.executed
    assert run is not None and not run.success and not run.measures.followed
    assert run.measures.failure is not None and "left the desired motion" in run.measures.failure.reason
    assert all(s.planned == "sliding" for s in run.measures.supports)
    validate(sim.to_dict(), "simulation")


def test_no_execution_of_a_scenario_without_a_stable_mode_is_a_success() -> None:
    """One finger pressing on top, dragging the box by friction: the run may follow the motion (the finger
    tracks it in its face's plane), but the plan has no stable mode, so no run counts as a success."""
    scenario = solver.load_scenario(box_scenario([2, 2, 1], [[0, 0, 0.5]]))
    sim = simulate(scenario, options=SimOptions(seconds=SHORT))
    assert sim.plan_status == "no-stable-mode"
    assert len(sim.runs) == 3  # the executed one, then both combinations with the offset
    assert not any(r.success for r in sim.runs)
    assert any(r.measures.followed for r in sim.runs)  # the rule's clause is what says no here
    assert "stable mode" in sim.rule


def test_the_bisection_finds_the_sliding_threshold_of_a_box_on_the_floor() -> None:
    """A 1 kg box at rest on a floor of mu 0.2, pushed horizontally: it slides at mu M g = 1.96 N.

    (A second of motion: the rule's 1 cm then tells 2 % above mu M g from below it.)
    """
    data = box_scenario([2, 2, 1], [], linear=[0, 0, 0])
    scene = scene_of(solver.load_scenario(data))
    push = np.array([1.0, 0, 0, 0, 0, 0])  # ||.||_R of a pure force is its length
    found = threshold(ThresholdJob(scene, Command((), ()), 1.0, push, float("nan")))
    assert not found.capped
    assert found.value == pytest.approx(0.2 * 9.8, rel=0.03)
    tried = dict(found.trials)
    assert any(ok for m, ok in tried.items() if m <= 1.96) and any(not ok for m, ok in tried.items() if m >= 1.96)


def comparable(d: dict) -> dict:
    d = dict(d)
    d.pop("wall_seconds")
    return d


def test_the_same_seed_gives_the_same_result_and_another_seed_other_directions() -> None:
    scenario = solver.load_scenario(asset("ex1-push"))
    options = SimOptions(disturbances=2, seconds=SHORT, compare=False, seed=3)
    first, again = simulate(scenario, options=options), simulate(scenario, options=options)
    assert comparable(first.to_dict()) == comparable(again.to_dict())
    other = simulate(scenario, options=SimOptions(disturbances=2, seconds=SHORT, compare=False, seed=4))
    a, b = first.executed, other.executed
    assert a is not None and b is not None and a.disturbance is not None and b.disturbance is not None
    assert not np.allclose(a.disturbance.directions, b.disturbance.directions)
    assert a.disturbance.thresholds.min() > 0.0
    validate(first.to_dict(), "simulation")


def test_a_cancelled_check_comes_back_cancelled_with_what_it_has() -> None:
    scenario = solver.load_scenario(asset("ex1-push"))
    done: list[int] = []
    sim = simulate(
        scenario,
        options=SimOptions(disturbances=3, seconds=SHORT, compare=False),
        progress=lambda k, total: done.append(k),
        cancel=lambda: len(done) >= 1,
    )
    assert sim.status is solver.SimStatus.CANCELLED
    assert len(sim.runs) == 1 and sim.runs[0].disturbance is None
    assert done == [1]
