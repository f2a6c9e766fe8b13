"""Plans of many fingers: the work the exact method does on large blocks and a large lattice.

Counted, not timed: what a 12-finger box's plan leaves to NNLS after the pivots.
"""

from __future__ import annotations

import pytest

import solver
import solver.exact.cutting_run as cutting_run
from solver.exact.cutting_run import PROBE_ROWS, check_pivots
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
