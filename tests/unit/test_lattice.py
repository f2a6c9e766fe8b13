"""The lattice search of problem (8): the same plans as deciding every combination one by one.

The reference here is the paper's search written out plainly (every
combination's problem (8) by its own LP or certificate, level by level,
pruning supersets of admissible combinations), against ``solver.plan``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import solver
from solver.exact.lattice import add_witness
from solver.methods import method_for
from solver.modes import force_bits, mask_of_bits, search_order, search_rank
from tests.helpers import SCENARIOS, box_with
from tests.strategies import scenarios

PAPER = sorted(SCENARIOS.glob("ex*.json"))
SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def one_by_one(model: solver.GraspModel) -> dict[tuple[bool, ...], tuple[bool, int | None, float | None]]:
    """Mask -> (internal force, pruned parent index, z): the search deciding every problem (8) itself."""
    lps = method_for("fast", model)
    order = list(search_order(model.n))
    admissible: list[tuple[int, tuple[bool, ...]]] = []
    out: dict[tuple[bool, ...], tuple[bool, int | None, float | None]] = {}
    for level in range(model.n + 1):
        todo = []
        for idx, mask in enumerate(order):
            if sum(mask) != level:
                continue
            parent = next((i for i, a in admissible if all(mask[j] for j in range(model.n) if a[j])), None)
            if parent is not None:
                out[mask] = (False, parent, None)
                continue
            if lps.internal_force(np.array(mask)).ok:
                out[mask] = (True, None, None)
            else:
                todo.append((idx, mask))
        for (idx, mask), (_, z, _) in zip(todo, lps.solve_many([np.array(m) for _, m in todo])):
            out[mask] = (False, None, z)
            admissible.append((idx, mask))
    return out


def assert_same_as_one_by_one(p: solver.Plan) -> None:
    ref = one_by_one(p.model)
    assert len(p.combinations) == len(ref)
    for c in p.combinations:
        mask = tuple(bool(f) for f in c.force)
        internal, parent, z = ref[mask]
        assert c.internal_force == internal, mask
        assert c.pruned == parent, mask
        if z is None:
            assert c.stability is None
        else:
            assert c.stability == pytest.approx(z, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_paper_scenarios_as_one_by_one(path) -> None:
    assert_same_as_one_by_one(solver.plan(solver.load_scenario(path)))


@SETTINGS
@given(scenarios(n_min=2, n_max=6))
def test_generated_scenarios_as_one_by_one(data: dict) -> None:
    assert_same_as_one_by_one(solver.plan(solver.load_scenario(data)))


@pytest.mark.parametrize(("n", "seed"), [(8, 0), (10, 1)])
def test_many_fingers_as_one_by_one(n: int, seed: int) -> None:
    p = solver.plan(solver.load_scenario(box_with(n, seed)))
    assert p.stats.lp8_solved < 2**n // 4  # decided from far fewer problems (8) than combinations
    assert_same_as_one_by_one(p)


def test_exhaustive_agrees_with_every_problem_8() -> None:
    p = solver.plan(solver.load_scenario(box_with(7, 3)), exhaustive=True)
    lps = method_for("fast", p.model)
    for c in p.combinations:
        assert c.internal_force == lps.internal_force(c.force).ok
        assert (c.stability is not None) == (not c.internal_force)


def test_a_compact_plan_lists_the_decided_and_summarises_the_rest() -> None:
    sc = solver.load_scenario(box_with(12, 2))
    compact = solver.plan(sc)
    full = solver.plan(sc, all_combinations=True)
    s = compact.summary
    assert s is not None and full.summary is None
    assert len(full.combinations) == s.total == 4096
    assert s.listed == len(compact.combinations) < 4096
    assert s.admissible + s.internal_force == s.total
    assert s.admissible == sum(not c.internal_force for c in full.combinations)
    assert s.pruned == sum(c.pruned is not None for c in full.combinations)
    for c in compact.combinations:  # a listed combination is the full listing's at its index
        ref = full.combinations[c.index]  # type: ignore[index]
        assert ref.modes == c.modes and ref.internal_force == c.internal_force and ref.stability == c.stability
    assert compact.best == full.best
    d = json.loads(compact.to_json())
    assert d["combinations_summary"]["total"] == 4096
    assert all("index" in c for c in d["combinations"])
    for w in s.witnesses:  # every witness is a set of fingers that squeezes: problem (8) feasible
        force = np.array([i not in w for i in range(12)])
        assert method_for("fast", compact.model).internal_force(force).ok


def test_twenty_fingers_are_allowed_and_twenty_one_refused() -> None:
    from solver.io.scenario import MAX_FINGERS

    assert MAX_FINGERS >= 20
    d = box_with(MAX_FINGERS + 1, 0)
    with pytest.raises(solver.ScenarioError, match="MAX_FINGERS"):
        solver.load_scenario(d)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 7).flatmap(lambda n: st.tuples(st.just(n), st.lists(st.integers(1, 2**n - 1), max_size=7))))
def test_incremental_transversals_are_the_minimal_hitting_sets(case: tuple[int, list[int]]) -> None:
    n, family = case
    tr = [0]
    for w in family:
        tr = add_witness(tr, w)
    hitting = [t for t in range(1 << n) if all(t & w for w in family)]
    minimal = sorted(t for t in hitting if not any(u != t and u & ~t == 0 for u in hitting))
    assert sorted(tr) == minimal


@pytest.mark.parametrize("n", range(0, 9))
def test_search_rank_is_the_position_in_search_order(n: int) -> None:
    for i, mask in enumerate(search_order(n)):
        b = force_bits(mask)
        assert search_rank(b, n) == i
        assert mask_of_bits(b, n) == mask
    assert math.comb(n, n // 2) >= 1


def test_a_compact_plan_matches_the_schema() -> None:
    from tests.schemas import validate

    p = solver.plan(solver.load_scenario(box_with(12, 2)), analyse=False)
    validate(json.loads(p.to_json()), "plan")


@pytest.mark.parametrize("n", [1, 2, 5, 8])
def test_the_frontier_order_key_sorts_as_the_search_order(n: int) -> None:
    from solver.exact.lattice import InternalForceLattice
    from solver.modes import force_bits, search_order

    lattice = InternalForceLattice.__new__(InternalForceLattice)
    lattice.n = n
    masks = [force_bits(m) for m in search_order(n)]
    assert sorted(masks, key=lattice.order_key) == masks
