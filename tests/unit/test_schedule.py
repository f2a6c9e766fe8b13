"""The least-switch schedule: named cases with known answers, and the DP against brute force."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from solver.studies.schedule import (
    Candidate,
    count_switches,
    eligible,
    schedule,
    switches_between,
    threshold,
)

FP = (True, False)
PF = (False, True)
FF = (True, True)
PP = (False, False)


def test_a_swap_counts_two_switches() -> None:
    assert switches_between(FP, PF) == 2
    assert switches_between(FP, FF) == 1
    assert switches_between(PP, PP) == 0


def test_following_the_best_would_switch_but_the_schedule_holds_one_combination() -> None:
    # the best alternates FP / PF; FP stays eligible throughout: 0 switches, not 4
    stages: list[list[Candidate]] = [
        [(FP, 2.0), (PF, 1.9)],
        [(FP, 1.9), (PF, 2.0)],
        [(FP, 2.0), (PF, 1.9)],
        [(FP, 1.9), (PF, 2.0)],
        [(FP, 2.0)],
    ]
    s = schedule(stages)
    assert s.switches == 0 and s.complete
    assert [stages[k][c][0] for k, c in enumerate(s.chosen) if c is not None] == [FP] * 5
    assert s.total_z == pytest.approx(2.0 + 1.9 + 2.0 + 1.9 + 2.0)


def test_ties_in_switches_go_to_the_larger_sum_of_z() -> None:
    stages: list[list[Candidate]] = [[(FP, 1.0), (PF, 3.0)], [(FP, 1.0), (PF, 3.0)]]
    s = schedule(stages)
    assert s.switches == 0 and s.chosen == (1, 1) and s.total_z == 6.0


def test_one_switch_is_forced() -> None:
    stages: list[list[Candidate]] = [[(FP, 1.0)], [(FP, 1.0), (FF, 0.5)], [(FF, 0.4), (PF, 0.9)]]
    s = schedule(stages)
    # FP FP FF: 1 switch; FP FP PF would be 2
    assert s.switches == 1 and s.chosen == (0, 0, 0)


def test_gaps_split_the_schedule_and_switches_are_counted_within_stretches() -> None:
    stages: list[list[Candidate]] = [[(FP, 1.0)], [], [(PF, 2.0)], [(PF, 2.0), (FP, 1.0)]]
    s = schedule(stages)
    assert not s.complete
    assert s.chosen == (0, None, 0, 0)
    assert s.stretches == ((0, 0), (2, 3))
    assert s.switches == 0  # FP | gap | PF PF: the change across the gap is not a switch


def test_all_gaps() -> None:
    s = schedule([[], []])
    assert s.chosen == (None, None) and s.switches == 0 and s.stretches == ()


def test_threshold_and_eligibility() -> None:
    assert threshold(None, 0.2, 0.8) is None
    assert threshold(1.0, 0.2, 0.8) == pytest.approx(0.8)
    assert threshold(0.1, 0.2, 0.8) == 0.2
    zs = [2.0, 1.7, 1.5, None, 0.0]
    assert eligible(zs, 2.0, 0.0, 0.8, 1e-9) == [0, 1]
    assert eligible(zs, 2.0, 1.8, 0.5, 1e-9) == [0]
    assert eligible(zs, 2.0, 3.0, 0.5, 1e-9) == []  # the threshold above the best: a gap
    assert eligible([0.0], 0.0, 0.0, 0.8, 1e-9) == []  # z = 0 is not stable


def test_count_switches_skips_gaps() -> None:
    assert count_switches([FP, PF, None, FF, FF]) == 2


# ------------------------------------------------------------------ brute force


def _brute(stages: list[list[Candidate]]) -> tuple[int, float]:
    """Least switches, then largest sum of z, over every schedule (within stretches)."""
    total_s, total_z = 0, 0.0
    k = 0
    while k < len(stages):
        if not stages[k]:
            k += 1
            continue
        first = k
        while k + 1 < len(stages) and stages[k + 1]:
            k += 1
        best: tuple[int, float] | None = None
        for pick in itertools.product(*stages[first : k + 1]):
            s = sum(switches_between(a[0], b[0]) for a, b in itertools.pairwise(pick))
            z = sum(c[1] for c in pick)
            if best is None or (s, -z) < (best[0], -best[1]):
                best = (s, z)
        assert best is not None
        total_s += best[0]
        total_z += best[1]
        k += 1
    return total_s, total_z


@st.composite
def instances(draw: st.DrawFn) -> list[list[Candidate]]:
    n = draw(st.integers(1, 3))
    masks = list(itertools.product((False, True), repeat=n))
    k = draw(st.integers(1, 6))
    stages = []
    for _ in range(k):
        chosen = draw(st.lists(st.sampled_from(masks), unique=True, max_size=min(len(masks), 4)))
        stages.append([(m, draw(st.sampled_from([0.5, 1.0, 1.5, 2.0]) | st.floats(0.01, 5.0))) for m in chosen])
    return stages


@settings(max_examples=150, deadline=None)
@given(instances())
def test_dp_equals_brute_force(stages: list[list[Candidate]]) -> None:
    s = schedule(stages)
    want_s, want_z = _brute(stages)
    assert s.switches == want_s
    assert s.total_z == pytest.approx(want_z, rel=1e-12, abs=1e-12)
    # the schedule itself achieves what it claims, and is eligible wherever there is a choice
    picks = [None if c is None else stages[k][c] for k, c in enumerate(s.chosen)]
    assert all((p is None) == (not stages[k]) for k, p in enumerate(picks))
    assert count_switches([None if p is None else p[0] for p in picks]) == s.switches
    assert math.isclose(sum(p[1] for p in picks if p is not None), s.total_z, rel_tol=1e-12, abs_tol=1e-12)


@settings(max_examples=100, deadline=None)
@given(instances())
def test_never_more_switches_than_following_the_per_sample_best(stages: list[list[Candidate]]) -> None:
    s = schedule(stages)
    best = [None if not st_ else max(st_, key=lambda c: c[1])[0] for st_ in stages]
    assert s.switches <= count_switches(best)
