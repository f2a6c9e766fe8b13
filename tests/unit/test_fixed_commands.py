"""The analysis' fast path (``exact.fixed_commands``) against its LP forms, and what it hands on.

The band ends and the limiting vertex found by the blocks' checks must be
what the LPs of ``analysis.band`` / ``analysis.limiting`` give: the band to
1e-6 relative (HiGHS stops at a feasibility tolerance of 1e-7; the checks'
ends are exact to their certificates) on the paper's scenarios and
hypothesis-generated ones, the
limiting vertex a binding one (checked there by the radial LP's values).
Cases the method cannot settle come back with a status, not a number.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import solver
from solver.analysis import f_com_band, limiting_disturbance
from solver.analysis.radial import build_radial_lp
from solver.backends import highs
from solver.exact.fixed_commands import FixedCommands
from solver.formulation.lp import LPStatus
from solver.modes import mask_of
from tests.helpers import SCENARIOS
from tests.strategies import scenarios

PAPER = ["ex1-pinch", "ex1-push", "ex1-drag", "ex2-pinch", "ex2-top-side", "ex3-pinch-x", "ex3-pinch-y"]


def best_of(p: solver.Plan) -> tuple[np.ndarray, np.ndarray, float]:
    force = mask_of(p.best.modes)
    f = np.array([0.0 if v is None else v for v in p.best.f_com])
    assert p.best.stability is not None
    return force, f, float(p.best.stability)


def radial_values(p: solver.Plan, force: np.ndarray, f: np.ndarray, z: float) -> np.ndarray:
    """zeta_j = max{z : z l_j held at f}, from the radial LP (the limiting vertex's LP form)."""
    norms = np.linalg.norm(p.model.l, axis=1)
    lp, _ = build_radial_lp(p.model, force, f, p.model.l / norms[:, None], 4.0 * z * norms.max())
    res = highs.solve(lp)
    assert res.ok
    return res.x[: len(norms)] / norms


def compare(p: solver.Plan) -> None:
    if p.best.stability is None or not 0.0 < p.best.stability < np.inf:
        return
    force, f, z = best_of(p)
    fast = f_com_band(p.model, force, f, z, 0.1)
    slow = f_com_band(p.model, force, f, z, 0.1, fast=False)
    for a, b, top in zip(fast, slow, p.model.f_max):
        assert (a is None) == (b is None)
        if a is not None and b is not None:
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6 * top)
    found = limiting_disturbance(p.model, force, f, z)
    assert found is not None
    zeta = radial_values(p, force, f, z)
    assert zeta[found[1]] == pytest.approx(zeta.min(), rel=1e-6)  # a binding vertex
    assert zeta.min() == pytest.approx(z, rel=1e-6)


@pytest.mark.parametrize("name", PAPER)
def test_fast_band_and_limit_equal_their_lps_on_the_paper(name: str) -> None:
    compare(solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json")))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=2, n_max=4))
def test_fast_band_and_limit_equal_their_lps_on_generated_cases(data: dict[str, Any]) -> None:
    compare(solver.plan(solver.load_scenario(data)))


def test_what_the_method_cannot_settle_is_a_status() -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    force, f, z = best_of(p)
    i = int(np.flatnonzero(force)[0])
    fixed = FixedCommands(p.model, force, f)
    above = fixed.band_end(i, 1.5 * z, True)  # no command reaches 1.5 z*: no band end
    assert above.status is not LPStatus.OPTIMAL and np.isnan(above.objective)
    assert fixed.limiting_vertex(0.5 * z).status is not LPStatus.OPTIMAL  # nothing binds at half z*
    with pytest.raises(ValueError, match="position-controlled"):
        fixed.band_end(int(np.flatnonzero(~force)[0]), z, True)
    # and the band still comes back right after those: the state is reset for each question
    band = f_com_band(p.model, force, f, z, 0.1, fast=False)[i]
    assert band is not None
    np.testing.assert_allclose(fixed.band_end(i, 0.9 * z, True).objective, band[1], rtol=1e-6)
