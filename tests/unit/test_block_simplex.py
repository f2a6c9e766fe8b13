"""The block checks' answers: a block whose basic solution is non-negative but fails the residual test is
neither certified nor given coefficients, and the other blocks' answers are those of a check without it."""

from __future__ import annotations

import numpy as np

import solver
from solver.exact import block_simplex
from solver.exact.blocks import block_generators, block_rhs
from solver.formulation.stability import stability_block, wrench_row_scale
from tests.helpers import SCENARIOS, STRICT


def _pinch_blocks() -> tuple[
    solver.GraspModel, np.ndarray, np.ndarray, np.ndarray, np.ndarray, block_simplex.BlockBases
]:
    """ex2-pinch's (model, force, d, f, B, bases): its blocks at their start basis (first finger force, 8 N)."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex2-pinch.json"))
    force = np.array([True, False])
    d = wrench_row_scale(model)
    B = block_generators(model, force, d, stability_block(model, d))
    f = np.where(force, 8.0, 0.0)
    basis = block_simplex.initial_basis(B, block_rhs(model, force, 0.0, f, d, np.zeros(1, dtype=np.int64))[0], STRICT)
    assert basis is not None
    return model, force, d, f, B, block_simplex.BlockBases(B, basis, len(model.l), STRICT)


def _bases(z: float) -> tuple[block_simplex.BlockBases, np.ndarray, np.ndarray]:
    """ex2-pinch's blocks at their start basis and the blocks' right-hand sides at ``z`` with their scales."""
    model, force, d, f, _, bases = _pinch_blocks()
    b = block_rhs(model, force, z, f, d, np.arange(len(model.l)))
    return bases, b, np.maximum(1.0, np.abs(b).max(axis=1))


def test_a_block_failing_the_residual_test_has_no_coefficients() -> None:
    bases, b, scale = _bases(0.5)
    ok, K, rays = bases.check(b, scale, pivots=0, keep=False)
    x = np.einsum("nij,nj->ni", bases.inverse, b)
    wrong = ok & (x.min(axis=1) >= 0) & (np.abs(b).max(axis=1) > 1e-3)
    wrong[wrong.nonzero()[0][2:]] = False  # two certified blocks, their inverses doubled: x >= 0, B K_j = 2 b_j
    assert wrong.sum() == 2 and ok.sum() > 2
    bases.inverse[wrong] *= 2.0
    ok2, K2, rays2 = bases.check(b, scale, pivots=0, keep=False)
    assert not ok2[wrong].any()
    np.testing.assert_array_equal(ok2[~wrong], ok[~wrong])
    assert not K2[wrong].any()  # zero rows, as for any block not certified
    np.testing.assert_array_equal(K2[~wrong], K[~wrong])
    np.testing.assert_array_equal(rays2, rays)


def test_answers_of_a_check_with_cuts_and_certificates() -> None:
    """Certified blocks solve B k = b_j within the tolerance; cut ones have a ray and no coefficients."""
    bases, b, scale = _bases(2.6)
    ok, K, rays = bases.check(b, scale)
    cut = np.abs(rays).max(axis=1) > 0
    assert ok.any() and cut.any() and not (ok & cut).any()
    assert not K[~ok].any() and not rays[~cut].any()
    assert (K[ok] >= 0).all()
    assert (np.abs(K[ok] @ bases.B.T - b[ok]).max(axis=1) <= STRICT.certificate * scale[ok]).all()


def test_block_bases_certificates_and_cuts() -> None:
    """Certified blocks solve B k = b, k >= 0; every ray is a Farkas cut of its block; each block is one
    of the two (or open); a far-out z is refuted for every block."""
    model, force, d, f, B, bases = _pinch_blocks()
    big = max(float(np.abs(B).max()), 1.0)
    for z in (0.5, 2.0, 2.6, 50.0):
        b = block_rhs(model, force, z, f, d, np.arange(len(model.l)))
        scale = np.maximum(1.0, np.abs(b).max(axis=1))
        ok, K, rays = bases.check(b, scale)
        cut = np.abs(rays).max(axis=1) > 0
        assert not (ok & cut).any()
        assert (K[ok] >= 0).all()
        assert np.abs(K[ok] @ B.T - b[ok]).max(initial=0.0) <= STRICT.certificate * scale.max()
        rho = rays[cut] / np.abs(rays[cut]).max(axis=1, keepdims=True)
        assert (rho @ B).max(initial=0.0) <= STRICT.cut * big
        assert ((rho * b[cut]).sum(axis=1) > 0).all()
        if z == 50.0:
            assert cut.all()
        if z == 0.5:
            assert ok.all()
