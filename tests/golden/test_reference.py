"""The reference method (``solver.formulation.reference``): the paper's table by it, and its dense LP data
checked without a solver against the fast method's solutions (the two methods' layouts agree)."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import solver
from solver.formulation.lp import DenseLP
from solver.formulation.reference import dense_internal_force_lp, dense_stability_lp
from solver.methods import method_for
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import scenarios

P, F = "position", "force"

# the paper's Section IV (as tests/golden/test_paper_table.py): modes of best and z
PAPER = {
    "ex1-push": ((P, P), 0.6),
    "ex1-pinch": ((F, P), 2.4),
    "ex1-drag": ((F, F), 1.7),
    "ex2-pinch": ((F, P), 2.5),
    "ex2-top-side": ((P, P), 1.2),
    "ex3-pinch-x": ((P, F), 4.0),
    "ex3-pinch-y": ((F, P), 2.9),
}


@pytest.mark.parametrize("name", sorted(PAPER))
def test_paper_table_by_the_reference(name: str) -> None:
    modes, z = PAPER[name]
    plan = solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json"), method="reference", tol=STRICT)
    assert plan.status is solver.PlanStatus.STABLE
    assert tuple(m.value for m in plan.best.modes) == modes
    assert plan.best.stability == pytest.approx(z, abs=0.06)


def _holds(lp: DenseLP, x: np.ndarray, room: float) -> None:
    """``x`` is feasible for ``lp`` to ``room`` (absolute, on rows and bounds)."""
    assert x.shape == lp.c.shape
    if len(lp.b_eq):
        assert np.abs(lp.A_eq @ x - lp.b_eq).max() <= room
    if len(lp.b_ub):
        assert (lp.A_ub @ x - lp.b_ub).max() <= room
    assert (x >= lp.lower - room).all() and (x <= lp.upper + room).all()


def _fast_solutions_hold(model: solver.GraspModel) -> int:
    """Every mask's fast problem (5) solution is feasible for the dense LP with objective -z, and every
    internal force the fast method finds for problem (8) is feasible there; how many were checked."""
    fast = method_for("fast", model, STRICT)
    scale = max(1.0, float(np.abs(model.R_half @ model.Q_known).max()), float(model.f_max.max(initial=1.0)))
    checked = 0
    for mask in itertools.product([False, True], repeat=model.n):
        force = np.array(mask)
        res, z, _ = fast.solve_many([force])[0]
        if res.ok and z is not None:
            lp = dense_stability_lp(model, force)
            _holds(lp, res.x, 1e-6 * scale)
            assert float(lp.c @ res.x) == pytest.approx(-z, rel=1e-12, abs=1e-12)
            checked += 1
        r8 = fast.internal_force(force)
        if r8.ok:
            _holds(dense_internal_force_lp(model, force), r8.x, 1e-6)
            checked += 1
    return checked


@pytest.mark.parametrize("name", sorted(PAPER))
def test_dense_lps_hold_the_fast_solutions(name: str) -> None:
    model = solver.build_model(solver.load_scenario(SCENARIOS / f"{name}.json"))
    assert _fast_solutions_hold(model) >= 2  # the test looks at something


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=1, n_max=3))
def test_dense_lps_hold_the_fast_solutions_generated(data: dict[str, Any]) -> None:
    _fast_solutions_hold(solver.build_model(solver.load_scenario(data)))


def test_dense_stability_lp_shape_and_commands() -> None:
    """Problem (5) of the pinch (2 fingers, N = 76): x = [z, f_com (2), 76 blocks]; per vertex 6 wrench rows
    and one row per finger (= for a force finger, <= for a position finger); a given command fixes f_com."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    w = model.m_k + model.n * model.s
    force = np.array([True, False])
    lp = dense_stability_lp(model, force)
    assert lp.c.shape == (1 + 2 + 76 * w,) and lp.c[0] == -1.0
    assert lp.A_eq.shape == (76 * 7, len(lp.c)) and lp.A_ub.shape == (76, len(lp.c))
    assert (lp.lower[1], lp.upper[1]) == (0.0, model.f_max[0]) and (lp.lower[2], lp.upper[2]) == (0.0, 0.0)
    fixed = dense_stability_lp(model, force, np.array([6.5, np.nan]))
    assert (fixed.lower[1], fixed.upper[1]) == (6.5, 6.5)
    lp8 = dense_internal_force_lp(model, force)
    assert lp8.A_eq.shape == (7, w) and lp8.b_eq[-1] == 1.0
    assert (lp8.upper[model.m_k : model.m_k + model.s] == 0.0).all()  # the force finger takes no part
