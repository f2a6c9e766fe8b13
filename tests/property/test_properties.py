"""Property tests on generated scenarios (hypothesis): each can fail if the method is wrong."""

from __future__ import annotations

import copy
import itertools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import solver
from solver.backends import highs
from solver.formulation.checks import stability_residuals
from solver.formulation.stability import build_stability_lp, wrench_row_scale
from solver.methods import internal_force_possible, maximise_stability
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import scenarios

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def all_masks(n: int) -> list[tuple[bool, ...]]:
    return [tuple(bool(b) for b in bits) for bits in itertools.product([False, True], repeat=n)]


def same_z(a: float | None, b: float | None, rel: float = 1e-6, abs_: float = 1e-7) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


@SETTINGS
@given(scenarios())
def test_pruned_equals_exhaustive(data: dict[str, Any]) -> None:
    sc = solver.load_scenario(data)
    pruned = solver.plan(sc, tol=STRICT)
    full = solver.plan(sc, exhaustive=True, tol=STRICT)
    assert pruned.status == full.status
    assert same_z(pruned.best.stability, full.best.stability)
    if pruned.stable:
        assert pruned.best.modes == full.best.modes
        assert pruned.stats.lp5_solved <= full.stats.lp5_solved
    # every combination the pruned search solved has the same answers in the full one
    for a, b in zip(pruned.combinations, full.combinations):
        assert a.modes == b.modes
        assert a.internal_force == b.internal_force  # pruned ones by property 2
        if a.pruned is None:
            assert same_z(a.stability, b.stability)


@SETTINGS
@given(scenarios())
def test_property_1_and_2(data: dict[str, Any]) -> None:
    """Property 1: position -> force never raises z.  Property 2: internal force stays
    possible when a force finger becomes a position finger."""
    model = solver.build_model(solver.load_scenario(data))
    n = model.n
    z: dict[tuple[bool, ...], float | None] = {}
    internal: dict[tuple[bool, ...], bool] = {}
    for mask in all_masks(n):
        f = np.array(mask)
        internal[mask] = internal_force_possible(model, f, STRICT).ok
        _, z[mask], _ = maximise_stability(model, f, STRICT)
    for mask in all_masks(n):
        for i in range(n):
            if mask[i]:
                continue
            more_force = tuple(True if j == i else m for j, m in enumerate(mask))
            # property 1: z(more force) <= z(mask); infeasible (None) counts as -inf
            za, zb = z[mask], z[more_force]
            if zb is not None:
                assert za is not None and zb <= za + 1e-7 * max(1.0, abs(za))
            # property 2: internal force with more force fingers => with fewer
            if internal[more_force]:
                assert internal[mask]


@SETTINGS
@given(scenarios(), st.floats(0.1, 10.0))
def test_homogeneity(data: dict[str, Any], a: float) -> None:
    """Scaling gravity, every f_max and the external wrench by a > 0 scales z (and f_com) by a."""
    data = copy.deepcopy(data)
    data["external_wrench"] = [0.3, -0.2, 0.1, 0.05, 0.0, -0.02]
    base = solver.plan(solver.load_scenario(data), tol=STRICT)
    scaled = copy.deepcopy(data)
    scaled["gravity"] = data["gravity"] * a
    scaled["external_wrench"] = [w * a for w in data["external_wrench"]]
    for f in scaled["fingers"]:
        f["f_max"] *= a
    other = solver.plan(solver.load_scenario(scaled), tol=STRICT)
    for c1, c2 in zip(base.combinations, other.combinations):
        assert c1.internal_force == c2.internal_force
        if c1.stability is None or c2.stability is None:
            assert c1.stability is c2.stability or abs((c1.stability or 0) * a - (c2.stability or 0)) < 1e-6
        else:
            assert c2.stability == pytest.approx(c1.stability * a, rel=1e-6, abs=1e-6 * a)
    if base.stable:
        assert other.stable and base.best.stability is not None
        assert other.best.stability == pytest.approx(base.best.stability * a, rel=1e-6)
        for f1, f2 in zip(base.best.f_com, other.best.f_com):
            assert (f1 is None) == (f2 is None)


@SETTINGS
@given(scenarios(), st.floats(0.001, 100.0))
def test_length_scale_invariance(data: dict[str, Any], s: float) -> None:
    """Scaling every length by s leaves z unchanged under eq. (7)."""
    scaled = copy.deepcopy(data)
    scaled["object"]["shape"]["box"] = [x * s for x in data["object"]["shape"]["box"]]
    for f in scaled["fingers"]:
        f["point"] = [x * s for x in f["point"]]
    if "about" in scaled["motion"]:
        scaled["motion"]["about"] = [x * s for x in scaled["motion"]["about"]]
    p1 = solver.plan(solver.load_scenario(data), tol=STRICT)
    p2 = solver.plan(solver.load_scenario(scaled), tol=STRICT)
    assert p1.status == p2.status
    for c1, c2 in zip(p1.combinations, p2.combinations):
        assert c1.internal_force == c2.internal_force
        assert (c1.stability is None) == (c2.stability is None)
        if c1.stability is not None and c2.stability is not None:
            assert c2.stability == pytest.approx(c1.stability, rel=1e-5, abs=1e-6)


@SETTINGS
@given(scenarios(), st.data())
def test_swapping_fingers_permutes_plan(data: dict[str, Any], draw: Any) -> None:
    n = len(data["fingers"])
    i, j = draw.draw(st.sampled_from(list(itertools.combinations(range(n), 2))))
    swapped = copy.deepcopy(data)
    swapped["fingers"][i], swapped["fingers"][j] = swapped["fingers"][j], swapped["fingers"][i]
    p1 = solver.plan(solver.load_scenario(data), exhaustive=True, tol=STRICT)
    p2 = solver.plan(solver.load_scenario(swapped), exhaustive=True, tol=STRICT)
    perm = list(range(n))
    perm[i], perm[j] = j, i
    by_modes = {c.modes: c for c in p2.combinations}
    for c in p1.combinations:
        c2 = by_modes[tuple(c.modes[perm[k]] for k in range(n))]
        assert c.internal_force == c2.internal_force
        assert same_z(c.stability, c2.stability, rel=1e-6, abs_=1e-6)
    assert same_z(p1.best.stability, p2.best.stability, rel=1e-6, abs_=1e-6)
    if p1.stable:
        ties1 = {p1.best.modes, *(e.modes for e in p1.equivalent)}
        permuted = tuple(p2.best.modes[perm[k]] for k in range(n))
        assert permuted in ties1


@SETTINGS
@given(scenarios())
def test_residuals(data: dict[str, Any]) -> None:
    """The LP's contact forces balance the wrench and stay in their cones, to HiGHS's tolerance.

    HiGHS keeps each row within its feasibility tolerance, 1e-7, in the LP's
    own rows, whose wrench rows are scaled by d = ``wrench_row_scale``: so
    the wrench residual is below 1e-7 / min(d).  (A case hypothesis
    found: row violation 9.7e-8, wrench residual 1.59e-7 with min(d) = 0.61.)
    """
    model = solver.build_model(solver.load_scenario(data))
    bound = 1e-7 / float(wrench_row_scale(model).min())
    for mask in all_masks(model.n):
        f = np.array(mask)
        lp, lay = build_stability_lp(model, f)
        r = highs.solve(lp, STRICT)
        if not r.ok:
            continue
        residual, violation = stability_residuals(model, f, r.x, lay)
        assert residual < bound
        assert violation < 1e-7


@pytest.mark.parametrize(
    "name,mask", [("ex1-pinch", (True, False)), ("ex2-top-side", (False, False)), ("ex3-pinch-x", (False, True))]
)
def test_z_converges_with_cone_edges(name: str, mask: tuple[bool, bool]) -> None:
    """Doubling s nests the cones (edges of s are edges of 2s): z never falls, and the
    last step is small, both against z and against the largest earlier step."""
    data = solver.load_scenario(SCENARIOS / f"{name}.json").to_dict()
    zs = []
    for s in (6, 12, 24, 48, 96):
        data["model"]["cone_edges"] = s
        model = solver.build_model(solver.load_scenario(data))
        _, z, _ = maximise_stability(model, np.array(mask), STRICT)
        assert z is not None
        zs.append(z)
    steps = np.diff(zs)
    assert np.all(steps >= -1e-7)
    assert steps[-1] <= steps[:-1].max() / 5
    assert steps[-1] / zs[-1] < 2e-3
