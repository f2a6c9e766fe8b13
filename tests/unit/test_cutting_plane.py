"""Problem (5) by cutting planes: the same z as the full LP, valid certificates and cuts, an exact master,
and the hand-over to constraint generation where the method cannot settle a combination."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, example, given, settings

import solver
from benchmarks.cases import generated
from solver.backends import highs
from solver.errors import SolverError
from solver.exact import block_simplex, cutting_run, master, shared_block
from solver.exact import cutting_plane as cp
from solver.exact.blocks import block_generators, block_rhs
from solver.formulation.checks import check_stability
from solver.formulation.lp import LPStatus
from solver.formulation.stability import build_stability_lp, layout_of, stability_block, wrench_row_scale
from tests.helpers import SCENARIOS, STRICT
from tests.strategies import scenarios

PAPER = sorted(SCENARIOS.glob("ex*.json"))
GENERATED: dict[str, Any] = {
    "format": "graspless-scenario/1",
    "object": {"shape": {"box": [2, 2, 1]}, "mass": 1.0},
    "environment": {"floor": {"mu": 0.2}},
    "motion": {"linear": [-1, 0, 0]},
    "finger_defaults": {"mu": 0.5, "f_max": 10.0},
    "fingers": [{"point": p} for p in ([1, 0.5, 0], [0, 1, 0], [0, -1, 0], [1, -0.5, 0])],
}


def _start(
    model: solver.GraspModel, force: np.ndarray, f: np.ndarray, columns: block_simplex.Columns | None = None
) -> block_simplex.BlockBases:
    """Every block of mask ``force`` at its start basis (the NNLS support at z = 0, commands ``f``);
    with ``columns``, B is known as taken from them (as ``CuttingPlane`` builds it)."""
    d = wrench_row_scale(model)
    B = block_generators(model, force, d, stability_block(model, d))
    basis = block_simplex.initial_basis(B, block_rhs(model, force, 0.0, f, d, np.zeros(1, dtype=np.int64))[0], STRICT)
    assert basis is not None
    within = None if columns is None else columns.of(force)
    if within is not None:
        np.testing.assert_array_equal(columns.P[:, within[1]], B)  # type: ignore[union-attr]
    return block_simplex.BlockBases(B, basis, len(model.l), STRICT, within=within)


def _full(model: solver.GraspModel, force: np.ndarray) -> tuple[LPStatus, float]:
    lp, _ = build_stability_lp(model, force)
    res = highs.solve(lp, STRICT)
    return res.status, res.objective


def _compare(model: solver.GraspModel) -> int:
    """Every mask: an OPTIMAL cutting-plane answer is the full LP's z, with a feasible x; returns how many."""
    settled = 0
    planes = cp.CuttingPlane(model, STRICT)
    for mask in itertools.product([False, True], repeat=model.n):
        force = np.array(mask)
        res = planes.solve(force)
        status, z = _full(model, force)
        if res.ok:
            settled += 1
            assert status is LPStatus.OPTIMAL
            # a cut is valid to tol.cut max|B|, which can move a z near zero by some tens of tol.cut (the
            # example below: 9.84e-8 against HiGHS's 1.19e-7, a near-degenerate sliding direction)
            assert math.isclose(res.objective, z, rel_tol=1e-7, abs_tol=100 * STRICT.cut)
            check_stability(model, force, res.x, layout_of(model), STRICT)  # every block, wrench balance, cones
        elif res.detail in (cp.PROVED_INFEASIBLE, shared_block.NO_EQUILIBRIUM):  # settled infeasible, with margin
            settled += 1
            assert status is LPStatus.INFEASIBLE
        else:
            assert res.status is not LPStatus.OPTIMAL  # handed on, never a wrong answer
    return settled


def test_cuts_exclude_reads_the_box_with_margin() -> None:
    no_f = np.zeros((1, 0))
    assert master.cuts_exclude(np.array([1.0]), no_f, np.array([-1.0]), np.zeros(0), 1e-6)  # z <= -1
    assert not master.cuts_exclude(np.array([1.0]), no_f, np.array([0.0]), np.zeros(0), 1e-6)  # z = 0 holds
    assert not master.cuts_exclude(np.array([1.0]), no_f, np.array([-1e-7]), np.zeros(0), 1e-6)  # within margin
    hi = np.array([10.0])
    # f >= 6 and f <= 5 (with z >= 0): empty; f >= 4 and f <= 5: room
    assert master.cuts_exclude(np.array([1.0, 0.0]), np.array([[-1.0], [1.0]]), np.array([-6.0, 5.0]), hi, 1e-6)
    assert not master.cuts_exclude(np.array([1.0, 0.0]), np.array([[-1.0], [1.0]]), np.array([-4.0, 5.0]), hi, 1e-6)
    assert master.cuts_exclude(np.array([0.5]), np.array([[-1.0]]), np.array([-11.0]), hi, 1e-6)  # f >= 11 > f_max
    assert not master.cuts_exclude(np.array([0.5]), np.array([[-1.0]]), np.array([-10.0 - 1e-7]), hi, 1e-6)
    assert not master.cuts_exclude(np.array([1.0]), np.array([[1.0, 1.0]]), np.array([-1.0]), np.ones(2), 1e-6)  # k = 2


def test_infeasible_by_cuts_is_infeasible_for_the_full_lp_over_a_map() -> None:
    """Map points of the Example 1 pinch: most cannot hold; each mask the cuts call infeasible is
    infeasible for HiGHS on all 76 blocks, and the plans equal the reference method's."""
    from solver.studies.stability_map import moved
    from solver.studies.surface_points import surface_points

    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    sp = surface_points(sc.body, 40, None, 3)
    proved = {cp.PROVED_INFEASIBLE: 0, shared_block.NO_EQUILIBRIUM: 0}
    for point, normal in zip(sp.points, sp.normal):
        model = solver.build_model(moved(sc, [(0, point, -normal)]))
        planes = cp.CuttingPlane(model, STRICT)
        without = cp.CuttingPlane(model, STRICT)
        without._no_equilibrium = False  # the cuts alone, as before the equilibrium check
        for mask in itertools.product([False, True], repeat=model.n):
            force = np.array(mask)
            for res in (planes.solve(force), without.solve(force)):
                if res.detail in proved:
                    proved[res.detail] += 1
                    assert _full(model, force)[0] is LPStatus.INFEASIBLE
    assert min(proved.values()) >= 10, proved  # both ways are exercised


def test_the_equilibrium_check_refutes_only_what_cannot_hold() -> None:
    """On the paper's scenarios (each has a stable mode) the check never fires; pushed off the object
    (a finger's normal reversed: it pulls), nothing holds and it does."""
    for path in PAPER:
        model = solver.build_model(solver.load_scenario(path))
        plane = cp.CuttingPlane(model, STRICT)
        assert not shared_block.no_equilibrium(plane._columns.P, plane.c_position, STRICT)
    lifted = solver.load_scenario(
        {
            "format": "graspless-scenario/1",
            "object": {"shape": {"box": [1, 1, 1]}, "mass": 1.0},
            "environment": {"floor": {"mu": 0.5}},
            "motion": {"linear": [0, 0, 1]},
            "finger_defaults": {"mu": 0.5, "f_max": 10.0},
            "fingers": [{"point": [0.5, 0.0, 0.0]}],
        }
    )  # lifted off the floor with one finger on a side: nothing carries the weight
    model = solver.build_model(lifted)
    plane = cp.CuttingPlane(model, STRICT)
    assert shared_block.no_equilibrium(plane._columns.P, plane.c_position, STRICT)
    for mask in ([False], [True]):
        assert _full(model, np.array(mask))[0] is LPStatus.INFEASIBLE
        assert plane.solve(np.array(mask)).detail == shared_block.NO_EQUILIBRIUM


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_cutting_planes_equal_the_full_lp_paper(path: Any) -> None:
    model = solver.build_model(solver.load_scenario(path))
    assert _compare(model) >= 3  # at most one mask per paper scenario is handed on


def test_cutting_planes_equal_the_full_lp_four_fingers() -> None:
    model = solver.build_model(solver.load_scenario(GENERATED))
    assert _compare(model) == 16


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(n_min=1, n_max=3))
@example(
    {
        "format": "graspless-scenario/1",
        "object": {"shape": {"box": [1.0, 1.0, 1.0]}, "mass": 0.5},
        "environment": {"floor": {"mu": 0.25}},
        "motion": {"linear": [0.9999999999999929, 1.192092896e-07, 0.0]},
        "gravity": 9.8,
        "fingers": [
            {"point": [-0.5, 0.0, 0.0], "mu": 1.0, "f_max": 1.0},
            {"point": [-0.5, -0.25, 0.0], "mu": 1.0, "f_max": 1.0},
        ],
        "model": {"cone_edges": 4},
    }
)  # z ~ 1e-7: found by hypothesis, before and after the probe's early end
def test_cutting_planes_equal_the_full_lp(data: dict[str, Any]) -> None:
    model = solver.build_model(solver.load_scenario(data))
    _compare(model)


SMALL_Z: dict[str, Any] = {  # found by hypothesis: both fingers force-controlled, z = 2.5e-5
    "format": "graspless-scenario/1",
    "object": {"shape": {"box": [1.3125, 1.25, 2.5]}, "mass": 1.0},
    "environment": {"floor": {"mu": 0.25}},
    "motion": {"linear": [0.9999999981373549, 6.103515621210439e-05, 0.0]},
    "gravity": 9.8,
    "fingers": [
        {"point": [-0.65625, 0.0, 0.0], "mu": 1.0, "f_max": 2.0},
        {"point": [-0.65625, -0.3125, 0.0], "mu": 1.0, "f_max": 1.0},
    ],
    "model": {"cone_edges": 8},
}


def _no_dual_simplex(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every dual simplex master gives no answer: ``SeveralCommands`` goes on in HiGHS."""
    monkeypatch.setattr(
        master.DualSimplex,
        "solve",
        lambda self, *a, **k: master.MasterResult(
            LPStatus.ITERATION_LIMIT, float("nan"), np.zeros(self.k), 0, "patched"
        ),
    )


@pytest.mark.parametrize("way", ["dual-simplex", "highs"])
def test_small_z_with_an_exact_master(way: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two free commands and z = 2.5e-5.  With a HiGHS master at its default tolerance (1e-7) a new
    cut stayed broken by 8e-8 at HiGHS's point, and z put onto the cuts there came out 0.3 % low while
    every block held.  Either master now gives an exact vertex (the dual simplex's, checked; HiGHS's at
    ``tol.master``, solved for): the full LP's z."""
    if way == "highs":
        _no_dual_simplex(monkeypatch)
    model = solver.build_model(solver.load_scenario(SMALL_Z))
    force = np.array([True, True])
    res = cp.CuttingPlane(model, STRICT).solve(force)
    status, z = _full(model, force)
    assert res.ok and status is LPStatus.OPTIMAL
    assert math.isclose(res.objective, z, rel_tol=1e-9)
    check_stability(model, force, res.x, layout_of(model), STRICT)


def test_no_exact_master_vertex_no_claim(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where neither master gives an exact vertex (the dual simplex no answer, HiGHS's vertex not solved
    for), the combination is not called optimal: the search hands it to constraint generation, which
    gives the full LP's z."""
    model = solver.build_model(solver.load_scenario(SMALL_Z))
    force = np.array([True, True])
    _no_dual_simplex(monkeypatch)
    monkeypatch.setattr(master, "master_vertex", lambda *args: None)
    res = cp.CuttingPlane(model, STRICT).solve(force)
    assert res.status is LPStatus.ERROR and "exactly" in res.detail
    plan = solver.plan(solver.load_scenario(SMALL_Z), tol=STRICT, exhaustive=True)
    both = next(c for c in plan.combinations if c.n_force == 2)
    assert plan.stats.lp5_by_generation >= 1
    _, z = _full(model, force)
    assert both.stability is not None and math.isclose(both.stability, z, rel_tol=1e-9)


def test_fixed_commands() -> None:
    """With f_com given, z is the full LP's with those commands."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    force = np.array([True, False])
    for f in (2.0, 6.0, 10.0):
        f_com = np.array([f, np.nan])
        res = cp.CuttingPlane(model, STRICT).solve(force, f_com)
        lp, _ = build_stability_lp(model, force, f_com)
        ref = highs.solve(lp, STRICT)
        assert res.ok and ref.ok
        assert math.isclose(res.objective, ref.objective, rel_tol=1e-7)
        assert res.x[1] == f


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_prepared_is_the_all_position_block(path: Any) -> None:
    """``prepared``: the all-position block and its z = 0 right-hand side of ``block_generators``,
    ``stability_block`` and ``block_rhs``, read-only (shared by every cutting plane of the model)."""
    model = solver.build_model(solver.load_scenario(path))
    prep = shared_block.prepared(model)
    d = wrench_row_scale(model)
    position = np.zeros(model.n, dtype=bool)
    np.testing.assert_array_equal(prep.d, d)
    np.testing.assert_array_equal(prep.block, stability_block(model, d))
    np.testing.assert_array_equal(prep.P, block_generators(model, position, d, stability_block(model, d)))
    rhs = block_rhs(model, position, 0.0, np.zeros(model.n), d, np.zeros(1, dtype=np.int64))[0]
    np.testing.assert_array_equal(prep.c_position, rhs)
    assert not (prep.P.flags.writeable or prep.c_position.flags.writeable)


def test_wrench_row_scale_reads_each_models_own_vertices() -> None:
    """The sphere's per-axis maximum is kept per vertex array: a model with other vertices (the analysis
    puts its own in) gets its own scale, and the model's again its own."""
    from dataclasses import replace

    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))

    def by_hand(m: solver.GraspModel) -> np.ndarray:
        big = np.maximum(np.abs(m.R_half_G).max(axis=1), np.abs(m.l).max(axis=0))
        return 1.0 / np.where(big > 0.0, big, 1.0)

    wide = replace(model, l=model.l * 1e3)
    for m in (model, wide, model, wide):
        np.testing.assert_array_equal(wrench_row_scale(m), by_hand(m))
    assert not np.array_equal(wrench_row_scale(model), wrench_row_scale(wide))


def test_a_probe_ends_once_enough_blocks_have_answered() -> None:
    """A far probe with ``enough`` (k, share): the pivots stop after the first round past k with at most
    that share of the blocks open; the blocks that answered are those of the full probe up to then, the
    rest are open (no certificate, no cut), and the pivots made are fewer.  A share of 0 changes nothing."""
    sc = solver.load_scenario(SCENARIOS / "ex2-pinch.json")
    model = solver.build_model(sc)
    force = np.array([True, False])
    f = np.where(force, 8.0, 0.0)
    d = wrench_row_scale(model)
    b = block_rhs(model, force, 500.0, f, d, np.arange(len(model.l)))
    scale = np.maximum(1.0, np.abs(b).max(axis=1))
    runs = {}
    for enough in (None, (0, 0.0), (1, 0.95), (2, 0.95)):
        bases = _start(model, force, f)
        ok, _K, rays = bases.check(b, scale, cutting_run.probe_pivots(bases.rows), keep=False, enough=enough)
        runs[enough] = (ok | (np.abs(rays).max(axis=1) > 0), bases.pivots, rays)
    answered, pivots, rays = runs[None]
    assert runs[(0, 0.0)][1] == pivots and np.array_equal(runs[(0, 0.0)][2], rays)
    for k in (1, 2):
        early, made, early_rays = runs[(k, 0.95)]
        assert made < pivots and early.sum() < answered.sum()
        assert (~early).sum() <= 0.95 * len(early)  # ended with at most that share open
        assert not (early & ~answered).any()  # what answered early answers in the full probe too
        np.testing.assert_array_equal(early_rays[early], rays[early])


def test_handed_on_to_constraint_generation(monkeypatch: pytest.MonkeyPatch) -> None:
    """When cutting planes cannot settle a combination (here: no round allowed), the search's answers
    are those of constraint generation, the same as before."""
    sc = solver.load_scenario(SCENARIOS / "ex3-pinch-x.json")
    before = solver.plan(sc, tol=STRICT)
    monkeypatch.setattr(cp, "ROUNDS", 0)
    res = cp.CuttingPlane(solver.build_model(sc), STRICT).solve(np.array([True, False]))
    assert res.status is LPStatus.ITERATION_LIMIT
    after = solver.plan(sc, tol=STRICT)
    assert before.stats.lp5_by_generation == 0
    assert after.stats.lp5_by_generation == after.stats.lp5_solved > 0
    assert after.to_dict()["solver"]["lp5_by_constraint_generation"] == after.stats.lp5_by_generation
    assert after.best.modes == before.best.modes
    for a, b in zip(after.combinations, before.combinations):
        assert (a.stability is None) == (b.stability is None)
        if a.stability is not None and b.stability is not None:
            assert math.isclose(a.stability, b.stability, rel_tol=1e-9)


def test_infeasible_is_handed_on() -> None:
    """Without equilibrium the master has no z >= 0: never reported OPTIMAL; the search's verdict (no stable
    mode) then comes from constraint generation."""
    sc = solver.load_scenario({**GENERATED, "fingers": GENERATED["fingers"][:2]})
    model = solver.build_model(sc)
    for mask in itertools.product([False, True], repeat=2):
        force = np.array(mask)
        assert not cp.CuttingPlane(model, STRICT).solve(force).ok
        assert _full(model, force)[0] is LPStatus.INFEASIBLE
    plan = solver.plan(sc, tol=STRICT)
    assert not plan.stable
    assert all(c.stability is None for c in plan.combinations)


def _levels(n: int) -> list[list[np.ndarray]]:
    return [[np.array([i in c for i in range(n)]) for c in itertools.combinations(range(n), k)] for k in range(n + 1)]


@pytest.mark.parametrize(
    "data",
    [SCENARIOS / "ex2-pinch.json", SCENARIOS / "ex3-pinch-y.json", GENERATED],
    ids=["ex2-pinch", "ex3-pinch-y", "four-fingers"],
)
def test_masks_solved_together_as_alone(data: Any) -> None:
    """``solve_many`` on each level of the search gives every mask the answer ``solve`` gives it alone:
    the same status, z and commands up to rounding (the loops of pivots are shared, nothing else; the
    products are grouped differently), and a solution that passes the strict checks."""
    model = solver.build_model(solver.load_scenario(data))
    for level in _levels(model.n):
        together = cp.CuttingPlane(model, STRICT).solve_many(level)
        alone = [cp.CuttingPlane(model, STRICT).solve(force) for force in level]
        assert len(together) == len(level)
        for force, a, b in zip(level, together, alone):
            assert a.status is b.status
            if a.ok:
                assert math.isclose(a.objective, b.objective, rel_tol=1e-12)
                n = model.n
                np.testing.assert_allclose(a.x[: 1 + n], b.x[: 1 + n], rtol=1e-12, atol=1e-12)
                check_stability(model, force, a.x, layout_of(model), STRICT)  # a block's k may differ (degenerate)


@pytest.mark.parametrize("enough", [None, (1, 0.7), (2, 0.5)], ids=["all-pivots", "early-1", "early-2"])
@pytest.mark.parametrize("shared", [True, False], ids=["shared-columns", "side-by-side"])
def test_check_together_equals_each_check(shared: bool, enough: tuple[int, float] | None) -> None:
    """Three masks' blocks (two levels: B of two widths) checked in one loop: the same certificates,
    cuts, bases and pivot counts as each mask's check alone (so the joint loop cannot mix up whose B a
    block has, nor let a block pivot on a column its B lacks), and every block's stored inverse inverts
    its basis.  Both ways of a joint loop: on the model's shared columns, and on the B side by side.
    With a probe's early end (``enough``) each group ends by its own blocks, as alone."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex2-pinch.json"))
    d = wrench_row_scale(model)
    N = len(model.l)
    columns = block_simplex.Columns(model, d, stability_block(model, d)) if shared else None
    groups, inputs = [], []
    for force in (np.array([True, False]), np.array([False, True]), np.array([False, False])):
        f = np.where(force, 8.0, 0.0)
        groups.append(_start(model, force, f, columns))
        inputs.append([block_rhs(model, force, z, f, d, np.arange(N)) for z in (2.0, 2.6, 50.0)])
    assert not np.array_equal(groups[0].B, groups[1].B) and groups[2].width > groups[0].width
    twins = [block_simplex.BlockBases(g.B, g.basis[0], N, STRICT) for g in groups]
    for step in range(3):
        bs = [inp[step] for inp in inputs]
        scales = [np.maximum(1.0, np.abs(b).max(axis=1)) for b in bs]
        joint = block_simplex.check_together(groups, bs, scales, block_simplex.PIVOTS, keep=step != 2, enough=enough)
        for g, twin, b, sc, out in zip(groups, twins, bs, scales, joint):
            ok, K, rays = twin.check(b, sc, block_simplex.PIVOTS, keep=step != 2, enough=enough)
            np.testing.assert_array_equal(out[0], ok)
            np.testing.assert_array_equal(out[3], np.abs(rays).max(axis=1) > 0)
            np.testing.assert_allclose(out[1], K, rtol=0, atol=1e-12)
            np.testing.assert_allclose(out[2], rays, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(g.basis, twin.basis)
            assert g.pivots == twin.pivots
            A = g.B[:, g.basis].transpose(1, 0, 2)  # every block keeps the inverse of its basis
            assert np.abs(g.inverse @ A - np.eye(A.shape[1])).max() < 1e-8


def test_stored_bases_start_every_block_or_none() -> None:
    """A warm start: the stored bases of a drag's last optimum start every block (inverses that invert
    them) only when all are regular; a singular one sends the mask to the start basis, warm elsewhere."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    force = np.array([True, False])
    warm = solver.WarmStart().fast
    first = cp.CuttingPlane(model, STRICT, warm).solve(force)
    assert first.ok
    d = wrench_row_scale(model)
    stored = warm.block_bases.get(((model.n, model.m_k, model.s, len(model.l)), (True, False)))
    assert isinstance(stored, np.ndarray)
    B = block_generators(model, force, d, stability_block(model, d))
    bases = block_simplex.BlockBases.stored(B, stored, STRICT)
    assert bases is not None and bases.regular
    np.testing.assert_array_equal(bases.basis, stored)
    A = B[:, stored].transpose(1, 0, 2)
    assert np.abs(bases.inverse @ A - np.eye(A.shape[1])).max() < 1e-9
    again = cp.CuttingPlane(model, STRICT, warm).solve(force)
    assert again.ok and math.isclose(again.objective, first.objective, rel_tol=1e-12)
    assert again.iterations < first.iterations  # started at the optimum's bases
    bad = stored.copy()
    bad[0, 1] = bad[0, 0]  # a repeated column: singular
    assert block_simplex.BlockBases.stored(B, bad, STRICT) is None
    start = block_simplex.initial_basis(
        B, block_rhs(model, force, 0.0, np.where(force, 5.0, 0.0), d, np.zeros(1, dtype=np.int64))[0], STRICT
    )
    assert start is not None
    mixed = block_simplex.BlockBases(B, start, len(model.l), STRICT, bad)
    np.testing.assert_array_equal(mixed.basis[0], start)
    np.testing.assert_array_equal(mixed.basis[1:], stored[1:])


@pytest.mark.parametrize("n", [4, 6, 8])
def test_generated_searches_settled_by_cutting_planes(n: int) -> None:
    """The benchmark's generated scenarios need no constraint generation.  On 8 fingers the HiGHS master
    (several free commands) once kept returning a point a block refuted by less than HiGHS's tolerance,
    until the round limit: z is now put exactly onto the cuts at the master's command."""
    plan = solver.plan(solver.load_scenario(generated(n)), tol=STRICT)
    assert plan.stats.lp5_solved > 0
    assert plan.stats.lp5_by_generation == 0


def test_check_together_refuses_groups_of_other_rows() -> None:
    """Blocks of models with another number of fingers (B of other rows) cannot share a loop: our own error."""
    groups, bs = [], []
    for data in (SCENARIOS / "ex1-pinch.json", GENERATED):
        model = solver.build_model(solver.load_scenario(data))
        d = wrench_row_scale(model)
        force = np.zeros(model.n, dtype=bool)
        groups.append(_start(model, force, np.zeros(model.n)))
        bs.append(block_rhs(model, force, 1.0, np.zeros(model.n), d, np.arange(len(model.l))))
    with pytest.raises(SolverError, match="differ in rows"):
        block_simplex.check_together(groups, bs, [np.ones(len(b)) for b in bs])


def test_check_of_no_blocks() -> None:
    """A check of no blocks (alone, together, keeping bases or not) answers with empty arrays."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    force = np.array([True, False])
    groups = [_start(model, force, np.zeros(2)) for _ in range(2)]
    for g in groups:  # no blocks at all
        g.basis, g.inverse = g.basis[:0], g.inverse[:0]
    rows, width = groups[0].rows, groups[0].width
    for keep in (True, False):
        ok, K, rays = groups[0].check(np.zeros((0, rows)), np.zeros(0), keep=keep)
        assert ok.shape == (0,) and K.shape == (0, width) and rays.shape == (0, rows)
        for out in block_simplex.check_together(groups, [np.zeros((0, rows))] * 2, [np.zeros(0)] * 2, keep=keep):
            assert [a.shape for a in out] == [(0,), (0, width), (0, rows), (0,)]


def test_initial_basis_is_the_pivoted_qr_completion() -> None:
    """The start basis (LAPACK called directly) is the NNLS support completed by the pivoted QR of the
    other columns projected off its span, as numpy's and scipy's QR give it: a regular basis holding the
    support."""

    rng = np.random.default_rng(11)
    for _ in range(200):
        rows, cols = 8, int(rng.integers(8, 30))
        B = rng.normal(size=(rows, cols))
        picked = rng.choice(cols, size=int(rng.integers(1, 6)), replace=False)
        b = B[:, picked] @ rng.uniform(0.1, 1.0, size=len(picked))  # in the cone of a few columns
        got = block_simplex.initial_basis(B, b, STRICT)
        x, _ = scipy.optimize.nnls(B, b)
        support = np.flatnonzero(x > STRICT.support)
        rest = np.setdiff1d(np.arange(cols), support)
        M = B[:, rest]
        if len(support):
            Q, _ = np.linalg.qr(B[:, support])
            M = M - Q @ (Q.T @ M)
        _, _, piv = scipy.linalg.qr(M, mode="economic", pivoting=True)
        want = np.sort(np.concatenate([support, rest[piv[: rows - len(support)]]]))
        assert got is not None
        np.testing.assert_array_equal(got, want)
        assert set(support) <= set(got.tolist())
        assert np.linalg.matrix_rank(B[:, got]) == rows


STALLS: dict[str, Any] = {  # found by hypothesis: fingers 0 and 2 force-controlled, checked with their level
    "format": "graspless-scenario/1",
    "object": {"shape": {"box": [1.0, 1.0, 1.75]}, "mass": 1.0},
    "environment": {"floor": {"mu": 0.05}},
    "motion": {},
    "gravity": 9.8,
    "fingers": [
        {"point": [0.25, 0.5, 0.4375], "mu": 0.5, "f_max": 3.0},
        {"point": [0.5, 0.0, 0.0], "mu": 1.0, "f_max": 1.0},
        {"point": [0.25, -0.5, 0.4375], "mu": 0.5, "f_max": 3.0},
    ],
    "model": {"cone_edges": 6},
}


def test_a_master_that_does_not_move(monkeypatch: pytest.MonkeyPatch) -> None:
    """Checked with its level (no symmetries), mask (1, 0, 1) reaches its optimum in three rounds, but
    one block then returns, round after round, a cut broken by less than the master's rounding, and the
    master gives the same point again.  After such a master the cut blocks go to NNLS, which certifies
    them: OPTIMAL, the full LP's z, a solution that passes the strict checks (it used to end at the
    round limit)."""
    from solver.exact import symmetry

    monkeypatch.setattr(symmetry, "candidates", lambda model, tol=None: ())
    model = solver.build_model(solver.load_scenario(STALLS))
    level = [np.array(mask) for mask in ([True, True, False], [True, False, True], [False, True, True])]
    for force, res in zip(level, cp.CuttingPlane(model, STRICT).solve_many(level)):
        assert res.ok, res.detail
        status, z = _full(model, force)
        assert status is LPStatus.OPTIMAL and math.isclose(res.objective, z, rel_tol=1e-9)
        check_stability(model, force, res.x, layout_of(model), STRICT)


def test_carried_cuts_are_rechecked_and_give_the_cold_optimum() -> None:
    """A warm start carries a mask's cut rays to the next model: each is kept only where valid for the new
    B, and the optimum is the cold one.  Junk rays (random vectors) carried in change nothing either."""
    from solver.exact.warm import WarmStart, dims_of
    from solver.mechanics.model import build_model
    from solver.studies.stability_map import moved
    from solver.studies.surface_points import surface_points

    sc = solver.load_scenario(SCENARIOS / "ex2-pinch.json")
    sp = surface_points(sc.body, 40, seed=4)
    warm = WarmStart()
    skipped = 0
    rng = np.random.default_rng(0)
    for k, (p, n) in enumerate(zip(sp.points, sp.normal)):
        model = build_model(moved(sc, [(0, p, -n)]))
        masks = [np.array(m, dtype=bool) for m in itertools.product([False, True], repeat=model.n)]
        if k % 3 == 2:  # junk in the store for every mask
            dims = dims_of(model.n, model.m_k, model.s, len(model.l))
            for m in masks:
                warm.fast.rays.put((dims, tuple(bool(x) for x in m)), rng.normal(size=(20, 6 + model.n)))
        hits = warm.fast.rays.hits
        hot = cp.CuttingPlane(model, STRICT, warm.fast).solve_many(masks)
        skipped += warm.fast.rays.hits > hits
        for force, res, cold in zip(masks, hot, cp.CuttingPlane(model, STRICT).solve_many(masks)):
            assert res.status is cold.status, force
            if cold.ok:
                assert res.objective == pytest.approx(cold.objective, rel=1e-9, abs=1e-12)
                check_stability(model, force, res.x, layout_of(model), STRICT)
    assert skipped > 10  # the rays were carried
