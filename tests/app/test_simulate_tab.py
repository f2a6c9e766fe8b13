"""The planner's Simulate tab in process (fake browsers): runs the plan on screen in MuJoCo, shows progress and
the outcome, plays the rollout, and a drag or an edit during a run discards it."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

import solver
from app.state.rotations import wxyz_of_matrix
from app.web.sim_playback import matrix_of_wxyz
from tests.app_harness import PINCH, SCEN, connect, drag_on_loop, fire, on_screen, running_planner
from tests.helpers import wait_until


def _sim_nodes(s: Any) -> list[str]:
    return sorted(s.simulate_tab.sim_view.retained.nodes)


def _plan_visible(s: Any) -> bool:
    return bool(s.view.retained.handle("/object").visible)


def _state(tab: Any) -> str:
    return str(tab.status.content.split('data-state="')[1].split('"')[0])


def test_the_button_runs_the_plan_and_the_slider_moves_the_object_to_the_rollout_frame(monkeypatch) -> None:
    seen: list[tuple[int, int]] = []
    shown: list[tuple[float, bool]] = []  # the progress bar and the status line after each progress call
    real = solver.simulate
    tab: Any = None

    def recording(*args: Any, **kw: Any) -> Any:
        progress = kw["progress"]

        def spy(done: int, total: int) -> None:
            progress(done, total)
            seen.append((done, total))
            shown.append((float(tab.progress.value), f"ran {done} of {total} runs" in tab.status.content))

        kw["progress"] = spy
        return real(*args, **kw)

    monkeypatch.setattr(solver, "simulate", recording)
    with running_planner(PINCH) as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.simulate_tab
        good = on_screen(s)
        fire(s, tab.directions, 2)
        fire(s, tab.seconds, 0.5)
        fire(s, tab.run)
        assert tab.progress.visible and _state(tab) == "running"
        assert tab.wait_idle(300)
        # progress: one call per job (the executed run, the bisections of the two directions and of the plan's
        # limiting direction)
        assert [d for d, _ in seen] == [1, 2, 3, 4] and {t for _, t in seen} == {4}, seen
        assert shown == [(25.0, True), (50.0, True), (75.0, True), (100.0, True)], shown
        assert _state(tab) == "done" and not tab.progress.visible
        sim = tab.result
        assert sim is not None and sim.status is solver.SimStatus.COMPLETE
        run = sim.executed
        # the plan on screen is what ran: its modes and its commands
        assert run.modes == good.plan.best.modes
        assert run.f_com == pytest.approx(good.plan.best.f_com)
        assert run.success and 'data-success="true"' in tab.outcome.content
        d = run.disturbance
        assert d is not None and len(d.thresholds) == 2
        assert f'data-min="{d.minimum:.6g}"' in tab.outcome.content
        assert f"z = {run.stability:.4g}" in tab.outcome.content
        # the rollout is on screen instead of the plan
        assert not _plan_visible(s) and "/simulation/object" in _sim_nodes(s)
        assert "/simulation/fingers/1" in _sim_nodes(s)
        assert tab.slider.visible and tab.play.visible
        ro = run.measures.rollout
        assert tab.slider.max == pytest.approx(ro.times[-1])
        # the slider to the last frame: the object stands where the run left it (the planner's world is
        # the run's moved by the plan's pose at the start: here a shift in the floor plane)
        k = ro.frames - 1
        fire(s, tab.slider, float(ro.times[k]))
        assert tab.frame == k and f'data-t="{ro.times[k]:.4g}"' in tab.frame_info.content
        node = tab.sim_view.retained.nodes["/simulation/object"].values
        shift = good.pose.position - ro.desired_pos[0]
        np.testing.assert_allclose(node["position"], ro.object_pos[k] + shift, atol=1e-9)
        R = good.pose.rotation @ matrix_of_wxyz(ro.desired_quat[0]).T @ matrix_of_wxyz(ro.object_quat[k])
        np.testing.assert_allclose(node["wxyz"], wxyz_of_matrix(R), atol=1e-9)
        moved = np.linalg.norm(ro.object_pos[k] - ro.object_pos[0])
        assert moved > 1e-3, "the run moves the object along the desired slide"
        tips = [tab.sim_view.retained.nodes[f"/simulation/fingers/{i}"].values["position"] for i in range(2)]
        np.testing.assert_allclose(tips, ro.tips[k] + shift, atol=1e-9)
        forces = tab.sim_view.retained.nodes["/simulation/forces"].values["points"]
        assert len(forces) == max(len(a) for a in ro.arrows)  # one arrow per contact
        # back to the start, then play to the end
        fire(s, tab.slider, 0.0)
        assert tab.frame == 0
        fire(s, tab.play)
        assert tab.pause.visible
        wait_until(lambda: tab.play.visible, 60, "the playback to reach the end")
        assert tab.frame == ro.frames - 1
        # back to the plan
        fire(s, tab.back)
        assert _plan_visible(s) and _sim_nodes(s) == [] and not tab.slider.visible
        for c in clients:
            c.close()


def test_a_drag_during_a_run_discards_it_and_the_plan_stays(monkeypatch) -> None:
    with running_planner(PINCH) as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.simulate_tab
        fire(s, tab.directions, 0)
        fire(s, tab.seconds, 0.5)
        reached, dragged = threading.Event(), threading.Event()
        real = solver.simulate

        def held(*args: Any, **kw: Any) -> Any:
            cancel = kw["cancel"]

            def check() -> bool:  # the run's first look at cancel waits for the drag
                reached.set()
                dragged.wait(60)
                return bool(cancel())

            kw["cancel"] = check
            return real(*args, **kw)

        monkeypatch.setattr(solver, "simulate", held)
        fire(s, tab.run)
        assert reached.wait(120), "the run reached its first check"
        good = on_screen(s)
        drag_on_loop(planner, s, 1, "start", good.pose.to_world(np.array([0.0, -1.0, 0.0])))
        drag_on_loop(planner, s, 1, "update", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        drag_on_loop(planner, s, 1, "end", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        assert s.wait_idle(30)
        # said as soon as the dragged plan is drawn, while the run still waits on its check
        assert _state(tab) == "discarded" and not tab.progress.visible
        dragged.set()
        assert tab.wait_idle(120)
        assert _state(tab) == "discarded", tab.status.content
        assert tab.result is None and tab.shown is None
        assert _plan_visible(s) and _sim_nodes(s) == [] and not tab.progress.visible
        np.testing.assert_allclose(on_screen(s).scenario.fingers[1].point, [0.3, -1.0, 0.1])
        for c in clients:
            c.close()


def test_an_edit_takes_a_shown_run_off_and_a_cancel_stops_one(monkeypatch) -> None:
    with running_planner(PINCH) as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.simulate_tab
        fire(s, tab.directions, 0)
        fire(s, tab.seconds, 0.2)
        fire(s, tab.compare, True)  # the other combinations too, 1 mm off
        fire(s, tab.run)
        assert tab.wait_idle(300) and _state(tab) == "done", tab.status.content
        sim = tab.result
        assert sim is not None and len(sim.runs) == 1 + 4  # the plan, then every combination of two fingers
        assert 'data-testid="sim-others"' in tab.outcome.content
        assert not _plan_visible(s)
        fire(s, s.panel.env_mu, 0.3)  # an edit: the plan is back
        assert s.wait_idle(30)
        assert _state(tab) == "discarded" and _plan_visible(s) and _sim_nodes(s) == []
        # a cancel during a run
        reached, go = threading.Event(), threading.Event()
        real = solver.simulate

        def held(*args: Any, **kw: Any) -> Any:
            cancel = kw["cancel"]

            def check() -> bool:
                reached.set()
                go.wait(60)
                return bool(cancel())

            kw["cancel"] = check
            return real(*args, **kw)

        monkeypatch.setattr(solver, "simulate", held)
        fire(s, tab.run)
        assert reached.wait(120)
        fire(s, tab.cancel)
        go.set()
        assert tab.wait_idle(120)
        assert _state(tab) == "cancelled" and tab.shown is None and _plan_visible(s)
        for c in clients:
            c.close()


def test_bad_requests_are_refused_by_name() -> None:
    with running_planner(SCEN / "ex1-pinch.json") as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.simulate_tab
        for bad in (2.5, float("nan"), 27):
            fire(s, tab.directions, bad)
            fire(s, tab.run)
            assert "Disturbance directions" in s.notifications[-1][1], s.notifications[-1]
        fire(s, tab.directions, 0)
        fire(s, tab.seconds, float("inf"))
        fire(s, tab.run)
        assert "Motion [s]" in s.notifications[-1][1]
        fire(s, tab.seconds, 0.2)
        assert tab.wait_idle(60) and _state(tab) == "idle"
        fire(s, tab.directions, 0)
        fire(s, s.panel.finger_mu, 0.0)  # frictionless fingers: no stable combination
        assert s.wait_idle(30) and not on_screen(s).plan.stable
        fire(s, tab.run)
        assert "no stable combination" in s.notifications[-1][1]
        assert _state(tab) == "idle" and tab.result is None
        for c in clients:
            c.close()


def test_a_mesh_scenario_runs_the_plan_as_exported() -> None:
    """The plan file inlines the mesh: the run takes the scenario it carries, so the plan belongs to it."""
    with running_planner(SCEN / "mesh-wedge.json") as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.simulate_tab
        fire(s, tab.directions, 0)
        fire(s, tab.seconds, 0.2)
        fire(s, tab.run)
        assert tab.wait_idle(300)
        assert _state(tab) == "done", tab.status.content
        run = tab.result.executed if tab.result is not None else None
        assert run is not None and run.modes == on_screen(s).plan.best.modes
        for c in clients:
            c.close()
