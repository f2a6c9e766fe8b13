"""The paper's numerical examples (Section IV): modes exactly, z within 0.06, f_com within 0.3."""

from __future__ import annotations

import numpy as np
import pytest

import solver
from solver.methods import maximise_stability
from tests.helpers import SCENARIOS, STRICT

P, F = "position", "force"

# name: (modes of best, alternatives that tie by symmetry, z, f_com of the force fingers)
TABLE = {
    "ex1-push": ((P, P), [], 0.6, []),
    "ex1-pinch": ((F, P), [(P, F)], 2.4, [6.5]),
    "ex1-drag": ((F, F), [], 1.7, [10.0, 10.0]),
    "ex2-pinch": ((F, P), [(P, F)], 2.5, [8.8]),
    "ex2-top-side": ((P, P), [], 1.2, []),
    # finger 0 at (-1/2, 0, 1/2) position, finger 1 at (1/2, 0, 1/2) force, as in the paper
    "ex3-pinch-x": ((P, F), [], 4.0, [10.0]),
    # the paper prints f_com = 10 here; the model's optimum is 8.92 (see test below)
    "ex3-pinch-y": ((F, P), [(P, F)], 2.9, [8.92]),
}


@pytest.mark.parametrize("name", sorted(TABLE))
@pytest.mark.parametrize("exhaustive", [False, True])
def test_paper_table(name: str, exhaustive: bool) -> None:
    modes, alternatives, z, f_com = TABLE[name]
    plan = solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json"), exhaustive=exhaustive, tol=STRICT)
    assert plan.status is solver.PlanStatus.STABLE
    assert tuple(m.value for m in plan.best.modes) == modes
    equivalent = sorted(tuple(m.value for m in e.modes) for e in plan.equivalent)
    if exhaustive:
        # The full search may find more ties among combinations that pruning skips
        # (ex2-top-side: position/force with f_com 0.03 N ties with position/position).
        assert set(alternatives) <= set(equivalent)
    else:
        assert equivalent == sorted(alternatives)
    assert plan.best.stability == pytest.approx(z, abs=0.06)
    forces = [f for f in plan.best.f_com if f is not None]
    assert forces == pytest.approx(f_com, abs=0.3)
    for e in plan.equivalent:
        assert e.stability == pytest.approx(plan.best.stability, rel=1e-6)


def test_pyramid_pinch_y_commanded_force_differs_from_paper() -> None:
    """Example 3, pinch at (0, +-1/2, 1/2): the paper prints f_com = 10 and z = 2.9.

    Under the spec's cone convention the optimum of problem (5) is f_com = 8.92
    with z = 2.857 (the paper's 2.9 within its rounding); commanding 10 N
    instead gives only z = 2.41.  We keep the model's optimum and document the
    difference (README, "Paper table").
    """
    scenario = solver.load_scenario(SCENARIOS / "ex3-pinch-y.json")
    model = solver.build_model(scenario)
    force = np.array([True, False])
    _, z_opt, f_opt = maximise_stability(model, force, STRICT)
    _, z_10, _ = maximise_stability(model, force, STRICT, f_com=np.array([10.0, np.nan]))
    assert z_opt is not None and z_10 is not None
    assert f_opt[0] == pytest.approx(8.918, abs=0.005)
    assert z_opt == pytest.approx(2.857, abs=0.002)
    assert z_10 == pytest.approx(2.408, abs=0.002)
    assert z_10 < z_opt - 0.4


def test_paper_quantities() -> None:
    """J and Q_known as printed in Section IV."""
    ex1 = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    sc1 = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    assert np.allclose(sc1.body.inertia, np.diag([5 / 12, 5 / 12, 2 / 3]))
    assert np.allclose(ex1.Q_known, [0, 0, -9.8, 0, 0, 0])
    sc2 = solver.load_scenario(SCENARIOS / "ex2-pinch.json")
    assert np.allclose(sc2.body.inertia, np.diag([5 / 12, 5 / 12, 1 / 6]))
    ex2 = solver.build_model(sc2)
    assert np.allclose(ex2.Q_known, [4.9, 0, -8.487, 0, 0, 0], atol=1e-3)
    assert [c.state.value for c in ex2.env] == ["static", "static"]
    sc3 = solver.load_scenario(SCENARIOS / "ex3-pinch-x.json")
    assert np.allclose(sc3.body.inertia, np.diag([7 / 20, 7 / 20, 2 / 5]))
    assert np.allclose(sc3.body.com, 0.0, atol=1e-12)
