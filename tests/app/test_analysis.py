"""The planner's plan analysis without a browser: when it is computed, what the panel says, what the scene draws.

The numbers themselves are checked against independent LPs in tests/unit/test_analysis.py; here the
planner must show exactly what ``solver.plan(..., analyse=True)`` finds, follow the drag policy
(cheap parts live while fast, the bracket only after a drag), and drop answers for plans no
longer on screen.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
from app.state import analysis_state as AS
from app.state.analysis_state import AnalysisState, Goal, make_goal
from app.state.planner_state import PlannerState
from app.state.solving import Solved, solve_data
from app.web.analysis_view import (
    analysis_html,
    band_text,
    bracket_text,
    highlight_options,
    option_index,
    tube,
    with_bands,
)
from solver import ScenarioError
from tests.helpers import ROOT, wait_until

SCEN = ROOT / "assets" / "scenarios"


def solved_of(name: str, **plan_options: object) -> Solved:
    st_ = PlannerState.from_file(SCEN / f"{name}.json")
    _version, data, base, hints, _, _ = st_.snapshot()
    out = solve_data(data, base, hints, plan_options=dict(plan_options))
    st_.close()
    return out


@pytest.fixture(scope="module")
def pinch() -> Solved:
    return solved_of("ex1-pinch")


@pytest.fixture(scope="module")
def pinch_done(pinch: Solved) -> AnalysisState:
    a = AnalysisState()
    a.on_solved(pinch.plan, dragging=False)
    assert a.complete(pinch.plan) is not None
    return a


def test_goal_checks_name_the_field() -> None:
    assert Goal().plan_options() == {}
    assert make_goal("min-force", 1.5).plan_options() == {"objective": "min-force", "min_stability": 1.5}
    with pytest.raises(ScenarioError) as e:
        make_goal("fastest", 1.0)
    assert e.value.key == "objective"
    for bad in (-0.1, math.nan, math.inf, AS.MAX_MIN_STABILITY + 1):
        with pytest.raises(ScenarioError) as e:
            make_goal("min-force", bad)
        assert e.value.key == "min_stability"


def test_the_pinch_shows_what_the_solver_finds(pinch: Solved, pinch_done: AnalysisState) -> None:
    """Example 1 pinch: z = 2.372, finger 0's band 6.03-6.83 N, true stability 3.034 (docs/guide/analysis.md)."""
    direct = solver.plan(pinch.scenario, analyse=True).analysis
    assert direct is not None and direct.f_com_band is not None and direct.bracket is not None
    view = pinch_done.view()
    assert view.cheap is not None and view.bracket is not None and not view.pending
    assert view.cheap.band is not None and view.cheap.band[1] is None and direct.f_com_band[1] is None
    assert view.cheap.band[0] == pytest.approx(direct.f_com_band[0], rel=1e-9)
    assert view.cheap.band[0] == pytest.approx((6.028, 6.832), abs=2e-3)
    assert view.cheap.limiting is not None and direct.limiting_disturbance is not None
    np.testing.assert_allclose(view.cheap.limiting, direct.limiting_disturbance, rtol=1e-7, atol=1e-9)
    assert view.bracket.lower == pytest.approx(direct.bracket.lower, rel=1e-6)
    z = pinch.plan.best.stability
    assert z is not None and view.bracket.lower <= view.bracket.upper and view.bracket.lower >= z
    assert {k: w for k, w in direct.witnesses} == view.cheap.witnesses
    assert view.cheap.witnesses[0].fingers == (0, 1) and view.cheap.witnesses[0].environment == ()

    page = analysis_html(pinch, view)
    assert re.search(r'data-testid="band-0">6\.48 N \(6\.03-6\.83\)<', page)
    assert re.search(r'data-testid="bracket"[^>]*>z = 2\.372 \(true 3\.03-3\.03\)<', page)
    assert 'title="z is the stability of eq. (9)' in page
    assert "band-1" not in page  # finger 1 is position-controlled: no band


def test_bands_join_the_results_table(pinch: Solved, pinch_done: AnalysisState) -> None:
    from app.web.plan_html import results_html

    table = results_html(pinch)
    once = with_bands(table, pinch_done.view(), pinch.plan)
    assert re.search(r'data-testid="fcom-0">6\.480 / 10</span><span data-testid="fcom-band-0"> \(6\.03-6\.83\)<', once)
    assert "fcom-band-1" not in once
    assert with_bands(once, pinch_done.view(), pinch.plan) == once  # replaced, not added twice
    assert with_bands(once, AnalysisState().view(), pinch.plan) == table  # no analysis: no band


def test_texts() -> None:
    assert band_text(6.4812, (5.1, 7.9)) == "6.48 N (5.1-7.9)"
    empty = AS.AnalysisView(None, None, None, True, None, Goal())
    assert bracket_text(2.3719, empty) == "z = 2.372 (true: computing…)"
    assert bracket_text(None, empty) == "z = –"
    assert bracket_text(2.3719, AS.AnalysisView(None, None, None, False, None, Goal())) == "z = 2.372"


def test_a_slow_analysis_waits_for_the_end_of_the_drag(pinch: Solved) -> None:
    a = AnalysisState()
    a.last_cheap_seconds = 10 * AS.LIVE_ANALYSIS_SECONDS  # as if the last one was slow
    view = a.on_solved(pinch.plan, dragging=True)
    assert view.cheap is None and view.bracket is None and view.pending and a.cheap_runs == 0
    assert "after the drag" in analysis_html(pinch, view)
    done = a.complete(pinch.plan)  # what runs in the background once the drag ends
    assert done is not None and done.cheap is not None and done.bracket is not None and not done.pending
    assert a.cheap_runs == 1 and a.bracket_runs == 1


def test_a_fast_analysis_stays_live_and_the_bracket_never_runs_in_a_solve(pinch: Solved) -> None:
    a = AnalysisState()
    a.last_cheap_seconds = 0.0
    view = a.on_solved(pinch.plan, dragging=True)
    assert view.cheap is not None and view.bracket is None and view.pending and a.bracket_runs == 0
    a.last_cheap_seconds = 0.0  # the rule, not the machine's speed: a fast analysis stays live in a drag
    assert a.live(dragging=True)
    a.last_cheap_seconds = 2 * AS.LIVE_ANALYSIS_SECONDS  # a slow one waits for the drag's end
    assert not a.live(dragging=True)
    assert a.live(dragging=False)


def test_answers_for_a_plan_that_left_the_screen_are_dropped(pinch: Solved) -> None:
    other = solved_of("ex2-pinch")
    a = AnalysisState()
    a.on_solved(pinch.plan, dragging=False)
    a.on_solved(other.plan, dragging=False)
    assert a.complete(pinch.plan) is None
    view = a.view()
    assert view.plan is other.plan and view.bracket is None
    # the old plan's page shows no analysis of the new one
    assert "band-0" not in analysis_html(pinch, view)


def test_highlight_only_combinations_with_internal_force(pinch: Solved, pinch_done: AnalysisState) -> None:
    opts = highlight_options(pinch)
    assert opts == ["none", "#0 PP"]
    assert [option_index(o) for o in opts] == [None, 0]
    for bad in ("#x", "zero", "#123456"):
        with pytest.raises(ScenarioError):
            option_index(bad)
    a = AnalysisState()
    a.on_solved(pinch.plan, dragging=False)
    with pytest.raises(ScenarioError, match="no excessive internal force"):
        a.set_highlight(1)
    with pytest.raises(ScenarioError, match="no combination #99"):
        a.set_highlight(99)
    pinch_done.set_highlight(0)
    try:
        page = analysis_html(pinch, pinch_done.view())
        assert 'data-testid="witness">#0 squeezes: environment contacts none; fingers 0, 1' in page
    finally:
        pinch_done.set_highlight(None)


def test_min_force_goal_reaches_the_floor_with_less_force() -> None:
    free = solved_of("ex1-pinch")
    least = solved_of("ex1-pinch", **make_goal("min-force", 1.0).plan_options())
    assert least.plan.objective.kind == "min-force" and least.plan.objective.min_stability == 1.0
    assert least.plan.stable and least.plan.best.stability == pytest.approx(1.0, rel=1e-6)
    f_least = sum(f for f in least.plan.best.f_com if f is not None)
    f_free = sum(f for f in free.plan.best.f_com if f is not None)
    assert f_least < f_free
    a = AnalysisState()
    a.set_goal("min-force", 1.0)
    page = analysis_html(least, a.on_solved(least.plan, dragging=False))
    assert "least total force at z ≥ 1, total 3.87 N" in page


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=6, max_size=6), st.floats(1e-3, 2.0))
def test_the_band_tube_is_a_closed_cylinder(ends: list[float], radius: float) -> None:
    a, b = np.array(ends[:3]), np.array(ends[3:])
    if np.linalg.norm(b - a) < 1e-3:
        b = a + np.array([0.0, 0.0, 1.0])
    verts, faces = tube(a, b, radius)
    sides = (len(verts) - 2) // 2
    assert faces.shape == (4 * sides, 3) and faces.min() >= 0 and faces.max() == len(verts) - 1
    d = (b - a) / np.linalg.norm(b - a)
    rim = verts[:-2] - a
    off_axis = rim - (rim @ d)[:, None] * d
    np.testing.assert_allclose(np.linalg.norm(off_axis, axis=1), radius, rtol=1e-9, atol=1e-9)
    # closed: every edge is shared by exactly two faces
    edges: dict[tuple[int, int], int] = {}
    for f in faces:
        for u, v in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            key = (int(min(u, v)), int(max(u, v)))
            edges[key] = edges.get(key, 0) + 1
    assert set(edges.values()) == {2}


def test_the_session_draws_and_highlights() -> None:
    """A planner with one fake browser: the layer's nodes, the highlight, the min-force toggle."""
    from tests.app_harness import connect, fire, running_planner

    with running_planner() as planner:
        clients, (s,) = connect(planner, 1)
        try:
            a = s.analysis
            assert a.wait_idle(60)
            wait_until(lambda: not a.state.view().pending, 60, "the bracket")
            assert "true 3.03-3.03" in a.panel.text.content
            nodes = set(a.layer.nodes)
            cheap = a.state.view().cheap
            assert cheap is not None and cheap.limiting is not None
            limit = cheap.limiting
            # the limiting vertex may be any of the binding ones (a symmetric grasp ties several): its parts
            want = {"/object/analysis/band/0", "/object/analysis/limiting_disturbance/label"}
            if np.linalg.norm(limit[:3]) > 0:
                want.add("/object/analysis/limiting_disturbance/force")
            if np.linalg.norm(limit[3:]) > 0:
                want |= {
                    "/object/analysis/limiting_disturbance/moment_arc",
                    "/object/analysis/limiting_disturbance/moment_head",
                }
            assert want <= nodes
            assert not any(p.startswith("/object/analysis/witness") for p in nodes)
            fire(s, a.panel.highlight, "#0 PP")
            assert {"/object/analysis/witness/fingers/0", "/object/analysis/witness/fingers/1"} <= set(a.layer.nodes)
            fire(s, a.panel.highlight, "none")
            assert not any(p.startswith("/object/analysis/witness") for p in a.layer.nodes)
            fire(s, a.panel.highlight, "#7 nonsense")  # a bad value: a notification, no crash
            assert s.notifications and "no combination #7" in s.notifications[-1][1]
            # a drag: re-plans show no bracket (pending); its end brings the bracket of the final plan
            from app.web.request import Request

            assert a.wait_idle(60)
            runs = a.state.bracket_runs
            for x in (-0.3, -0.2, -0.1):
                s.state.move_finger(1, np.array([x, -1.0, 0.0]))
                s.request(Request("drag", t_event=time.perf_counter(), notify=False))
                assert s.wait_idle(60)
                assert a.state.view().pending and a.state.bracket_runs == runs
                assert "(true: computing…)" in a.panel.text.content
            s.request(Request("drag-end", notify=False, final=True))
            assert s.wait_idle(60) and a.wait_idle(60)
            assert a.state.bracket_runs == runs + 1 and not a.state.view().pending
            assert a.state.view().plan is s.state.good.plan  # type: ignore[union-attr]
            br = a.state.view().bracket
            assert br is not None and f"(true {br.lower:.3g}-{br.upper:.3g})" in a.panel.text.content
            fire(s, a.panel.goal, "min force at z ≥ Z")
            assert s.wait_idle(60)
            good = s.state.good
            assert good is not None and good.plan.objective.kind == "min-force"
            assert good.plan.best.stability == pytest.approx(1.0, rel=1e-6)
        finally:
            for c in clients:
                c.close()


@pytest.mark.parametrize(
    ("wrench", "parts"),
    [
        ((0.0, 3.0, 0.0, 0.0, 0.0, 0.0), {"force"}),
        ((0.0, 0.0, 0.0, 0.0, 0.0, 2.0), {"moment_arc", "moment_head"}),
        ((1.0, -1.0, 1.0, -1.0, 1.0, -1.0), {"force", "moment_arc", "moment_head"}),
    ],
)
def test_the_limiting_disturbance_draws_its_force_and_moment(wrench: tuple[float, ...], parts: set[str]) -> None:
    import viser

    from app.web.analysis_view import _draw_limiting
    from app.web.retained import Retained
    from app.web.view import Sizes

    server = viser.ViserServer(port=0, verbose=False)
    try:
        R = Retained(server.scene)
        R.begin()
        _draw_limiting(R, np.zeros(3), np.array(wrench), Sizes(1.0))
        base = "/object/analysis/limiting_disturbance"
        assert set(R.nodes) == {f"{base}/{p}" for p in parts | {"label"}}
    finally:
        server.stop()
