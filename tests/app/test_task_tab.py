"""The planner's Task tab in process (fake browsers): the goal's ghost, a planned task played and exported,
a task without a plan explained, a bad start refused, a drag and a cancel while planning.

The tasks are small (few placements per grasp) so that each search takes a few seconds.
"""

from __future__ import annotations

import json
import threading
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import solver
from app.web import task_tab as task_tab_module
from app.web import view as V
from app.web.task_scene import mode_color
from tests.app_harness import SCEN, connect, drag_on_loop, fire, on_screen, running_planner
from tests.helpers import wait_until
from tests.schemas import validate


def small_slide(s: Any) -> Any:
    """Set the tab to slide the object on screen to (-0.5, 0.2), with a small placement search."""
    tab = s.task_tab
    fire(s, tab.show_goal, True)
    fire(s, tab.position, (-0.5, 0.2))
    fire(s, tab.primitives, "slide")
    fire(s, tab.placements, 10)
    return tab


def sphere_color(tab: Any, j: int) -> tuple[int, ...]:
    return tuple(tab.scene.played.nodes[f"/task/object/fingers/{j}"].values["color"])


def test_the_ghost_follows_the_inputs_and_its_drag() -> None:
    with running_planner() as planner:
        clients, (s,) = connect(planner, 1)
        tab = s.task_tab
        assert tab.scene.goal is None  # nothing drawn until the user asks for the goal
        fire(s, tab.show_goal, True)
        assert tab.face.options == ("face 0", "face 1", "face 2", "face 3", "face 4", "face 5")
        assert tab.face.value == "face 2"  # where the scenario rests
        assert "/task/goal/object" in tab.scene.ghost_nodes.nodes
        # the ghost dragged on the floor: its x, y become the goal's
        ghost: Any = tab.scene.goal
        ghost.position = (-0.75, 0.25, 0.0)
        event = SimpleNamespace(client=s.client, target=ghost, phase="update")
        for cb in list(ghost._impl_aux.update_cb):
            cb(event)
        assert tuple(tab.position.value) == (-0.75, 0.25)
        # another face and a yaw: the ghost turns (its mesh's vertices change), the goal says so
        before = tab.scene.ghost_nodes.nodes["/task/goal/object"].values["vertices"].copy()
        fire(s, tab.face, "face 5")
        fire(s, tab.yaw, 30.0)
        after = tab.scene.ghost_nodes.nodes["/task/goal/object"].values["vertices"]
        assert not (before == after).all()
        assert tab.goal() == task_tab_module.Goal(5, 30.0, (-0.75, 0.25))
        fire(s, tab.show_goal, False)
        assert tab.scene.goal is None and not tab.scene.ghost_nodes.nodes
        for c in clients:
            c.close()


def test_a_planned_slide_plays_step_by_step_and_exports(monkeypatch: pytest.MonkeyPatch) -> None:
    with running_planner() as planner:
        clients, (s,) = connect(planner, 1)
        tab = small_slide(s)
        fire(s, tab.plan)
        assert tab.wait_idle(300)
        m = tab.result
        assert m is not None and m.planned, tab.status.content
        assert 'data-state="done"' in tab.status.content and "planned: 1 primitives" in tab.status.content
        assert [st.kind for st in m.steps] == ["slide"]
        player = tab.player
        assert player.timeline.visible and player.slider.max == len(m.samples()) - 1
        # the planner's object is hidden while the manipulation is shown; the played one stands at the start
        assert s.view.retained.handle("/object").visible is False
        first = m.samples()[0]
        assert first.position == pytest.approx(tuple(on_screen(s).pose.position[:2]), abs=1e-9)
        for k, j in enumerate(first.fingers):
            assert sphere_color(tab, j) == mode_color(first.modes[k])
        # scrubbing: the last sample, coloured by its scheduled modes, where the goal is
        last = len(m.samples()) - 1
        fire(s, player.slider, last)
        assert f'data-k="{last}"' in player.info.content
        end = m.samples()[-1]
        assert end.position == pytest.approx((-0.5, 0.2), abs=m.task.position_tolerance)
        assert {sphere_color(tab, j) for j in end.fingers} <= {V.FORCE_COLOR, V.POSITION_COLOR}
        fire(s, player.buttons, "Previous step")
        assert player.index == 0
        # play: from the first sample to the last, then it stops by itself
        fire(s, player.buttons, "Play")
        wait_until(lambda: not player.playing, 60, "the playback to end")
        assert player.index == last
        # export: the manipulation file, as `graspless task` writes it
        sent: list[tuple[str, bytes]] = []
        monkeypatch.setattr(s.client, "send_file_download", lambda name, data, **kw: sent.append((name, data)))
        fire(s, tab.export)
        ((name, data),) = sent
        assert name.endswith(".manipulation.json")
        doc = json.loads(data)
        validate(doc, "manipulation")
        assert data.decode() == m.to_json() + "\n"
        # hiding the manipulation gives the planner its object back, and showing it hides it again
        fire(s, player.show, False)
        assert s.view.retained.handle("/object").visible is True and not tab.scene.played.nodes
        fire(s, player.show, True)
        assert s.view.retained.handle("/object").visible is False and "/task/object" in tab.scene.played.nodes
        # an edit of the scenario on screen ends the playback: the planner shows what is edited
        fire(s, s.panel.mass, 2.0)
        assert s.wait_idle(60)
        assert not player.show.value and s.view.retained.handle("/object").visible is True
        assert not tab.scene.played.nodes
        for c in clients:
            c.close()


def test_a_task_without_a_plan_says_why_and_how_close() -> None:
    with running_planner() as planner:
        clients, (s,) = connect(planner, 1)
        fire(s, s.panel.mass, 1000.0)  # far too heavy for the fingers' f_max
        assert s.wait_idle(60)
        tab = small_slide(s)
        fire(s, tab.plan)
        assert tab.wait_idle(300)
        m = tab.result
        assert m is not None and m.status == "unreachable"
        assert 'data-state="unreachable"' in tab.status.content
        assert "no placement of the fingers holds the slide" in tab.status.content
        assert "Closest: 0 of 1 primitives of [slide] planned" in tab.status.content
        assert not tab.player.slider.visible and not tab.export.disabled  # the file says why, too
        for c in clients:
            c.close()


def test_a_start_off_its_faces_is_refused_naming_the_key() -> None:
    with running_planner(SCEN / "ex2-pinch.json") as planner:  # the preset stands tilted by 30 degrees
        clients, (s,) = connect(planner, 1)
        tab = s.task_tab
        fire(s, tab.show_goal, True)
        fire(s, tab.plan)
        assert not tab.running and tab.result is None
        title, body = s.notifications[-1]
        assert title == "Task" and body.startswith("start.rotation: does not rest the object on a face")
        assert "Object → Tilt angle" in body
        for c in clients:
            c.close()


def test_drags_and_cancel_while_planning(monkeypatch: pytest.MonkeyPatch) -> None:
    """The search blocked until the test lets it go: a drag meanwhile is solved, then a Cancel stops it."""
    started, go_on = threading.Event(), threading.Event()
    real = solver.plan_task

    def held(task: Any, **kw: Any) -> Any:
        started.set()
        assert go_on.wait(120)
        return real(task, **kw)

    monkeypatch.setattr(task_tab_module.solver, "plan_task", held)
    with running_planner() as planner:
        clients, (s,) = connect(planner, 1)
        tab = small_slide(s)
        fire(s, tab.plan)
        assert started.wait(60) and tab.running and tab.cancel.disabled is False
        thread: Any = tab._thread
        planned_point = list(thread._args[0].scenario.fingers[0].point)
        fire(s, tab.plan)  # a second Plan while one runs is refused, the run goes on
        assert s.notifications[-1][1].startswith("a search is running")
        # a drag of finger 0 across its face while the search runs: solved and drawn as usual
        draws = s.draws
        pose = on_screen(s).pose
        for phase, p in (("start", (-1.0, 1.0, 0.0)), ("update", (-1.0, 1.0, 0.3)), ("end", (-1.0, 1.0, 0.3))):
            drag_on_loop(planner, s, 0, phase, pose.to_world(np.array(p)))
        assert s.wait_idle(60) and s.draws > draws
        assert list(on_screen(s).scenario.fingers[0].point) != planned_point
        fire(s, tab.cancel)
        go_on.set()
        assert tab.wait_idle(120)
        assert 'data-state="cancelled"' in tab.status.content and tab.result is None
        assert not tab.plan.disabled and tab.cancel.disabled
        for c in clients:
            c.close()
