"""The HiGHS module maps every outcome to our LPStatus; infeasible and unbounded cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

import solver
from solver.backends import highs
from solver.formulation.internal_force import build_internal_force_lp
from solver.formulation.lp import LinearProgram, LPStatus
from solver.methods import maximise_stability
from tests.helpers import SCENARIOS, STRICT, box_scenario, plan_of


def lp(c, A, lo, hi, cl, cu, maximize=False) -> LinearProgram:
    return LinearProgram(
        np.array(c, float),
        sp.csc_matrix(np.array(A, float)),
        np.array(lo, float),
        np.array(hi, float),
        np.array(cl, float),
        np.array(cu, float),
        maximize,
    )


def test_optimal() -> None:
    r = highs.solve(lp([1, 1], [[1, 2]], [2], [np.inf], [0, 0], [np.inf, np.inf]))
    assert r.status is LPStatus.OPTIMAL and r.ok
    assert r.objective == 1.0 and np.allclose(r.x, [0, 1])


def test_infeasible() -> None:
    r = highs.solve(lp([0, 0], [[1, 1]], [-np.inf], [-1], [0, 0], [np.inf, np.inf]))
    assert r.status is LPStatus.INFEASIBLE and not r.ok and math.isnan(r.objective)


def test_unbounded() -> None:
    r = highs.solve(lp([1, 0], [[1, -1]], [0], [0], [0, 0], [np.inf, np.inf], maximize=True))
    assert r.status is LPStatus.UNBOUNDED


@pytest.mark.parametrize("presolve", ["off", "on"])
def test_primal_and_dual_infeasible_is_infeasible(presolve: str) -> None:
    """x1 - x2 >= 1 and x2 - x1 >= 1 cannot both hold, and the cost falls along (1, 1): the dual is
    infeasible too, where presolve may say "unbounded or infeasible".  The LP has no feasible point,
    so the answer is INFEASIBLE, never UNBOUNDED."""
    h = highs.new_highs()
    h.setOptionValue("presolve", presolve)
    r = highs.solve(lp([-1, -1], [[1, -1], [-1, 1]], [1, 1], [np.inf, np.inf], [0, 0], [np.inf, np.inf]), highs=h)
    assert r.status is LPStatus.INFEASIBLE and not r.ok and math.isnan(r.objective)


@pytest.mark.parametrize("presolve", ["off", "on"])
def test_feasible_with_an_improving_ray_is_unbounded(presolve: str) -> None:
    """max x1 + x2 with -1 <= x1 - x2 <= 1, x >= 0: feasible (the origin) and the ray (1, 1) improves
    without end; its dual is infeasible, and the answer is UNBOUNDED, never INFEASIBLE."""
    h = highs.new_highs()
    h.setOptionValue("presolve", presolve)
    r = highs.solve(lp([1, 1], [[1, -1]], [-1], [1], [0, 0], [np.inf, np.inf], maximize=True), highs=h)
    assert r.status is LPStatus.UNBOUNDED and not r.ok


def test_stability_infeasible_without_fingers() -> None:
    """A sliding cuboid with no fingers: no balance at all, problem (5) infeasible."""
    p = plan_of(box_scenario([2, 2, 1], []))
    assert p.status is solver.PlanStatus.NO_STABLE_MODE
    assert len(p.combinations) == 1
    c = p.combinations[0]
    assert c.internal_force is False and c.lp5_status is LPStatus.INFEASIBLE and c.stability is None
    d = p.to_dict()
    assert d["best"]["stability"] is None and d["combinations"][0]["stability_lp"] == "infeasible"


def test_stability_unbounded_between_walls() -> None:
    """Static contacts on two opposite walls squeeze the box: problem (5) is unbounded
    (and problem (8) says internal force, so the search never takes it)."""
    walls = []
    for y, ny in ((1.0, -1.0), (-1.0, 1.0)):
        for x in (-0.9, 0.9):
            for z in (-0.4, 0.4):
                walls.append({"point": [x, y, z], "normal": [0, ny, 0], "mu": 0.8})
    d = box_scenario([2, 2, 1], [[1, 0, 0], [-1, 0, 0]], linear=[0, 0, 0])
    d["environment"] = {"contacts": walls}
    sc = solver.load_scenario(d)
    model = solver.build_model(sc)
    r, z_max, _ = maximise_stability(model, np.array([False, False]), STRICT)
    assert r.status is LPStatus.UNBOUNDED and z_max == math.inf
    p = solver.plan(sc, tol=STRICT)
    assert all(c.internal_force for c in p.combinations)
    assert p.status is solver.PlanStatus.NO_STABLE_MODE


def test_time_limit_status() -> None:
    """An LP that hits its time limit says so; a plan whose LPs time out says time-limit."""
    from solver.formulation.stability import build_stability_lp

    tight = STRICT.with_(lp_time_limit=1e-9)
    model = solver.build_model(solver.load_scenario(box_scenario([2, 2, 1], [[0, 1, 0], [0, -1, 0]])))
    r = highs.solve(build_stability_lp(model, np.array([True, False]))[0], tight)
    assert r.status is LPStatus.TIME_LIMIT
    p = solver.plan(solver.load_scenario(box_scenario([2, 2, 1], [[0, 1, 0], [0, -1, 0]])), tol=tight)
    assert p.status is solver.PlanStatus.TIME_LIMIT
    assert p.to_dict()["status"] == "time-limit"


def test_time_limit_is_per_lp_on_reused_instances() -> None:
    """HiGHS compares time_limit with an instance's cumulative run time, and instances are pooled:
    each LP must still get the whole limit.  One instance solves until its cumulative run time is past
    the limit (a count of solves, not a clock, ends the loop); the next solve's time_limit is then set
    past that run time by the whole limit, and the solve is not cut short by the time already spent."""
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    lp = build_internal_force_lp(solver.build_model(sc), np.array([False, True]))
    limit = 1e-3
    tol = STRICT.with_(lp_time_limit=60.0)
    h = highs.new_highs(tol)
    for _ in range(100_000):
        if h.getRunTime() > 2 * limit:
            break
        assert highs.solve(lp, tol, highs=h).status is LPStatus.INFEASIBLE  # (the pinch has no squeeze here)
    spent = h.getRunTime()
    assert spent > 2 * limit, "the loop ends once the instance has run longer than the limit"
    highs.solve(lp, STRICT.with_(lp_time_limit=limit), highs=h)
    assert h.getOptionValue("time_limit")[1] == pytest.approx(spent + limit)


def test_nearly_degenerate_infeasible_lp_is_settled() -> None:
    """Found by hypothesis: two weak fingers 3e-8 m apart on a tumbling box. HiGHS's
    simplex ends in "unknown" on problem (5); the fallback (interior point) says
    infeasible, as the straightforward baseline does."""
    d = box_scenario([3.0, 1.5, 1.0], [[1.5, 0.0, 0.0], [1.5, 0.0, 2.9802322387695312e-08]], mu_env=0.5)
    d["motion"] = {"angular": [0, 1, 0], "about": [1.5, 0, -0.5]}
    d["finger_defaults"] = {"mu": 1.0, "f_max": 1.0}
    d["model"] = {"cone_edges": 4}
    p = plan_of(d, exhaustive=True)
    assert p.status is solver.PlanStatus.NO_STABLE_MODE
    assert all(c.lp5_status in (None, LPStatus.INFEASIBLE) for c in p.combinations)
