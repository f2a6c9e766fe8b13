"""Placements along a sweep (``solver.studies.along``, ``place(..., along=...)``) and the schedule with lifted
fingers (``schedule(..., present=...)``): the extensions the manipulation planner needs, and that they leave
the studies as they were without them."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import solver
from solver.studies import schedule as sch
from solver.studies.along import Along, least_along, solve_along, spread_order
from solver.studies.placement import place
from solver.studies.stability_map import point_result
from tests.helpers import asset


def tilted(angle: float) -> solver.Scenario:
    d = asset("ex2-pinch")
    d["pose"]["rotation"]["angle_deg"] = angle
    return solver.load_scenario(d)


SAMPLES = [tilted(a) for a in (10.0, 30.0, 50.0, 70.0)]
#: Two placements of both fingers: the paper's pinch, and one higher up the side faces.
POINTS = np.array([[[0, 0.5, 0.5], [0, -0.5, 0.5]], [[0.1, 0.5, 0.9], [0.1, -0.5, 0.9]]], dtype=float)
NORMALS = np.array([[[0, -1, 0], [0, 1, 0]]] * 2, dtype=float)


def plain_z(scenario: solver.Scenario, points: np.ndarray) -> float:
    """The best z of ``solver.plan`` with the fingers at ``points`` (-1 when nothing is stable)."""
    d = scenario.to_dict()
    for i, p in enumerate(points):
        d["fingers"][i] = {**d["fingers"][i], "point": p.tolist()}
    z = solver.plan(solver.load_scenario(d)).best.stability
    return -1.0 if z is None else z


def test_the_least_z_along_is_the_least_of_the_samples_plans() -> None:
    got = solve_along(SAMPLES, [0, 1], POINTS, NORMALS)
    for r, pts in zip(got, POINTS):
        zs = [plain_z(s, pts) for s in SAMPLES]
        assert all(z > 0 for z in zs)
        assert r.stability == pytest.approx(min(zs), rel=1e-12)
        assert r.worst == int(np.argmin(zs)) and r.solves == len(SAMPLES)


def test_a_floor_stops_at_the_first_sample_below_it() -> None:
    zs = [plain_z(s, POINTS[0]) for s in SAMPLES]
    floor = sorted(zs)[1]
    (r,) = solve_along(SAMPLES, [0, 1], POINTS[:1], NORMALS[:1], Along(order=(0, 1, 2, 3), floor=floor))
    first_below = next(k for k, z in enumerate(zs) if z < floor)
    assert r.solves == first_below + 1
    assert r.stability == pytest.approx(zs[first_below], rel=1e-12)


def test_a_sample_without_a_stable_mode_makes_the_placement_unstable() -> None:
    upright = tilted(0.0)  # the pinch cannot lift the box off its face
    (r,) = solve_along([upright, *SAMPLES], [0, 1], POINTS[:1], NORMALS[:1])
    assert r.stability is None and r.worst == 0


def test_least_along_solves_in_the_order_given() -> None:
    read = [(s, solver.build_model(s)) for s in SAMPLES]
    placements = [(i, POINTS[1][i], NORMALS[1][i]) for i in (0, 1)]
    a = least_along(read, placements, [3, 2, 1, 0], None)
    b = least_along(read, placements, [0, 1, 2, 3], None)
    assert a.stability == b.stability and a.worst == b.worst
    assert a.worst is not None
    one = point_result(read[a.worst][0], read[a.worst][1], placements)
    assert one.stability == a.stability


@pytest.mark.parametrize("count", [1, 2, 3, 7, 16])
def test_spread_order_is_a_permutation_ends_first(count: int) -> None:
    order = spread_order(count)
    assert sorted(order) == list(range(count)) and order[0] == 0
    assert spread_order(count, first=count - 1)[0] == count - 1
    assert sorted(spread_order(count, first=count // 2)) == list(range(count))


def test_place_along_one_sample_is_the_plain_placement_search() -> None:
    sc = solver.load_scenario(asset("ex1-pinch"))
    plain = place(sc, [0], budget=40, allow_faces=[0, 1, 3, 4], seed=3)
    along = place(sc, [0], budget=40, allow_faces=[0, 1, 3, 4], seed=3, along=[sc])
    assert [p.points for p in plain.placements] == [p.points for p in along.placements]
    assert [p.result.stability for p in plain.placements] == [p.result.stability for p in along.placements]
    assert plain.plans == plain.solves and along.plans == along.solves


def test_place_along_ranks_by_the_least_z_and_solves_seeds_first() -> None:
    seed = (POINTS[1], [4, 1])
    res = place(SAMPLES[0], [0, 1], budget=30, allow_faces=[0, 1, 3, 4], along=SAMPLES, seeds=[seed])
    best = res.placements[0]
    zs = [plain_z(s, np.array(best.points)) for s in SAMPLES]
    assert best.result.stability == pytest.approx(min(zs), rel=1e-12)
    assert best.z >= min(plain_z(s, POINTS[1]) for s in SAMPLES) - 1e-12
    assert res.solves <= 30 and res.plans >= res.solves


def test_schedule_without_presence_is_unchanged_and_lifted_fingers_do_not_switch() -> None:
    F, P = True, False
    stages = [[((F, P), 2.0)], [((P, P), 1.0)], [((F, P), 2.0), ((P, P), 1.0)]]
    plain = sch.schedule(stages)
    assert plain == sch.schedule(stages, None)
    assert plain.switches == 1 and plain.chosen == (0, 0, 1)  # F P -> P P -> P P
    # finger 0 lifted at the middle sample: F P -> (lifted, P) -> F P switches nothing
    lifted = sch.schedule(stages, [(True, True), (False, True), (True, True)])
    assert lifted.switches == 0 and lifted.chosen == (0, 0, 0)
    masks = [(F, P), (P, P), (P, F)]
    assert sch.count_switches(masks, [(True, True), (False, True), (True, True)]) == 1
    assert sch.count_switches(masks) == 2 == sch.count_switches(masks, None)


def test_the_original_sample_list_is_not_changed() -> None:
    before = copy.deepcopy([s.to_dict() for s in SAMPLES])
    solve_along(SAMPLES, [0, 1], POINTS, NORMALS)
    assert [s.to_dict() for s in SAMPLES] == before
