"""The planner's Sweep tab in process (fake browsers): runs, scrubs with the scheduled colours, cancels, refuses;
a sample shown is the Plan box's (captioned) until the plan comes back; results belong to their scenario;
playback, the plot's marker and the recording."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

import solver
from app.web import view as V
from app.web.sweep_tab import KINDS
from tests.app_harness import SCEN, choose_preset, connect, drag_event, fire, running_planner, stability_on_page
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
        assert tab.kind.value == KINDS["mu"]  # a sliding box: its tilt is no sweep, finger mu is offered
        fire(s, tab.kind, KINDS["tilt"])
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


def tilt_sweep(s: Any, samples: int = 7) -> Any:
    """Run the tilt sweep -30 .. 30 degrees from ex2-pinch's pose (30 degrees): 0 .. 60 from the floor."""
    tab = s.sweep_tab
    fire(s, tab.range, (-30.0, 30.0))
    fire(s, tab.samples, samples)
    fire(s, tab.run)
    wait_done(tab)
    assert tab.result is not None, tab.status.content
    return tab


def test_a_sample_shown_is_the_plan_boxs_until_the_plan_comes_back() -> None:
    with running_planner(SCEN / "ex2-pinch.json") as planner:
        clients, (s,) = connect(planner, 1)
        plan = s.state.good
        assert plan is not None and plan.plan.stable
        plan_z = stability_on_page(s.panel.results.content)
        point0 = list(plan.scenario.fingers[0].point)
        tab = tilt_sweep(s)
        r = tab.result
        fire(s, tab.slider, 6)  # 60 degrees from the floor
        results = s.panel.results.content
        assert 'data-testid="plan-caption"' in results
        assert "Sweep sample 7 of 7 (tilt +30° from the current pose)" in results
        c = r.scheduled[6]
        assert c is not None and stability_on_page(results) == f"{c.stability:.4g}" != plan_z
        # the analysis is the sample's: its limiting disturbance, not the plan's
        _, cheap = tab.viewer._drawn[6]
        assert cheap is not None and cheap.limiting is not None
        text = s.analysis.panel.text.content
        assert f"|F| {float(np.linalg.norm(cheap.limiting[:3])):.3g} N" in text, text
        assert tab.back.visible
        # a press on a fingertip: the plan comes back, and that drag moves nothing
        events = s.metrics.drag_events
        s.drag.on_event(0, drag_event(s, "start", (0.0, 0.0, 0.0)), time.perf_counter())
        wait_until(lambda: tab.viewer.shown is None, 30, "the plan back on screen")
        results = s.panel.results.content
        assert "plan-caption" not in results and stability_on_page(results) == plan_z
        assert s.ui.dragging is None
        s.drag.on_event(0, drag_event(s, "update", (5.0, 5.0, 5.0)), time.perf_counter())
        s.drag.on_event(0, drag_event(s, "end", (5.0, 5.0, 5.0)), time.perf_counter())
        assert s.wait_idle(30) and s.metrics.drag_events == events
        assert s.state.good is plan and list(s.state.good.scenario.fingers[0].point) == point0
        assert not tab.back.visible and tab.result is r  # the sweep stays: the scenario is the same
        # "Show the plan" (the page presses it when another tab is chosen) does the same
        fire(s, tab.slider, 2)
        assert "Sweep sample 3 of 7" in s.panel.results.content
        fire(s, tab.back)
        assert tab.viewer.shown is None and "plan-caption" not in s.panel.results.content
        assert stability_on_page(s.panel.results.content) == plan_z
        for cl in clients:
            cl.close()


def test_results_belong_to_their_scenario_and_ranges_are_in_the_users_frame() -> None:
    with running_planner(SCEN / "ex2-pinch.json") as planner:
        clients, (s,) = connect(planner, 1)
        assert s.sweep_tab.kind.value == KINDS["tilt"]  # a tumble: its tilt
        tab = tilt_sweep(s)
        fig = tab.plot.figure
        # the x axis: what was typed (-30 .. 30, relative to the pose), in words
        assert fig.layout.xaxis.title.text == "tilt relative to the current pose [deg]"
        best = next(t for t in fig.data if t.name == "per-sample best")
        assert list(best.x) == pytest.approx([-30, -20, -10, 0, 10, 20, 30])
        assert not tab.export.disabled and tab.plot.visible
        choose_preset(s, "ex1-pinch")
        assert s.wait_idle(60)
        assert tab.result is None and not tab.plot.visible and not tab.slider.visible
        assert tab.export.disabled and tab.export_recording.disabled
        assert "cleared" in tab.status.content
        # a slide: the finger mu is offered, from the scenario's own mu, and runs
        assert tab.kind.value == KINDS["mu"] and tuple(tab.range.value) == pytest.approx((0.5, 1.0))
        fire(s, tab.samples, 3)
        fire(s, tab.run)
        wait_done(tab)
        assert tab.result is not None and 'data-state="done"' in tab.status.content, tab.status.content
        assert tab.plot.figure.layout.xaxis.title.text == "finger \N{GREEK SMALL LETTER MU} (every finger)"
        # an edit of the scenario clears it too
        fire(s, s.panel.mass, 1.5)
        assert s.wait_idle(60)
        assert tab.result is None and tab.export.disabled
        for cl in clients:
            cl.close()


def marker_x(tab: Any) -> list[float]:
    return [float(sh.x0) for sh in tab.plot.figure.layout.shapes if sh.name == "sample shown"]


def test_play_marks_the_plot_and_a_recording_has_one_frame_per_sample(monkeypatch: pytest.MonkeyPatch) -> None:
    from app.web.sweep_player import PLAY_PERIOD, recording_frames, recording_messages

    with running_planner(SCEN / "ex2-pinch.json") as planner:
        clients, (s,) = connect(planner, 1)
        tab = tilt_sweep(s, samples=5)
        assert marker_x(tab) == pytest.approx([-30.0])  # sample 0 on screen, marked on the plot
        fire(s, tab.slider, 2)
        assert marker_x(tab) == pytest.approx([0.0])
        fire(s, tab.play)
        assert tab.pause.visible and not tab.play.visible
        wait_until(lambda: not tab.viewer.player.playing, 60, "the playback to end")
        assert tab.viewer.shown == 4 and int(tab.slider.value) == 4 and marker_x(tab) == pytest.approx([30.0])
        wait_until(lambda: tab.play.visible, 10, "Play offered again")
        # Play at the last sample starts from the first; Pause stops it at once (the thread has ended)
        fire(s, tab.play)
        fire(s, tab.pause)
        assert (
            not tab.viewer.player.playing
            and tab.viewer.player._thread is not None
            and not tab.viewer.player._thread.is_alive()
        )
        # leaving the sample (Show the plan) stops a playback too
        fire(s, tab.play)
        fire(s, tab.back)
        assert not tab.viewer.player.playing and tab.viewer.shown is None and marker_x(tab) == []
        # the recording: one frame per sample, PLAY_PERIOD apart, the first with the whole scene (also when
        # sample 0 is on screen already: viser keeps no copy of a browser's own scene)
        fire(s, tab.slider, 0)
        sent: list[tuple[str, bytes]] = []
        monkeypatch.setattr(s.client, "send_file_download", lambda name, data, **kw: sent.append((name, data)))
        fire(s, tab.export_recording)
        wait_until(lambda: bool(sent), 120, "the recording")
        ((name, data),) = sent
        assert name == "sweep.viser" and len(data) > 1000
        duration, times = recording_frames(data)
        assert duration == pytest.approx(5 * PLAY_PERIOD)
        assert times == pytest.approx([k * PLAY_PERIOD for k in range(5)])
        first = {kind for t, kind in recording_messages(data)[1] if t == 0.0}
        assert {"MeshMessage", "IcosphereMessage", "ArrowMessage", "LineSegmentsMessage"} <= first, first
        types = {kind for _, kind in recording_messages(data)[1]}
        assert {"MeshMessage", "IcosphereMessage", "ArrowMessage"} <= types  # the object, the fingertips, forces
        assert "SetCameraLookAtMessage" in types  # it opens on the browser's view
        assert tab.viewer.shown == 0 and "Sweep sample 1 of 5" in s.panel.results.content  # as before
        for cl in clients:
            cl.close()
