"""The certificates that spare LPs: problem (8) by NNLS / Farkas, the vertex blocks of problem (5),
and the appended-block LP data of the constraint generation."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import solver
from solver.backends import highs
from solver.exact.blocks import block_generators, block_rhs, relaxation_start, vertex_blocks
from solver.exact.certifier import Certifier
from solver.exact.internal_force_certificates import decide_by_certificate
from solver.exact.vertex_generation import VertexGeneration
from solver.formulation.checks import check_internal_force
from solver.formulation.internal_force import build_internal_force_lp, internal_force_bounds
from solver.formulation.lp import LPStatus
from solver.formulation.stability import build_stability_lp, wrench_row_scale
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import scenarios

PAPER = sorted(SCENARIOS.glob("ex*.json"))


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_vertex_blocks_are_the_full_problem(path: Any) -> None:
    """All 76 appended blocks, in order, are exactly stability_matrix and its row bounds."""
    model = solver.build_model(solver.load_scenario(path))
    for mask in itertools.product([False, True], repeat=model.n):
        force = np.array(mask)
        full, lay = build_stability_lp(model, force)
        A = full.cleaned().A.toarray()
        vb = vertex_blocks(model, np.arange(len(model.l)), force, first_row=0)
        got = np.hstack([vb.rows_matrix(lay.first).toarray(), vb.cols_matrix().toarray()])
        assert np.array_equal(got, A)
        assert np.array_equal(vb.row_lower, full.row_lower) and np.array_equal(vb.row_upper, full.row_upper)
    # a subset appended after other rows: those vertices' rows and block columns, moved down
    rb, w, first = 6 + model.n, lay.width, lay.first
    vb = vertex_blocks(model, np.array([40, 3]), force, first_row=24)
    cols, rows = vb.cols_matrix().toarray(), vb.rows_matrix(first).toarray()
    assert cols.shape == (24 + 2 * rb, 2 * w) and not cols[:24].any()
    for q, j in enumerate([40, 3]):
        block = A[j * rb : (j + 1) * rb]
        assert np.array_equal(rows[q * rb : (q + 1) * rb], block[:, :first])
        assert np.array_equal(
            cols[24 + q * rb : 24 + (q + 1) * rb, q * w : (q + 1) * w], block[:, first + j * w : first + (j + 1) * w]
        )
    start = relaxation_start(model, force)
    assert start.shape == (0, 1 + model.n) and start.maximize and start.c[0] == 1.0


def test_appended_relaxation_equals_full_lp() -> None:
    """Appending every block to the empty relaxation in HiGHS gives the full LP's optimum."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    force = np.array([False, True])
    s = highs.HighsSession(relaxation_start(model, force))
    s.append(vertex_blocks(model, np.arange(30), force, 0))
    s.append(vertex_blocks(model, np.arange(30, 76), force, s.shape[0]))
    r1 = s.solve()
    r2 = highs.solve(build_stability_lp(model, force)[0])
    assert r1.ok and r2.ok
    assert r1.objective == pytest.approx(r2.objective, rel=1e-9)
    assert r1.objective == pytest.approx(2.3720, abs=5e-5)
    with pytest.raises(solver.SolverError):
        s.append(vertex_blocks(model, np.arange(2), force, first_row=0))  # not at the end


def test_certifier_feasible_and_infeasible_blocks() -> None:
    """At the optimum every block is certified with B k = b, k >= 0; above it some block is shown
    infeasible, and the cut found is a valid Farkas vector."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    force = np.array([False, True])
    gen = VertexGeneration(model, STRICT)
    res = gen.solve(force)
    z, f = res.x[0], res.x[1:3]
    d = wrench_row_scale(model)
    B = block_generators(model, force, d)
    b = block_rhs(model, force, z, f, d, np.arange(76))
    cert = Certifier(B, STRICT)
    ok, K, bad = cert.certify(b)
    assert ok.all() and not bad.any()
    assert np.abs(K @ B.T - b).max() <= 1e-9 and K.min() >= 0.0
    b_up = block_rhs(model, force, 1.05 * z, f, d, np.arange(76))
    ok, K, bad = Certifier(B, STRICT).certify(b_up)
    assert bad.any() and not (ok & bad).any() and (ok | bad).all()
    c2 = Certifier(B, STRICT)
    c2.certify(b_up)
    assert len(c2.cuts)
    rho = c2.cuts[0]
    assert (B.T @ rho).max() <= 1e-8
    assert (b_up @ rho).max() > 0.0  # it separates some block from the cone


def test_certifier_fast_paths_agree_with_nnls() -> None:
    """Cuts kept in one batch are those kept one at a time; a square support's solve certifies
    exactly the blocks inside its simplicial cone, each with B k = b, k >= 0."""
    from scipy.optimize import nnls

    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex2-top-side.json"))
    force = np.array([False, False])
    d = wrench_row_scale(model)
    B = block_generators(model, force, d)
    z = VertexGeneration(model, STRICT).solve(force).x[0]
    b = block_rhs(model, force, z, np.zeros(model.n), d, np.arange(76))
    found = Certifier(B, STRICT)
    found.certify(block_rhs(model, force, 1.5 * z, np.zeros(model.n), d, np.arange(76)))
    assert len(found.cuts) >= 2
    rng = np.random.default_rng(7)
    Y = np.vstack([rng.normal(size=(20, B.shape[0])), 3.0 * found.cuts, -found.cuts, np.zeros((1, B.shape[0]))])
    one = Certifier(B, STRICT)
    kept_one = [one.add_cut(y) for y in Y]
    many = Certifier(B, STRICT)
    assert many.add_cuts(Y) == sum(kept_one) >= 2 * len(found.cuts)
    assert np.allclose(np.sort(many.cuts, axis=0), np.sort(one.cuts, axis=0), rtol=0, atol=1e-15)
    rows = B.shape[0]
    x, r = nnls(B, b[0])
    support = np.flatnonzero(x > STRICT.support)
    assert r < 1e-9 and len(support) == rows  # the test needs a basis
    scale = np.maximum(1.0, np.abs(b).max(axis=1))
    good, K = Certifier(B, STRICT).library.solve_on_basis(support, b, scale)
    assert good[0] and 0 < good.sum() < len(b)  # it answers some blocks, not all
    assert np.abs(K[good] @ B.T - b[good]).max() <= 1e-9 and K.min() >= 0.0
    assert not K[~good].any()
    inside = np.linalg.solve(B[:, support], b.T).min(axis=0) >= -1e-12
    assert np.array_equal(good, inside)


def _lp8_status(model: solver.GraspModel, force: np.ndarray) -> LPStatus:
    lp = build_internal_force_lp(model, force)
    lo, hi = internal_force_bounds(model, force)
    s = highs.HighsSession(lp)
    s.set_bounds(lo, hi)
    return s.solve().status


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_internal_force_certificate_agrees_with_lp_paper(path: Any) -> None:
    model = solver.build_model(solver.load_scenario(path))
    decided = 0
    for mask in itertools.product([False, True], repeat=model.n):
        force = np.array(mask)
        cert = decide_by_certificate(model, force, STRICT)
        if cert is not None:
            decided += 1
            assert cert.status == _lp8_status(model, force)
    assert decided >= 2**model.n - 1


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=1, n_max=4))
def test_internal_force_certificate_agrees_with_lp(data: dict[str, Any]) -> None:
    """Whenever the NNLS / Farkas certificate decides problem (8), HiGHS's LP says the same."""
    model = solver.build_model(solver.load_scenario(data))
    for mask in itertools.product([False, True], repeat=model.n):
        force = np.array(mask)
        cert = decide_by_certificate(model, force, STRICT)
        if cert is None:
            continue
        assert cert.status == _lp8_status(model, force)
        if cert.ok:
            check_internal_force(model, force, cert.x, STRICT)


def test_lp8_by_certificates_is_the_reference_answer() -> None:
    """Problem (8) of every mask: the fast method (certificates first) gives the reference method's
    answer (every problem (8) a dense LP)."""
    from solver.methods import method_for

    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex2-pinch.json"))
    fast, reference = method_for("fast", model, STRICT), method_for("reference", model, STRICT)
    for mask in itertools.product([False, True], repeat=model.n):
        force = np.array(mask)
        assert fast.internal_force(force).status == reference.internal_force(force).status


def test_no_equilibrium_certificate() -> None:
    """The Farkas fallback used when HiGHS cannot decide problem (5): false where (5) is feasible,
    true where it is not (the pinch with the object's weight a hundred times what the fingers hold)."""
    from solver.formulation.equilibrium import no_equilibrium

    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    model = solver.build_model(sc)
    for mask in ([False, True], [True, False], [True, True]):
        assert not no_equilibrium(model, np.array(mask), None, STRICT)
    data = sc.to_dict()
    data["object"]["mass"] = 1000.0 * float(data["object"].get("mass", 1.0))
    heavy = solver.build_model(solver.load_scenario(data))
    for mask in ([False, True], [True, True]):
        force = np.array(mask)
        assert no_equilibrium(heavy, force, None, STRICT)
        assert VertexGeneration(heavy, STRICT).solve(force).status is LPStatus.INFEASIBLE
