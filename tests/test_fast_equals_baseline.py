"""The fast path (one LP structure per model, hot starts, warm starts) moves no result:
it equals the straightforward exhaustive solve of benchmarks/baseline.py."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hypothesis import HealthCheck, example, given, settings

import solver
from benchmarks.baseline import baseline_plan
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import scenarios


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=2, n_max=3))
def test_fast_equals_straightforward_exhaustive(data: dict[str, Any]) -> None:
    sc = solver.load_scenario(data)
    fast = solver.plan(sc, tol=STRICT)
    ref = baseline_plan(sc, exhaustive=True)
    if ref.stability is None:
        assert not fast.stable
        return
    assert fast.stable
    assert math.isclose(fast.best.stability or 0.0, ref.stability, rel_tol=1e-6, abs_tol=1e-9)
    assert tuple(m.value for m in fast.best.modes) == ref.modes
    # every combination the baseline solved: same internal-force answer and the same z
    full = solver.plan(sc, exhaustive=True, tol=STRICT)
    for c in full.combinations:
        internal, z = ref.combos[tuple(c.force)]
        assert c.internal_force == internal
        if z is None or c.stability is None:
            assert z is None and c.stability is None
        else:
            assert math.isclose(c.stability, z, rel_tol=1e-6, abs_tol=1e-9)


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
def test_vertex_generation_equals_full_lp(data: dict[str, Any]) -> None:
    """Constraint generation over the sphere vertices gives the full problem (5)'s z,
    and its assembled solution passes the strict balance and cone checks.  Where the full LP
    runs into its time limit (HiGHS stalls on some degenerate infeasible LPs), the generation's
    answer must be "infeasible" with a Farkas certificate of no equilibrium."""
    import itertools

    from solver.exact.vertex_generation import no_equilibrium
    from solver.formulation.lp import LPStatus
    from solver.formulation.search import CombinationSolver

    model = solver.build_model(solver.load_scenario(data))
    gen = CombinationSolver(model, STRICT, generation=True)
    full = CombinationSolver(model, STRICT, generation=False)
    for mask in itertools.product([False, True], repeat=model.n):
        f = np.array(mask)
        r1, z1, _ = gen.stability(f)
        r2, z2, _ = full.stability(f)
        if r2.status is LPStatus.TIME_LIMIT:
            assert r1.status is LPStatus.INFEASIBLE and no_equilibrium(model, f, None, STRICT)
            continue
        assert r1.status == r2.status
        if z1 is None or z2 is None:
            assert z1 is z2
        else:
            assert math.isclose(z1, z2, rel_tol=1e-7, abs_tol=1e-9)
