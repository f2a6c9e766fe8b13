"""The search asks its method, through the ``Method`` protocol alone, how to decide problem (8) over the lattice.

``Method.admissibility``: the reference by the paper's walk in search order (``InOrder``), the fast method by
the lattice of ``exact.lattice``.  Both give the same frontier and the same plans.
"""

from __future__ import annotations

import numpy as np
import pytest

import solver
from solver.formulation.admissibility import DecidedBy, InOrder
from solver.formulation.lp import LPResult
from solver.formulation.reference import ReferenceMethod
from solver.formulation.search import search_combinations
from solver.methods import method_for
from solver.modes import search_rank
from tests.helpers import SCENARIOS, STRICT

PAPER = sorted(SCENARIOS.glob("ex*.json"))


class CountingReference(ReferenceMethod):
    """The reference method under another name, counting its problems (8) and its walks."""

    name = "counting"

    def __init__(self, model: solver.GraspModel) -> None:
        super().__init__(model, STRICT)
        self.lp8 = 0
        self.walks = 0

    def internal_force(self, force: np.ndarray) -> LPResult:
        """Count, then decide problem (8) as the reference does."""
        self.lp8 += 1
        return super().internal_force(force)

    def admissibility(self) -> InOrder:
        """Count, then return the reference's walk."""
        self.walks += 1
        return super().admissibility()


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_a_method_of_any_name_is_searched_through_its_protocol(path) -> None:
    """A method the table does not know is searched through its own protocol, not by its name."""
    model = solver.build_model(solver.load_scenario(path), STRICT)
    method = CountingReference(model)
    got = search_combinations(method)
    want = solver.search(model, tol=STRICT, method="reference")
    assert method.walks == 1
    assert method.lp8 == got.stats.lp8_solved == got.stats.lp8_by_lp == want.stats.lp8_solved
    assert [(c.modes, c.internal_force, c.pruned, c.lp8_status) for c in got.combinations] == [
        (c.modes, c.internal_force, c.pruned, c.lp8_status) for c in want.combinations
    ]
    assert [c.stability for c in got.combinations] == [c.stability for c in want.combinations]


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_the_walk_and_the_lattice_find_the_same_frontier(path) -> None:
    """The paper's walk and the fast lattice find the same frontier and decide every combination alike."""
    model = solver.build_model(solver.load_scenario(path), STRICT)
    n = model.n

    def rank(b: int) -> int:
        return search_rank(b, n)

    walk = method_for("reference", model, STRICT).admissibility()
    lattice = method_for("fast", model, STRICT).admissibility()
    in_order = [b for b, _ in walk.frontier(rank)]
    assert in_order == [b for b, _ in lattice.frontier(rank)]
    assert all(d.by is DecidedBy.LP for d in walk.decided.values())
    assert walk.stats.decided == len(walk.decided) >= len(in_order)
    full = (1 << n) - 1
    for b in range(1 << n):  # every combination, decided alike (the walk by its own LP where not yet)
        assert walk.decide(full & ~b).internal == lattice.decide(full & ~b).internal


def test_the_reference_lists_compactly_when_asked() -> None:
    """A compact listing leaves out the pruned combinations; the reference decides every other one itself."""
    model = solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"), STRICT)
    full = solver.search(model, tol=STRICT, method="reference")
    ref = solver.search(model, tol=STRICT, method="reference", all_combinations=False)
    fast = solver.search(model, tol=STRICT, all_combinations=False)
    assert full.summary is None and ref.summary is not None and fast.summary is not None
    assert [c.index for c in ref.combinations] == [c.index for c in full.combinations if c.pruned is None]
    assert ref.summary.admissible == fast.summary.admissible and ref.summary.pruned == fast.summary.pruned
    solved = {c.index: c.stability for c in fast.combinations if c.stability is not None}
    assert solved == pytest.approx({c.index: c.stability for c in ref.combinations if c.stability is not None})
