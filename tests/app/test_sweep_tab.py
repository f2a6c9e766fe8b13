"""The planner's Sweep tab in process (fake browsers): runs, scrubs with the scheduled colours, cancels, refuses."""

from __future__ import annotations

import math
from typing import Any

import pytest

import solver
from app.web import view as V
from app.web.sweep_tab import KINDS
from tests.app_harness import SCEN, connect, fire, running_planner
from tests.helpers import wait_until


def wait_done(tab: Any, timeout: float = 120.0) -> None:
    wait_until(lambda: not tab._running, timeout, "the sweep to finish")


def sphere_color(session: Any, i: int) -> tuple[int, ...]:
    return tuple(session.view.retained.nodes[f"/object/fingers/{i}/sphere"].values["color"])


def test_tilt_sweep_matches_the_api_and_scrubs() -> None:
    with running_planner(SCEN / "ex2-pinch.json") as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.sweep_tab
        fire(s, tab.range, (-30.0, 30.0))  # the preset stands at 30 degrees: 0 .. 60
        fire(s, tab.samples, 7)
        fire(s, tab.run)
        wait_done(tab)
        r = tab.result
        assert r is not None and 'data-state="done"' in tab.status.content, tab.status.content
        assert tab.plot.visible and tab.slider.max == 6
        angles = [r.sweep.values(k)["pose.rotation.angle_deg"] for k in range(7)]
        assert angles == pytest.approx([0, 10, 20, 30, 40, 50, 60], abs=1e-9)
        # the same samples as the API's, sample by sample
        for k in range(7):
            p = solver.plan(r.sweep.scenario(k), exhaustive=True)
            assert r.samples[k].best.stability == (p.best.stability if p.stable else None)
        fire(s, tab.slider, 3)
        assert 'data-k="3"' in tab.sample_info.content and "F P" in tab.sample_info.content
        assert sphere_color(s, 0) == V.FORCE_COLOR and sphere_color(s, 1) == V.POSITION_COLOR
        fire(s, tab.slider, 0)  # upright: a gap, drawn as no stable combination
        assert "gap" in tab.sample_info.content
        assert sphere_color(s, 0) == V.UNSTABLE_COLOR
        for c in clients:
            c.close()


def test_finger_path_colours_follow_the_schedule_not_the_best() -> None:
    with running_planner(SCEN / "ex1-pinch.json") as planner:
        clients, (s,) = connect(planner, 1)
        tab: Any = s.sweep_tab  # its result, once run
        panel = s.panel
        fire(s, tab.kind, KINDS["path"])
        assert tab.mark_start.visible and not tab.range.visible
        for point, mark in (((-0.9, 1.0, -0.4), tab.mark_start), ((0.9, 1.0, 0.4), tab.mark_end)):
            fire(s, panel.finger_point, point)
            assert s.wait_idle(30)
            fire(s, mark)
        assert tab.start == pytest.approx([-0.9, 1.0, -0.4]) and tab.end == pytest.approx([0.9, 1.0, 0.4])
        fire(s, tab.samples, 9)
        fire(s, tab.run)
        wait_done(tab)
        r = tab.result
        assert r is not None and r.switches <= r.best_switches
        differs = [k for k, c in enumerate(r.scheduled) if c is not None and c.modes != r.samples[k].best.modes]
        assert differs, "this sweep's schedule departs from the per-sample best somewhere"
        k = differs[0]
        fire(s, tab.slider, k)
        want = [V.FORCE_COLOR if m is solver.Mode.FORCE else V.POSITION_COLOR for m in r.scheduled[k].modes]
        assert [sphere_color(s, i) for i in range(2)] == want
        for c in clients:
            c.close()


def test_bad_requests_notify_and_a_long_sweep_blocks_no_one_and_cancels() -> None:
    with running_planner(SCEN / "ex1-pinch.json") as planner:
        clients, (s, other) = connect(planner, 2)
        tab = s.sweep_tab
        fire(s, tab.run)  # tilt on a sliding box: not a tumble
        assert s.notifications and "tumble" in s.notifications[-1][1]
        fire(s, tab.kind, KINDS["path"])
        fire(s, tab.run)  # no marks yet
        assert "mark" in s.notifications[-1][1]
        fire(s, tab.finger, 7)
        fire(s, tab.mark_start)  # no finger 7
        assert "no finger 7" in s.notifications[-1][1]
        fire(s, tab.kind, KINDS["gravity"])
        fire(s, tab.range, (math.nan, 1.0))  # refused at once, naming the key
        fire(s, tab.samples, 5)
        fire(s, tab.run)
        assert not tab._running and "From, to (g [m/s²])" in s.notifications[-1][1], s.notifications[-1]
        fire(s, tab.range, (1e308, -1e308))  # finite, but beyond the limits of g: refused at once, in words
        fire(s, tab.run)
        assert not tab._running and "From, to (g [m/s²]): at most 1e+06" in s.notifications[-1][1]
        fire(s, tab.samples, math.nan)
        fire(s, tab.run)
        assert not tab._running
        fire(s, tab.range, (9.8, 0.0))
        fire(s, tab.samples, 400)
        fire(s, tab.run)
        assert tab._running
        fire(s, tab.run)  # a second run while one is running is refused
        assert "running" in s.notifications[-1][1]
        # the other browser solves meanwhile
        fire(other, other.panel.gravity, 5.0)
        assert other.wait_idle(60)
        assert other.state.good is not None and other.state.good.scenario.gravity == 5.0
        fire(s, tab.cancel)
        wait_done(tab)
        assert 'data-state="cancelled"' in tab.status.content
        assert not tab.run.disabled
        for c in clients:
            c.close()
