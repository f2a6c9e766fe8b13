"""Symmetries of problem (5) (``solver.symmetry``): found where a grasp is its own mirror image, not where
a finger or the motion breaks it; a mirrored mask's answer is the other one's, mapped and checked, and
equals the answer solved for directly."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import solver
from solver.backends import highs
from solver.exact import block_simplex, symmetry
from solver.exact import cutting_plane as cp
from solver.formulation.checks import check_stability
from solver.formulation.lp import LPResult
from solver.formulation.stability import build_stability_lp, layout_of, stability_block, wrench_row_scale
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import mirrored_scenarios

MIRRORED = ["ex1-drag", "ex1-pinch", "ex1-push", "ex2-pinch", "ex3-pinch-y"]  # the fingers at (x, +-y, z)
UNMIRRORED = ["ex2-top-side", "ex3-pinch-x"]  # fingers not mirror images; mirror images in a motion along x


def _model(data: Any) -> solver.GraspModel:
    return solver.build_model(solver.load_scenario(data))


def _found(model: solver.GraspModel) -> tuple[symmetry.Symmetry, ...]:
    d = wrench_row_scale(model)
    return symmetry.symmetries(model, block_simplex.Columns(model, d, stability_block(model, d)).P, d)


@pytest.mark.parametrize("name", MIRRORED + UNMIRRORED)
def test_the_papers_symmetries(name: str) -> None:
    """The mirror images among the paper's scenarios have the symmetry that swaps their fingers, and it is
    one: P's rows mapped are its columns permuted, c_0 is kept, and the sphere vertices map onto each
    other exactly; the others have none."""
    model = _model(SCENARIOS / f"{name}.json")
    found = _found(model)
    if name in UNMIRRORED:
        assert found == ()
        return
    assert len(found) == 1
    sym = found[0]
    assert sym.fingers.tolist() == [1, 0]
    d = wrench_row_scale(model)
    P = block_simplex.Columns(model, d, stability_block(model, d)).P
    assert sorted(sym.columns.tolist()) == list(range(P.shape[1]))
    assert sorted(sym.vertices.tolist()) == list(range(len(model.l)))
    Pm = np.empty_like(P)
    Pm[sym.rows] = P * sym.signs[:, None]
    assert np.abs(Pm - P[:, sym.columns]).max() <= 1e-12 * np.abs(P).max()
    c0 = np.concatenate([d * (model.R_half @ model.Q_known), model.f_max])
    assert np.abs(sym.map_rows(c0[None, :])[0] - c0).max() <= 1e-12 * max(1.0, np.abs(c0).max())
    lz = np.zeros((len(model.l), len(P)))
    lz[:, :6] = model.l * d
    np.testing.assert_array_equal(sym.map_rows(lz), lz[sym.vertices])
    assert np.array_equal(sym.mask(np.array([True, False])), [False, True])


def _solve_both(model: solver.GraspModel) -> list[tuple[LPResult, LPResult, np.ndarray]]:
    """Each mask of each level solved together with its level (mirrors mapped) and alone (solved)."""
    out = []
    for k in range(1, model.n):
        level = [np.array([i in c for i in range(model.n)]) for c in _combinations(model.n, k)]
        together = cp.CuttingPlane(model, STRICT).solve_many(level)
        for force, a in zip(level, together):
            out.append((a, cp.CuttingPlane(model, STRICT).solve(force), force))
            if a.ok:
                check_stability(model, force, a.x, layout_of(model), STRICT)  # every block, balance, cones
    return out


def _combinations(n: int, k: int) -> list[tuple[int, ...]]:
    return list(itertools.combinations(range(n), k))


def _same(a: LPResult, b: LPResult, model: solver.GraspModel, force: np.ndarray) -> None:
    """Where ``a`` (the level's answer) is OPTIMAL, its z is the direct solve ``b``'s (or, where cutting
    planes alone hand this one on, the full problem (5)'s in HiGHS), and its commands are the same or
    give the same z (several may be optimal).  A non-OPTIMAL ``a`` is handed on (constraint generation
    decides it in the search): a level's joint loop groups its products differently, and on
    near-degenerate cases that can take the method past its round limit where alone it is not."""
    if not a.ok:
        return
    rel = 1e-9
    if not b.ok:  # the direct solve hands this one on: the full LP
        lp, _ = build_stability_lp(model, force)
        b, rel = highs.solve(lp, STRICT), 1e-7  # HiGHS keeps its rows to 1e-7
        assert b.ok
    assert math.isclose(a.objective, b.objective, rel_tol=rel, abs_tol=1e-9 if rel > 1e-9 else 1e-12)
    n = model.n
    if not np.allclose(a.x[1 : 1 + n], b.x[1 : 1 + n], rtol=1e-7, atol=1e-9):
        lp, _ = build_stability_lp(model, force, np.where(force, a.x[1 : 1 + n], np.nan))
        fixed = highs.solve(lp, STRICT)
        assert fixed.ok and math.isclose(fixed.objective, b.objective, rel_tol=1e-7, abs_tol=1e-9)


@pytest.mark.parametrize("name", MIRRORED)
def test_mirrored_answers_equal_direct_ones(name: str) -> None:
    """On a level of the search the mirrored mask takes the other's answer, mapped: the z and commands a
    direct solve gives it, and a solution of problem (5) that passes the strict checks."""
    model = _model(SCENARIOS / f"{name}.json")
    pairs = _solve_both(model)
    assert any("mirror image" in a.detail for a, _, _ in pairs)
    for a, b, force in pairs:
        _same(a, b, model, force)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mirrored_scenarios())
def test_mirrored_scenarios(data: dict[str, Any]) -> None:
    """Generated mirror-image grasps: the symmetry is found, and every mirrored mask's answer is the one a
    direct solve gives it."""
    model = _model(data)
    found = _found(model)
    assert found, "a mirror-image grasp without its symmetry"
    for a, b, force in _solve_both(model):
        _same(a, b, model, force)


def test_a_finger_moved_breaks_the_symmetry() -> None:
    """A finger 1e-6 off its mirror position: no symmetry (its cones and moments differ), and the plan is
    the one without symmetries."""
    data = solver.load_scenario(SCENARIOS / "ex2-pinch.json").to_dict()
    data["fingers"][1]["point"] = [1e-6, -0.5, 0.5]
    model = _model(data)
    assert _found(model) == ()
    for a, b, force in _solve_both(model):
        assert "mirror image" not in a.detail
        _same(a, b, model, force)


def test_a_wrong_symmetry_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    """Given a map that is no symmetry (the vertices left in place), the mapped answer fails its check and
    the mask is solved instead: the same answers as without symmetries."""
    model = _model(SCENARIOS / "ex2-pinch.json")
    real = symmetry.verify

    def wrong(*args: Any) -> symmetry.Symmetry | None:
        sym = real(*args)
        assert sym is not None
        return symmetry.Symmetry(sym.fingers, sym.rows, sym.signs, sym.columns, np.arange(len(sym.vertices)))

    monkeypatch.setattr(symmetry, "verify", wrong)
    for a, b, force in _solve_both(model):
        assert "mirror image" not in a.detail
        _same(a, b, model, force)


def test_plans_with_and_without_symmetries(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every paper scenario plans the same with symmetries as without: the modes, the z of every
    combination and the commands."""
    for path in sorted(SCENARIOS.glob("ex*.json")):
        sc = solver.load_scenario(path)
        with_ = solver.plan(sc, tol=STRICT, exhaustive=True)
        with monkeypatch.context() as mp:
            mp.setattr(symmetry, "candidates", lambda model, tol=None: ())
            without = solver.plan(sc, tol=STRICT, exhaustive=True)
        assert with_.best.modes == without.best.modes
        for a, b in zip(with_.combinations, without.combinations):
            assert (a.stability is None) == (b.stability is None)
            if a.stability is not None and b.stability is not None:
                assert math.isclose(a.stability, b.stability, rel_tol=1e-9, abs_tol=1e-12)
                np.testing.assert_allclose([f or 0.0 for f in a.f_com], [f or 0.0 for f in b.f_com], atol=1e-7)


def test_a_mirrored_answer_leaves_warm_bases() -> None:
    """With a ``WarmStart`` the mirrored mask leaves its blocks' bases (the other's, mapped) for the next
    search: solved alone from them, it has the same z in fewer pivots than cold."""
    model = _model(SCENARIOS / "ex2-pinch.json")
    masks = [np.array([True, False]), np.array([False, True])]
    warm = solver.WarmStart().fast
    together = cp.CuttingPlane(model, STRICT, warm).solve_many(masks)
    assert "mirror image" in together[1].detail
    again = cp.CuttingPlane(model, STRICT, warm).solve(masks[1])
    cold = cp.CuttingPlane(model, STRICT).solve(masks[1])
    assert again.ok and math.isclose(again.objective, cold.objective, rel_tol=1e-9)
    assert again.iterations < cold.iterations


def _array_candidates(model: solver.GraspModel) -> tuple[symmetry.Candidate, ...]:
    """``symmetry.candidates`` with every contact-point test on arrays (none in plain floats)."""
    few = symmetry.FEW_POINT_GAPS
    symmetry.FEW_POINT_GAPS = 0
    try:
        return symmetry.candidates(model)
    finally:
        symmetry.FEW_POINT_GAPS = few


@pytest.mark.parametrize("name", MIRRORED + UNMIRRORED)
def test_point_candidates_are_the_array_tests(name: str) -> None:
    """The contact points' test in plain floats (a few maps) gives the candidates of the test on arrays."""
    model = _model(SCENARIOS / f"{name}.json")
    assert symmetry.candidates(model) == _array_candidates(model)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mirrored_scenarios())
def test_point_candidates_of_mirrored_grasps(data: dict[str, Any]) -> None:
    """Generated mirror-image grasps, and a finger moved off its image by a little or by a lot: the same
    candidates both ways."""
    model = _model(data)
    found = symmetry.candidates(model)
    assert found and found == _array_candidates(model)
    side = next(f for f in data["fingers"] if f["point"][1] != 0.0)  # on a +-y face: x is along the face
    for step in (1e-13, 1e-3):
        side["point"][0] += step
        moved = _model(data)
        assert symmetry.candidates(moved) == _array_candidates(moved)
