"""Plans of many fingers: the work the exact method does on large blocks and a large lattice.

Counted, not timed: what a 12-finger box's plan leaves to NNLS after the pivots, how often the
frontier tests its sets against witnesses a transversal meets by construction, and how minimal the
witnesses it keeps are; and the transversals of large families (numpy) the same as of small ones.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
import solver.exact.cutting_run as cutting_run
from solver.exact import lattice
from solver.exact.cutting_run import PROBE_ROWS, check_pivots
from solver.exact.lattice import InternalForceLattice, add_witness, grow_transversals
from solver.formulation.lp import LPResult, LPStatus
from solver.methods import method_for
from solver.modes import search_rank
from tests.helpers import box_with


def test_large_blocks_pivot_to_an_answer(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 12-finger box's checks certify or cut their blocks by pivots: (almost) none is left to NNLS."""
    calls = []
    real = cutting_run.nnls

    def counted(*args: object, **kwargs: object) -> object:
        calls.append(1)
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(cutting_run, "nnls", counted)
    plan = solver.plan(solver.load_scenario(box_with(12, 1)))
    assert plan.stable
    assert len(calls) <= 5  # 102 with PIVOTS pivots per check whatever the rows


def test_check_pivots_grow_with_large_blocks() -> None:
    """Small blocks (the paper's cases) keep ``PIVOTS``; larger ones pivot twice their rows."""
    assert check_pivots(PROBE_ROWS) == cutting_run.PIVOTS
    assert check_pivots(22) == cutting_run.CHECK_ROWS * 22


class _Scans(list[int]):
    """A witness list that counts the scans over it."""

    scans = 0

    def __iter__(self) -> Iterator[int]:
        type(self).scans += 1
        return super().__iter__()


def test_frontier_skips_its_own_witnesses() -> None:
    """The frontier's sets meet every witness it found: none is scanned for them; the frontier is unchanged."""
    model = solver.plan(solver.load_scenario(box_with(10, 0))).model
    method = method_for("fast", model)
    plain = method.admissibility()
    assert isinstance(plain, InternalForceLattice)
    rank = functools.cache(lambda b: search_rank(b, model.n))
    expected = [t for t, _ in plain.frontier(rank)]
    counted = method_for("fast", model).admissibility()
    assert isinstance(counted, InternalForceLattice)
    counted.stats.witnesses = _Scans()
    _Scans.scans = 0
    assert [t for t, _ in counted.frontier(rank)] == expected
    assert _Scans.scans == 0
    assert len(counted.stats.witnesses) > 5  # witnesses enough that a scan would have been counted


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 9).flatmap(lambda n: st.tuples(st.just(n), st.lists(st.integers(1, 2**n - 1), max_size=9))))
def test_large_families_grow_as_small_ones(case: tuple[int, list[int]]) -> None:
    """The transversals of many sets (numpy) are those of few (Python integers), in the same order."""
    n, family = case
    small, large = [0], [0]
    for w in family:
        small = add_witness(small, w)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(lattice, "SMALL_FAMILY", -1)  # every family on the numpy path
            large = add_witness(large, w)
        assert large == small
        assert all(type(t) is int for t in large)
    hitting = [t for t in range(1 << n) if all(t & w for w in family)]
    assert sorted(large) == sorted(t for t in hitting if not any(u != t and u & ~t == 0 for u in hitting))


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 9).flatmap(lambda n: st.tuples(st.just(n), st.lists(st.integers(1, 2**n - 1), max_size=9))))
def test_grown_transversals_are_new_and_retired_ones_never_return(case: tuple[int, list[int]]) -> None:
    """``grow_transversals``'s parts: kept + grown is ``add_witness``; the grown are none of the old, and a set
    that missed a witness is never a transversal again (the frontier skips those it retired on that)."""
    _, family = case
    for small_family in (lattice.SMALL_FAMILY, -1):  # Python integers and numpy
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(lattice, "SMALL_FAMILY", small_family)
            transversals, retired = [0], set()
            for w in family:
                kept, missing, grown = grow_transversals(transversals, w)
                assert kept + grown == add_witness(transversals, w)
                assert sorted(kept + missing) == sorted(transversals)
                assert not set(grown) & set(transversals)
                retired.update(missing)
                transversals = kept + grown
                assert not retired & set(transversals)


def test_many_finger_witnesses_are_minimal() -> None:
    """A 12-finger box's frontier keeps minimal witnesses only: without any one finger a witness no longer
    squeezes the object (by the LP of problem (8)); so it needs far fewer problems (8) (157 with the NNLS
    supports as they came), the same frontier as before (``test_lattice``: as one by one)."""
    plan = solver.plan(solver.load_scenario(box_with(12, 2)))
    assert plan.summary is not None
    witnesses = plan.summary.witnesses
    assert 5 < len(witnesses) and plan.stats.lp8_solved < 80
    lps = method_for("fast", plan.model)
    for w in witnesses:
        assert lps.internal_force(np.array([i not in w for i in range(12)])).ok
        for drop in w:
            rest = set(w) - {drop}
            assert not lps.internal_force(np.array([i not in rest for i in range(12)])).ok, (w, drop)


def test_a_time_limit_does_not_shrink_a_witness(monkeypatch: pytest.MonkeyPatch) -> None:
    """A subset whose problem (8) stopped at its time limit is guessed internal, not shown: the witness stays."""
    model = solver.plan(solver.load_scenario(box_with(6, 0))).model

    def unsettled(*args: object, **kwargs: object) -> object:
        raise RuntimeError("Maximum number of iterations reached.")

    monkeypatch.setattr(lattice, "nnls", unsettled)  # every problem (8) goes to its LP
    timed_out = InternalForceLattice(model, lambda force: LPResult(LPStatus.TIME_LIMIT, np.zeros(0), float("nan")))
    timed_out.stats.witnesses.append(0b111)
    assert timed_out._least_witness(0) == 0b111
    assert timed_out.stats.witnesses == [0b111] and timed_out.stats.timed_out
