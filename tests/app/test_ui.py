"""The planner as people use it (issue 15, items 1-8), without Chromium: fake browsers over the wire
(``tests/viser_client.py``) and the callbacks fired as viser fires them (``tests/app_harness.py``).

The browser test ``tests/browser/test_ui.py`` drives the same features with a real mouse and keyboard.
"""

from __future__ import annotations

import functools
import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import solver
from app.state.history import History, entry_of
from app.state.raycast import raycast, raycast_near
from app.web.debounce import Debouncer
from app.web.panel import MOTION_LABELS
from app.web.plan_html import ROWS_PER_PAGE, combinations_html, combo_rows, title_markdown
from tests.app_harness import PINCH, SCEN, connect, drag_on_loop, fire, on_screen, running_planner, type_value
from tests.helpers import loop_time_passes, wait_until

#: The titles of a refused edit: checked in the panel (in words) or by the solver.
REFUSED = ("Cannot apply this change", "Scenario rejected")


def _box() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sc = solver.load_scenario(PINCH)  # the 2 x 2 x 1 box
    b = sc.body
    return b.vertices, b.faces, b.face_normals


# ---- 1. custom twist


def test_custom_twist_stays_chosen_and_shows_its_inputs():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        p = s.panel
        assert p.motion.value == MOTION_LABELS["slide"]
        fire(s, p.motion, MOTION_LABELS["custom"])
        assert s.wait_idle(60)
        # the twist is still the slide (nothing typed yet), but the menu and its inputs stay
        assert p.motion.value == MOTION_LABELS["custom"]
        assert p.linear.visible and p.angular.visible and p.about.visible and not p.slide.visible
        fire(s, p.angular, (0.0, 0.0, 0.3))
        assert s.wait_idle(60)
        assert on_screen(s).scenario.angular == pytest.approx((0.0, 0.0, 0.3))
        assert p.motion.value == MOTION_LABELS["custom"]
        # another kind from the menu leaves custom
        fire(s, p.motion, MOTION_LABELS["still"])
        assert s.wait_idle(60)
        assert p.motion.value == MOTION_LABELS["still"] and not s.ui.custom_motion
        c.close()


# ---- 2. typed numbers


def test_a_typed_number_is_applied_once_the_typing_stops_over_the_wire():
    """``12`` typed into Cone edges arrives as 1, then 12: only 12 is applied, no error for the 1.

    The input delay is held while the two keystrokes travel (``Debouncer.held``), so they count as one
    burst however slowly this machine delivers them; then the delay runs out as it does for a user.
    """
    with running_planner(input_delay=0.3) as planner:
        (c,), (s,) = connect(planner)
        uuid = s.panel.cone_edges._impl.uuid
        solves, version, notes = s.worker.ran, s.state.version, len(s.notifications)
        with s.inputs.held():
            c.gui_update(uuid, value=1)
            c.gui_update(uuid, value=12)
            wait_until(lambda: s.inputs.superseded >= 1, 30, "the 12 to supersede the 1")
            loop_time_passes(planner.server._event_loop, 3 * planner.input_delay)
            assert s.state.version == version, "a keystroke was applied while the input delay was held"
        assert s.wait_idle(30)
        assert on_screen(s).scenario.model.cone_edges == 12
        assert s.panel.cone_edges.value == 12
        assert s.notifications[notes:] == [], "the intermediate 1 was applied (and refused)"
        assert s.state.version == version + 1 and s.worker.ran == solves + 1, "one edit, one solve"
        c.close()


def test_an_intermediate_zero_of_a_friction_coefficient_is_never_solved():
    with running_planner(input_delay=0.3) as planner:
        (c,), (s,) = connect(planner)
        version = s.state.version
        with s.inputs.held():  # the three keystrokes are one burst, however slow the machine
            for v in (0.0, 0.3, 0.35):  # "0", "0.3", "0.35"
                type_value(s, s.panel.finger_mu, v)
            assert s.in_flight.held, "the field being typed in is held: a redraw does not overwrite it"
        assert s.wait_idle(30)
        assert on_screen(s).data["finger_defaults"]["mu"] == 0.35 and s.state.version == version + 1
        assert not [t for t, _ in s.notifications if t == "No stable mode"], s.notifications
        assert not s.in_flight.held
        c.close()


def test_a_refused_keystroke_never_overwrites_the_field_being_typed_in(monkeypatch):
    """Keystrokes that reach the server further apart than the input delay: the 1 of 12 is applied and
    refused, but the field keeps what the user typed (no "6" put back under the cursor, no "62").

    The typing grace is made endless here, so "within the grace" holds whatever the machine's speed;
    the next test lets it run out."""
    import app.web.in_flight

    monkeypatch.setattr(app.web.in_flight, "TYPING_GRACE", math.inf)
    with running_planner(input_delay=0.05) as planner:
        (c,), (s,) = connect(planner)
        uuid = s.panel.cone_edges._impl.uuid
        c.gui_update(uuid, value=1)
        assert c.wait_for(lambda: any(t in REFUSED for t, _ in s.notifications), 30)
        assert s.wait_idle(30)
        assert on_screen(s).scenario.model.cone_edges == 6  # the last valid scenario stays
        assert s.panel.cone_edges.value == 1, "the program wrote into the field being typed in"
        c.gui_update(uuid, value=12)
        assert c.wait_for(lambda: on_screen(s).scenario.model.cone_edges == 12, 30)
        assert s.wait_idle(30) and s.panel.cone_edges.value == 12
        c.close()


def test_a_refused_keystroke_left_alone_shows_the_valid_value_once_the_grace_is_over():
    with running_planner(input_delay=0.05) as planner:
        (c,), (s,) = connect(planner)
        c.gui_update(s.panel.cone_edges._impl.uuid, value=1)
        assert c.wait_for(lambda: any(t in REFUSED for t, _ in s.notifications), 30)
        from app.web.in_flight import TYPING_GRACE

        # the resync waits for the grace to be over, then puts the valid value back
        assert c.wait_for(lambda: s.panel.cone_edges.value == 6, TYPING_GRACE + 30)
        assert on_screen(s).scenario.model.cone_edges == 6
        c.close()


def test_debouncer_runs_the_last_action_of_each_key_once():
    import asyncio
    import threading

    loop = asyncio.new_event_loop()
    th = threading.Thread(target=loop.run_forever, daemon=True)
    th.start()
    try:
        d = Debouncer(loop, delay=0.1)
        ran: list[str] = []
        with d.held():  # the touches are one burst, however slowly this thread runs
            for v in "abc":
                d.touch("x", functools.partial(ran.append, "x" + v))
            d.touch("y", lambda: ran.append("y"))
            loop_time_passes(loop, 3 * d.delay)  # the timers came due on the loop: held, they applied nothing
            assert d.pending() == 2 and ran == []
        assert d.wait_idle(30)
        assert sorted(ran) == ["xc", "y"] and d.superseded == 2
        d.touch("x", lambda: ran.append("late"))
        d.flush()  # an Enter: at once
        assert ran[-1] == "late" and d.pending() == 0
        d.close()
        assert not d.touch("x", lambda: ran.append("closed")) and d.wait_idle(30)
        assert "closed" not in ran
    finally:
        loop.call_soon_threadsafe(loop.stop)
        th.join(5)


# ---- 3. a finger seen through the object stays on its face


def test_raycast_near_takes_the_hit_by_the_finger_not_the_first():
    V, F, N = _box()
    o = np.array([0.2, -5.0, 0.1])
    d = np.array([0.0, 1.0, 0.0])  # through the front face (y = -1) and the back face (y = +1)
    assert raycast(o, d, V, F, N).point[1] == pytest.approx(-1.0)
    back = raycast_near(o, d, V, F, N, near=np.array([0.0, 1.0, 0.0]))
    assert back.hit and back.point == pytest.approx([0.2, 1.0, 0.1])
    np.testing.assert_allclose(back.normal, [0.0, -1.0, 0.0])
    # a pointer that jumped far from the finger takes the face under it
    jumped = raycast_near(o, d, V, F, N, near=np.array([-1.0, 1.0, -0.5]), jump=0.1)
    assert jumped.point[1] == pytest.approx(-1.0)
    assert not raycast_near(o, -d, V, F, N, near=np.zeros(3)).hit


def test_dragging_the_back_finger_of_the_pinch_keeps_it_on_the_back_face():
    """ex1-pinch: F0 is on the back face (y = +1), seen through the front and top faces."""
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        good = on_screen(s)
        cam = np.asarray(s.client.camera.position, dtype=float)
        f0 = good.scenario.fingers[0]
        assert f0.point == pytest.approx([0.0, 1.0, 0.0])
        sphere = good.pose.to_world(np.asarray(f0.point) - 0.055 * good.scenario.body.extent * np.asarray(f0.normal))
        drag_on_loop(planner, s, 0, "start", sphere)  # pressed on the sphere
        assert s.drag.grabbed[0]
        path = [np.array([0.1 * k, 1.0, 0.03 * k]) for k in range(1, 8)]  # along the back face
        for q in path:
            w = good.pose.to_world(q)
            o, d = _ray_in_object(good, cam, w)
            first = raycast(o, d, *_box())
            assert first.hit and first.point[1] < 0.99, "the pointer ray meets another face first"
            drag_on_loop(planner, s, 0, "update", w)
            assert s.wait_idle(60)
            np.testing.assert_allclose(s.state.data["fingers"][0]["point"], q, atol=1e-6)
        drag_on_loop(planner, s, 0, "end", good.pose.to_world(path[-1]))
        assert s.wait_idle(60)
        np.testing.assert_allclose(on_screen(s).scenario.fingers[0].normal, [0.0, -1.0, 0.0])
        c.close()


def _ray_in_object(good, cam, w):
    from app.state.raycast import to_object_frame

    return to_object_frame(cam, w, good.pose.rotation, good.pose.position)


# ---- 4. messages


def test_errors_stay_until_dismissed_and_every_message_is_logged():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.cone_edges, 1)  # refused, in words
        assert s.wait_idle(60)
        assert (
            "Scenario rejected" in s.notifier.messages.on_screen()
            or "Cannot apply this change" in s.notifier.messages.on_screen()
        )
        assert c.wait_for(lambda: any("Cone edges s: at least 3" in b for _, b in c.notifications), 5)
        log = s.panel.message_log.content
        assert "Cone edges s: at least 3" in log
        # an unstable plan: a standing note, withdrawn once the plan is stable again
        fire(s, s.panel.cone_edges, 6)
        fire(s, s.panel.finger_mu, 0.0)
        assert s.wait_idle(60)
        assert not on_screen(s).plan.stable
        assert "No stable mode" in s.notifier.messages.on_screen()
        fire(s, s.panel.finger_mu, 0.5)
        assert s.wait_idle(60)
        assert on_screen(s).plan.stable
        assert "No stable mode" not in s.notifier.messages.on_screen()
        assert "No stable mode" in s.panel.message_log.content  # still in the log
        c.close()


def test_a_rejected_upload_says_so_and_nothing_green():
    from viser import UploadedFile

    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.upload_scenario, UploadedFile("broken.json", b"{nope"))
        assert s.wait_idle(60)
        titles = [t for t, _ in s.notifications]
        assert "Scenario uploaded" not in titles and "Cannot apply this change" in titles
        fire(s, s.panel.upload_scenario, UploadedFile("push.json", (SCEN / "ex1-push.json").read_bytes()))
        assert s.wait_idle(60)
        assert [t for t, _ in s.notifications][-1] == "Scenario uploaded"
        c.close()


# ---- 5. title, framing, the combinations table


def test_a_mesh_upload_reframes_the_camera_and_names_the_mesh():
    import trimesh
    from viser import UploadedFile

    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        before = np.linalg.norm(np.asarray(s.client.camera.position) - np.asarray(s.client.camera.look_at))
        big = trimesh.creation.box(extents=(6.0, 6.0, 3.0))
        stl = big.export(file_type="stl")
        fire(s, s.panel.upload_mesh, UploadedFile("crate.stl", bytes(stl)))
        assert s.wait_idle(60)
        assert c.wait_for(
            lambda: (
                np.linalg.norm(np.asarray(s.client.camera.position) - np.asarray(s.client.camera.look_at))
                > 2.5 * before
            ),
            5,
        )
        assert "crate" in s.panel.title.content
        c.close()


def test_title_markdown_names_the_scenario():
    assert title_markdown("ex1-pinch") == "**graspless** — ex1-pinch"
    assert "mesh `a.stl`" in title_markdown("x*y", ("a.stl", 12)) and "*y" not in title_markdown("x*y")


def test_the_combinations_table_is_paginated_with_the_best_first():
    from app.state.planner_state import PlannerState

    pts = [(x, 1.0, z) for x in (-0.6, 0.0, 0.6) for z in (-0.2, 0.2)] + [(0.0, -1.0, 0.0), (0.5, -1.0, 0.1)]

    st = PlannerState(solver.load_scenario(PINCH).to_dict(), None, "eight")
    st.edit(lambda d: d.update(fingers=[{"point": list(p)} for p in pts]))
    solved = st.solve_now()
    plan = solved.plan
    assert len(plan.combinations) == 256
    every = combo_rows(solved, "all")
    assert len(every) == 256 and combo_rows(solved, "admissible") != every
    html = combinations_html(solved, "all", page=3)
    assert f'data-pages="{math.ceil(256 / ROWS_PER_PAGE)}"' in html and 'data-page="3"' in html
    assert html.count("<tr") <= ROWS_PER_PAGE + 2  # header, the best, one page
    if plan.best_index is not None:
        assert 'data-testid="best-row"' in html  # the best is in view on every page
    st.close()


def test_the_panel_table_follows_its_filter_and_page():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        p = s.panel
        fire(s, p.combo_filter, "all")
        assert 'data-rows="4"' in p.combinations.content  # 2 fingers: 4 combinations
        fire(s, p.combo_filter, "pruned")
        assert "pruned (superset" in p.combinations.content
        c.close()


# ---- 6. undo / redo and the preset switch


def test_undo_and_redo_step_through_edits_and_drags():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.env_mu, 0.3)
        assert s.wait_idle(60)
        fire(s, s.panel.mass, 2.0)
        assert s.wait_idle(60)
        assert s.history.dirty and s.history.can_undo
        fire(s, s.panel.undo)
        assert s.wait_idle(60)
        assert on_screen(s).scenario.body.mass == 1.0 and s.panel.mass.value == 1.0
        fire(s, s.panel.undo)
        assert s.wait_idle(60)
        assert on_screen(s).data["environment"]["floor"]["mu"] == pytest.approx(0.2)
        assert not s.history.dirty and not s.history.can_undo
        fire(s, s.panel.redo)
        fire(s, s.panel.redo)
        assert s.wait_idle(60)
        assert on_screen(s).scenario.body.mass == 2.0 and s.history.index == 2
        fire(s, s.panel.redo)  # nothing more: a note, no change
        assert s.wait_idle(60)
        assert s.notifications[-1][0] == "Nothing to redo"
        c.close()


def test_a_preset_switch_that_would_discard_edits_asks_first():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.mass, 2.0)
        assert s.wait_idle(60)
        asked: list[object] = []
        s.dialogs.confirm = lambda title, text, ok, on_ok: asked.append(on_ok)  # type: ignore[method-assign]
        fire(s, s.panel.preset, "ex1-push")
        assert s.wait_idle(60)
        assert len(asked) == 1 and s.state.name == "ex1-pinch" and s.panel.preset.value == "ex1-pinch"
        load = asked[0]
        assert callable(load)
        load()  # "Load ex1-push"
        assert s.wait_idle(60)
        assert s.state.name == "ex1-push" and not s.history.dirty
        fire(s, s.panel.preset, "ex1-pinch")  # nothing edited: no question
        assert s.wait_idle(60)
        assert len(asked) == 1 and s.state.name == "ex1-pinch"
        fire(s, s.panel.undo)  # the discarded edits come back
        fire(s, s.panel.undo)
        assert s.wait_idle(60)
        assert s.state.name == "ex1-pinch" and on_screen(s).scenario.body.mass == 2.0
        c.close()


def test_history_records_each_scenario_once():
    from app.state.planner_state import PlannerState

    st = PlannerState.from_file(PINCH)
    st.solve_now()
    h = History()
    assert h.record(entry_of(st, load=True)) and not h.record(entry_of(st))
    st.set_mass(3.0)
    st.solve_now()
    assert h.record(entry_of(st)) and h.dirty
    assert h.undo() is not None and not h.dirty and h.undo() is None
    st.close()


def test_the_scene_has_object_and_world_axes_and_a_grid_scale():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        nodes = s.view.retained.nodes
        for path in ("/object/axes", "/world/axes", "/world/axes/x", "/world/axes/y", "/world/axes/z", "/world/scale"):
            assert path in nodes, path
        assert "grid 0.5 m" in nodes["/world/scale"].values["text"]
        c.close()


def test_while_dragging_the_point_is_shown_and_cones_are_outlines():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        good = on_screen(s)
        nodes = s.view.retained.nodes
        assert "/object/fingers/1/cone" in nodes
        drag_on_loop(planner, s, 1, "start", good.pose.to_world(np.array([0.0, -1.0, 0.0])))
        drag_on_loop(planner, s, 1, "update", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        assert s.wait_idle(60)
        assert nodes["/object/drag_point"].values["text"] == "(0.3, -1, 0.1) m"
        assert "/object/fingers/1/cone" not in nodes and "/object/fingers/1/cone_edges" in nodes
        drag_on_loop(planner, s, 1, "end", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        assert s.wait_idle(60)
        assert "/object/drag_point" not in nodes and "/object/fingers/1/cone" in nodes
        props: Any = s.panel.finger_point._impl.props
        assert props.step == pytest.approx(0.001)  # 3 decimals, as the table
        c.close()


# ---- 7. help


def test_help_is_one_click_away():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.help)
        assert s.dialogs.help_modals == 1
        from app.web.help import HELP_MARKDOWN, page_extras_html

        assert "Stability z" in HELP_MARKDOWN and "Ctrl+Z" in HELP_MARKDOWN
        assert "onerror=" in page_extras_html() and '"' not in page_extras_html().split("onerror=")[1][1:-2]
        c.close()


def _pixels(cam, points):
    """Screen pixels of world points for a camera given by position, look_at, up and vertical fov."""
    pos, at = np.asarray(cam.position, float), np.asarray(cam.look_at, float)
    fwd = (at - pos) / np.linalg.norm(at - pos)
    right = np.cross(fwd, np.asarray(cam.up_direction, float))
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    f = 0.5 * cam.image_height / math.tan(0.5 * cam.fov)
    rel = np.asarray(points, float) - pos
    depth = rel @ fwd
    return np.stack(
        [f * (rel @ right) / depth + 0.5 * cam.image_width, f * (rel @ down) / depth + 0.5 * cam.image_height], axis=1
    )


@pytest.mark.parametrize("size", [(800, 600), (1400, 900)])
def test_the_view_frames_the_object_in_the_part_the_panel_leaves(size):
    from app.web.camera import PANEL_PX
    from tests.viser_client import DEFAULT_CAMERA, ViserWsClient

    with running_planner() as planner:
        c = ViserWsClient(planner.port, camera={**DEFAULT_CAMERA, "image_width": size[0], "image_height": size[1]})
        try:
            (s,) = planner.wait_for_session(1)
            assert s.wait_idle(60)
            fire(s, s.panel.reset_view)
            good = on_screen(s)
            px = _pixels(s.client.camera, good.pose.to_world(good.scenario.body.hull_vertices))
            free = size[0] - PANEL_PX
            print(
                f"\n{size}: object spans x {px[:, 0].min():.0f}..{px[:, 0].max():.0f} px "
                f"(free 0..{free}), y {px[:, 1].min():.0f}..{px[:, 1].max():.0f} px"
            )
            assert px[:, 0].min() > 0 and px[:, 0].max() < free, "the panel covers part of the object"
            assert px[:, 1].min() > 0 and px[:, 1].max() < size[1]
            assert px[:, 0].max() - px[:, 0].min() > 0.25 * free, "the object is tiny"
        finally:
            c.close()


def test_message_log_keeps_distinct_errors_and_replaces_standing_notes():
    from app.web.messages import MAX_ON_SCREEN, MessageLog

    class Note:
        def __init__(self, shown: list[Any], args: tuple[Any, ...], kw: dict[str, Any]) -> None:
            self.shown, self.args, self.kw = shown, args, kw
            shown.append(self)

        def remove(self) -> None:
            self.shown.remove(self)

    shown: list[Any] = []
    client = SimpleNamespace(add_notification=lambda *a, **k: Note(shown, a, k))
    log = MessageLog()
    log.show(client, "Cannot apply this change", "a", "red")
    log.show(client, "Cannot apply this change", "b", "red")  # another error: both stay
    assert [n.args[1] for n in shown] == ["a", "b"] and shown[0].kw["auto_close_seconds"] is None
    log.show(client, "No stable mode", "x", "yellow")
    log.show(client, "No stable mode", "y", "yellow")  # a standing note: replaced
    assert [n.args[1] for n in shown] == ["a", "b", "y"] and shown[-1].kw["auto_close_seconds"] > 0
    assert log.withdraw("No stable mode") == 1 and len(shown) == 2
    for k in range(10):
        log.show(client, "Drag failed", str(k), "red")
    assert len(shown) == MAX_ON_SCREEN and shown[-1].args[1] == "9"


def test_undo_while_a_value_is_being_typed_takes_the_typing_back_and_applies_none_of_it():
    """Ctrl+Z in a field (the page clicks Undo): the typed value not applied yet is dropped, the field put
    back, and nothing else is undone."""
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.gravity, 9.5)
        assert s.wait_idle(60) and on_screen(s).scenario.gravity == 9.5
        with s.inputs.held():
            type_value(s, s.panel.finger_mu, 0.8)  # still waiting for the input delay
            fire(s, s.panel.undo)
        assert s.wait_idle(60)
        assert on_screen(s).scenario.fingers[0].mu == 0.5, "a typed value was applied after the undo"
        assert on_screen(s).scenario.gravity == 9.5, "the undo took back more than the typing"
        assert s.panel.finger_mu.value == 0.5, "the field still shows the dropped value"
        fire(s, s.panel.undo)  # nothing typed now: the last edit is undone
        assert s.wait_idle(60) and on_screen(s).scenario.gravity == 9.8
        c.close()
