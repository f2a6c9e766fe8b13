"""The fast method (certificates, cutting planes, constraint generation, hot and warm starts) moves no
result: through the one method interface it equals the reference method (the paper's LPs built densely
and solved directly, ``solver.formulation.reference``)."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings

import solver
from solver.errors import MethodError
from solver.exact.vertex_generation import VertexGeneration
from solver.formulation.equilibrium import no_equilibrium
from solver.formulation.lp import LPStatus
from solver.methods import METHODS, method_for
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import scenarios


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=2, n_max=3))
def test_fast_equals_reference_exhaustive(data: dict[str, Any]) -> None:
    """The fast plan (pruned) has the best modes and z of the reference's exhaustive search, and every
    combination has the reference's internal-force answer and z."""
    sc = solver.load_scenario(data)
    fast = solver.plan(sc, tol=STRICT)
    ref = solver.plan(sc, exhaustive=True, method="reference", tol=STRICT)
    assert ref.method == "reference" and fast.method == "fast"
    assert fast.status == ref.status
    if not ref.stable:
        return
    assert math.isclose(fast.best.stability or 0.0, ref.best.stability or 0.0, rel_tol=1e-6, abs_tol=1e-9)
    assert fast.best.modes == ref.best.modes
    full = solver.plan(sc, exhaustive=True, tol=STRICT)
    for c, r in zip(full.combinations, ref.combinations, strict=True):
        assert c.modes == r.modes
        assert c.internal_force == r.internal_force
        if r.stability is None or c.stability is None:
            assert r.stability is None and c.stability is None
        else:
            assert math.isclose(c.stability, r.stability, rel_tol=1e-6, abs_tol=1e-9)


def test_paper_scenarios_same_plan_by_both_methods() -> None:
    """The seven paper scenarios: the same status, best modes, z (to 1e-6), every combination and the same
    problems (5) by either method; the fast method's lattice needs no more problems (8) than the reference."""
    for path in sorted(SCENARIOS.glob("ex*.json")):
        sc = solver.load_scenario(path)
        fast, ref = solver.plan(sc, tol=STRICT), solver.plan(sc, tol=STRICT, method="reference")
        assert fast.status == ref.status, path.name
        assert fast.best.modes == ref.best.modes, path.name
        assert math.isclose(fast.best.stability or 0.0, ref.best.stability or 0.0, rel_tol=1e-6), path.name
        assert fast.stats.lp5_solved == ref.stats.lp5_solved
        assert fast.stats.lp8_solved <= ref.stats.lp8_solved
        for c, r in zip(fast.combinations, ref.combinations, strict=True):
            assert (c.modes, c.internal_force, c.pruned) == (r.modes, r.internal_force, r.pruned), path.name
            assert (c.stability is None) == (r.stability is None), path.name


def test_method_table() -> None:
    """The table names both methods; an unknown name is a ``MethodError`` naming it, from plan too."""
    assert set(METHODS) == {"fast", "reference"}
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    assert solver.plan(sc, method="reference").to_dict()["solver"]["method"] == "reference"
    assert solver.plan(sc).to_dict()["solver"]["method"] == "fast"
    with pytest.raises(MethodError, match="'simplex'"):
        solver.plan(sc, method="simplex")
    with pytest.raises(MethodError):
        method_for("", solver.build_model(sc))


def test_warm_start_moves_no_result() -> None:
    """A drag: the finger of the pinch example sweeps its face; warm and cold agree."""
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    warm = solver.WarmStart()
    for x, z in zip(np.linspace(-0.8, 0.8, 12), np.linspace(-0.3, 0.3, 12)):
        moved = sc.with_finger(0, np.array([x, 1.0, z]))
        cold = solver.plan(moved, tol=STRICT)
        hot = solver.plan(moved, tol=STRICT, warm=warm)
        assert cold.status == hot.status
        assert cold.best.modes == hot.best.modes
        assert math.isclose(cold.best.stability or 0, hot.best.stability or 0, rel_tol=1e-9, abs_tol=1e-12)
    assert warm.hits > 0
    assert len(warm.fast.block_bases) > 0


COINCIDENT = {  # found by hypothesis: three coincident fingertips; the full LP (5) stalls in HiGHS for seconds
    "format": "graspless-scenario/1",
    "object": {"shape": {"box": [1.6, 0.9, 2.310879903853567]}, "mass": 1 / 3},
    "environment": {"floor": {"mu": 0.05}},
    "motion": {"linear": [-0.9810056345174016, -0.19397923869607847, 0.0]},
    "gravity": 9.8,
    "fingers": [
        {"point": [0.8, 4.5e-10, 0.6890281955297947], "mu": 0.5963340581921095, "f_max": 13.702454747553375},
        {"point": [0.8, 4.5e-10, 0.6890281955297947], "mu": 0.773395898296303, "f_max": 5.15402907947108},
        {"point": [0.8, 4.5e-10, 0.6890281955297947], "mu": 0.5884275936945982, "f_max": 16.73010810940201},
    ],
    "model": {"cone_edges": 4},
}


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=2, n_max=3))
@example(COINCIDENT)
def test_fast_and_vertex_generation_equal_the_full_lp(data: dict[str, Any]) -> None:
    """Problem (5) of every mask: the fast method, and constraint generation over the sphere vertices
    alone, give the reference's full LP z, their assembled solutions passing the strict balance and cone
    checks.  Where the full LP runs into its time limit (HiGHS stalls on some degenerate infeasible LPs),
    the answer must be "infeasible" with a Farkas certificate of no equilibrium."""
    model = solver.build_model(solver.load_scenario(data))
    fast, reference = method_for("fast", model, STRICT), method_for("reference", model, STRICT)
    generation = VertexGeneration(model, STRICT)
    for mask in itertools.product([False, True], repeat=model.n):
        f = np.array(mask)
        r1, z1, _ = fast.solve_many([f])[0]
        r2, z2, _ = reference.solve_many([f])[0]
        r3 = generation.solve(f)
        if r2.status is LPStatus.TIME_LIMIT:
            assert r1.status is LPStatus.INFEASIBLE and no_equilibrium(model, f, None, STRICT)
            continue
        assert r1.status == r2.status == r3.status
        if z1 is None or z2 is None:
            assert z1 is z2
        else:
            assert math.isclose(z1, z2, rel_tol=1e-7, abs_tol=1e-9)
            assert math.isclose(float(r3.x[0]), z2, rel_tol=1e-7, abs_tol=1e-9)
