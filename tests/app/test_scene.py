"""The scene is drawn from the frozen plan (no browser: the nodes go to a server-side scene)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser

from app.state.planner_state import PlannerState
from app.state.solving import Solved
from app.web import view as V
from app.web.scene import SceneView
from app.web.view import Sizes
from solver import Mode
from solver.mechanics.contacts import ContactState

SCEN = Path(__file__).resolve().parents[2] / "assets" / "scenarios"


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def drawn(server: viser.ViserServer, name: str, edit: Any = None) -> tuple[SceneView, Solved, PlannerState]:
    st = PlannerState.from_file(SCEN / f"{name}.json")
    if edit is not None:
        edit(st)
    solved = st.solve_now()

    async def ignore(event: Any) -> None:
        del event

    v = SceneView(SimpleNamespace(scene=server.scene), lambda i: ignore)
    v.draw(solved)
    return v, solved, st


def node(v: SceneView, path: str) -> Any:
    n = v.retained.nodes.get(path)
    assert n is not None, f"{path} not drawn; drawn: {sorted(v.retained.nodes)}"
    return n


def test_pinch_scene_follows_the_plan(server):
    v, solved, _ = drawn(server, "ex1-pinch")
    plan = solved.plan
    assert plan.best.modes == (Mode.FORCE, Mode.POSITION)
    assert node(v, "/object/fingers/0/sphere").values["color"] == V.FORCE_COLOR
    assert node(v, "/object/fingers/1/sphere").values["color"] == V.POSITION_COLOR
    # the commanded force of the force finger: an arrow whose length is f_com / f_max of the full bar
    S = Sizes(solved.scenario.body.extent)
    pts = node(v, "/object/fingers/0/command").values["points"][0]
    f_com = plan.best.f_com[0]
    assert f_com is not None
    assert np.linalg.norm(pts[1] - pts[0]) == pytest.approx(S.command * f_com / 10.0, rel=1e-5)
    assert "/object/fingers/1/command" not in v.retained.nodes
    # four sliding floor contacts: their single edge c', no cone
    for k, c in enumerate(plan.model.env):
        assert c.state is ContactState.SLIDING
        edge = node(v, f"/object/contacts/{k}/edge").values["points"][0]
        d = (edge[1] - edge[0]) / np.linalg.norm(edge[1] - edge[0])
        np.testing.assert_allclose(d, c.edges[:, 0], atol=1e-6)
        assert f"/object/contacts/{k}/cone" not in v.retained.nodes
        # nominal force arrow along the plan's nominal force
        f = node(v, f"/object/contacts/{k}/force").values["points"][0]
        assert plan.nominal is not None
        np.testing.assert_allclose(
            (f[1] - f[0]) / np.linalg.norm(f[1] - f[0]),
            plan.nominal.env[k] / np.linalg.norm(plan.nominal.env[k]),
            atol=1e-5,
        )
    # the finger cones are the plan's cone edges
    verts = node(v, "/object/fingers/1/cone").values["vertices"]
    fc = plan.model.fingers[1]
    np.testing.assert_allclose(verts[0], fc.point, atol=1e-6)
    np.testing.assert_allclose((verts[1:] - fc.point) / S.cone, fc.edges.T, atol=1e-5)
    assert "/object/motion/linear" in v.retained.nodes
    assert "/object/com" in v.retained.nodes and "/object/gravity" in v.retained.nodes
    assert any(p.startswith("/object/mesh/") for p in v.retained.nodes)


def test_static_contacts_get_cones_and_rotations_an_axis(server):
    v, solved, _ = drawn(server, "ex2-pinch")
    for k, c in enumerate(solved.plan.model.env):
        assert c.state is ContactState.STATIC
        assert node(v, f"/object/contacts/{k}/cone").values["color"] == V.STATIC_COLOR
    assert "/object/motion/axis" in v.retained.nodes and "/object/motion/linear" not in v.retained.nodes


def test_dropped_contacts_are_faint(server):
    # tumble the flat box about one bottom edge: the contacts of the opposite edge lift off
    def tumble(st: PlannerState) -> None:
        from app.state.motion import floor_edges

        good = st.solve_now()
        st.set_tumble(floor_edges(good.scenario, good.pose)[0], 1, auto=True)

    v, solved, _ = drawn(server, "ex1-pinch", tumble)
    states = [c.state for c in solved.plan.model.env]
    assert ContactState.DROPPED in states
    for k, s in enumerate(states):
        if s is ContactState.DROPPED:
            n = node(v, f"/object/contacts/{k}/point")
            assert n.values["color"] == V.DROPPED_COLOR
            assert f"/object/contacts/{k}/cone" not in v.retained.nodes
            assert f"/object/contacts/{k}/edge" not in v.retained.nodes


def test_no_stable_mode_uses_the_third_colour_and_draws_no_forces(server):
    def crowd(st: PlannerState) -> None:
        st.edit(lambda d: d.update(fingers=[{"point": [x, 1, z]} for x in (-0.6, 0.6) for z in (-0.2, 0.2)]))

    v, solved, _ = drawn(server, "ex1-pinch", crowd)
    assert not solved.plan.stable
    for i in range(4):
        assert node(v, f"/object/fingers/{i}/sphere").values["color"] == V.UNSTABLE_COLOR
        assert f"/object/fingers/{i}/command" not in v.retained.nodes
        assert f"/object/fingers/{i}/force" not in v.retained.nodes


def test_redraw_updates_nodes_in_place_and_removes_stale_ones(server):
    v, _solved, st = drawn(server, "ex1-pinch")
    sphere = node(v, "/object/fingers/1/sphere").handle
    mesh_nodes = {p: n.handle for p, n in v.retained.nodes.items() if p.startswith("/object/mesh/")}
    created = v.retained.created
    st.move_finger(1, np.array([1.0, -0.5, 0.0]))
    v.draw(st.solve_now())
    assert node(v, "/object/fingers/1/sphere").handle is sphere  # same node, moved
    np.testing.assert_allclose(
        node(v, "/object/fingers/1/sphere").values["position"], [1.0 + Sizes(2.0).finger_radius, -0.5, 0.0], atol=1e-9
    )
    assert all(v.retained.nodes[p].handle is h for p, h in mesh_nodes.items())
    assert v.retained.created - created <= 3  # only what changed kind (e.g. a command arrow)
    # while finger 1 is dragged the redraw leaves its sphere where the pointer put it
    v.move_finger(1, np.array([1.0, -0.2, 0.1]), np.array([-1.0, 0.0, 0.0]))
    st.move_finger(0, np.array([0.2, 1.0, 0.0]))
    v.draw(st.solve_now(), dragging=1)
    np.testing.assert_allclose(
        node(v, "/object/fingers/1/sphere").values["position"], [1.0 + Sizes(2.0).finger_radius, -0.2, 0.1], atol=1e-6
    )
    # three fingers, then two: finger 2's nodes go
    st.add_finger()
    v.draw(st.solve_now())
    assert "/object/fingers/2/sphere" in v.retained.nodes
    st.remove_finger(2)
    v.draw(st.solve_now())
    assert not any(p.startswith("/object/fingers/2/") for p in v.retained.nodes)


def test_pose_puts_the_object_on_the_floor():
    for path in SCEN.glob("*.json"):
        st = PlannerState.from_file(path)
        solved = st.solve_now()
        world = solved.pose.to_world(solved.scenario.body.hull_vertices)
        assert float(world[:, 2].min()) == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(solved.pose.to_object(world), solved.scenario.body.hull_vertices, atol=1e-9)
        q = solved.pose.wxyz
        assert np.linalg.norm(q) == pytest.approx(1.0)
