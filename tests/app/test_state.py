"""The planner's per-browser state, without a browser: edits go through the solver and match it."""

from __future__ import annotations

import io
import json
import math
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import trimesh

import solver
from app.state.motion import classify_motion, floor_edges
from app.state.planner_state import PlannerState
from app.state.scenario_edits import MAX_FINGERS
from app.state.uploads import file_stem, preset_paths
from app.web.plan_html import combinations_html, legend_html, results_html
from app.web.worker import LatestOnly
from solver import Mode, ScenarioError
from tests.helpers import ROOT
from tests.schemas import validate

SCEN = ROOT / "assets" / "scenarios"


def state_of(name: str) -> PlannerState:
    st = PlannerState.from_file(SCEN / f"{name}.json")
    st.solve_now()
    return st


def direct(name: str, moves: dict[int, list[float]]) -> solver.Plan:
    sc = solver.load_scenario(SCEN / f"{name}.json")
    for i, p in moves.items():
        sc = sc.with_finger(i, np.array(p, dtype=float))
    return solver.plan(sc)


def same_plan(a: solver.Plan, b: solver.Plan) -> None:
    assert a.status == b.status
    assert a.best.modes == b.best.modes
    if b.best.stability is None:
        assert a.best.stability is None
    else:
        assert a.best.stability == pytest.approx(b.best.stability, rel=1e-9)
    for fa, fb in zip(a.best.f_com, b.best.f_com):
        assert (fa is None) == (fb is None)
        if fb is not None:
            assert fa == pytest.approx(fb, rel=1e-9)


def test_presets_are_every_scenario_file():
    assert set(preset_paths()) == {p.stem for p in SCEN.glob("*.json")}
    assert {"ex1-pinch", "ex1-push", "ex3-pinch-y"} <= set(preset_paths())


def test_moving_the_pinch_fingers_onto_the_back_face_gives_the_push_plan():
    st = state_of("ex1-pinch")
    first = st.good
    assert first is not None
    assert first.plan.best.modes == (Mode.FORCE, Mode.POSITION)
    assert first.plan.best.stability == pytest.approx(2.372, abs=5e-4)
    st.move_finger(0, np.array([1.0, 0.5, 0.0]))
    st.move_finger(1, np.array([1.0, -0.5, 0.0]))
    moved = st.solve_now()
    assert moved.plan.best.modes == (Mode.POSITION, Mode.POSITION)
    push = solver.plan(solver.load_scenario(SCEN / "ex1-push.json"))
    assert moved.plan.best.stability == pytest.approx(push.best.stability, rel=1e-9)
    same_plan(moved.plan, direct("ex1-pinch", {0: [1, 0.5, 0], 1: [1, -0.5, 0]}))
    # the fingers' normals come from their new face
    np.testing.assert_allclose(moved.scenario.fingers[0].normal, [-1.0, 0.0, 0.0])


def test_one_finger_onto_another_face_matches_a_direct_plan():
    st = state_of("ex1-pinch")
    st.move_finger(1, np.array([0.3, -0.2, 0.5]))  # from the front face onto the top
    same_plan(st.solve_now().plan, direct("ex1-pinch", {1: [0.3, -0.2, 0.5]}))


def test_a_drag_ray_lands_on_the_face_under_the_pointer_and_replans():
    st = state_of("ex1-pinch")
    good = st.good
    assert good is not None
    target_obj = np.array([1.0, -0.4, 0.1])
    target_w = good.pose.to_world(target_obj)
    camera_w = target_w + np.array([4.0, -1.0, 2.5])
    hit = st.drag_ray(1, camera_w, target_w + 0.3 * (target_w - camera_w))  # a point beyond, on the same ray
    assert hit.hit
    np.testing.assert_allclose(hit.point, target_obj, atol=1e-9)
    same_plan(st.solve_now().plan, direct("ex1-pinch", {1: [1.0, -0.4, 0.1]}))


def test_a_drag_ray_in_a_tilted_pose_uses_the_object_frame():
    st = state_of("ex2-pinch")  # tilted 30 degrees about y
    good = st.good
    assert good is not None
    target_obj = np.array([0.1, -0.5, 0.3])
    target_w = good.pose.to_world(target_obj)
    camera_w = target_w + good.pose.rotation @ np.array([0.3, -3.0, 0.4])
    hit = st.drag_ray(0, camera_w, target_w)
    assert hit.hit
    np.testing.assert_allclose(hit.point, target_obj, atol=1e-9)
    same_plan(st.solve_now().plan, direct("ex2-pinch", {0: list(target_obj)}))


def test_a_missing_ray_leaves_the_finger():
    st = state_of("ex1-pinch")
    v = st.version
    hit = st.drag_ray(0, np.array([10.0, 10.0, 10.0]), np.array([20.0, 10.0, 10.0]))
    assert not hit.hit and st.version == v


def test_a_point_on_an_edge_uses_the_hit_face_normal():
    st = state_of("ex1-pinch")
    st.move_finger(0, np.array([1.0, 0.3, 0.5]), normal_hint=np.array([0.0, 0.0, -1.0]))  # top/back edge
    solved = st.solve_now()
    np.testing.assert_allclose(solved.scenario.fingers[0].normal, [0.0, 0.0, -1.0])
    assert solved.data["fingers"][0]["normal"] == [0.0, 0.0, -1.0]
    # moving it again onto a face drops the explicit normal
    st.move_finger(0, np.array([0.5, 0.3, 0.5]))
    assert "normal" not in st.solve_now().data["fingers"][0]


def test_a_rejected_edit_keeps_the_last_good_state():
    st = state_of("ex1-pinch")
    good = st.good
    st.move_finger(0, np.array([0.0, 3.0, 0.0]))  # off the surface
    version, _data, _base, _hints, *_ = st.snapshot()
    with pytest.raises(ScenarioError) as exc:
        st.solve_current()
    assert exc.value.key == "fingers[0].point"
    assert st.revert(version)
    assert st.good is good
    assert st.data["fingers"][0]["point"] == [0.0, 1.0, 0.0]


def test_revert_does_not_undo_newer_edits():
    st = state_of("ex1-pinch")
    v = st.move_finger(0, np.array([0.0, 3.0, 0.0]))
    st.set_env_mu(0.3)
    assert not st.revert(v)


def test_a_motion_into_the_floor_is_rejected_by_the_solver():
    st = state_of("ex1-pinch")
    st.set_slide((0.0, 0.0, -1.0))
    with pytest.raises(ScenarioError) as exc:
        st.solve_current()
    assert exc.value.key == "motion"


def test_parameters_change_the_plan_as_the_solver_says():
    st = state_of("ex1-pinch")
    st.set_env_mu(0.4)
    st.set_finger_defaults(mu=0.7, f_max=20.0)
    st.set_model(cone_edges=8)
    st.set_mass(2.0)
    st.set_tilt((0.0, 1.0, 0.0), 10.0)
    solved = st.solve_now()
    d = solver.load_scenario(SCEN / "ex1-pinch.json").to_dict()
    d["environment"]["floor"]["mu"] = 0.4
    d["finger_defaults"] = {"mu": 0.7, "f_max": 20.0}
    for f in d["fingers"]:
        f.pop("mu"), f.pop("f_max")
    d["model"]["cone_edges"] = 8
    d["object"]["mass"] = 2.0
    d["pose"]["rotation"] = {"axis": [0.0, 1.0, 0.0], "angle_deg": 10.0}
    same_plan(solved.plan, solver.plan(solver.load_scenario(d)))
    assert solved.scenario.fingers[0].mu == 0.7 and solved.scenario.fingers[1].f_max == 20.0


def test_tumbling_about_a_floor_edge_reproduces_example_2():
    st = state_of("ex2-pinch")
    good = st.good
    assert good is not None
    edges = floor_edges(good.scenario, good.pose)
    mv = classify_motion(good.scenario, good.pose, edges)
    assert mv.kind == "tumble" and mv.edge >= 0
    st.set_still()
    st.solve_now()
    st.set_tumble(edges[mv.edge], mv.sense)
    again = st.solve_now()
    np.testing.assert_allclose(again.scenario.angular, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(again.scenario.about, [0.5, 0.0, -1.0], atol=1e-12)
    same_plan(again.plan, good.plan)


def test_slide_is_given_in_the_world_frame():
    st = state_of("ex2-pinch")
    st.set_slide((-1.0, 0.0, 0.0))
    solved = st.solve_now()
    np.testing.assert_allclose(solved.pose.rotation @ solved.scenario.linear, [-1.0, 0.0, 0.0], atol=1e-6)
    mv = classify_motion(solved.scenario, solved.pose, floor_edges(solved.scenario, solved.pose))
    assert mv.kind == "slide"
    np.testing.assert_allclose(mv.slide_world, (-1.0, 0.0, 0.0), atol=1e-6)


def test_box_resize_and_shape_change_carry_the_fingers():
    st = state_of("ex1-pinch")
    st.set_shape({"box": [3.0, 4.0, 1.0]})
    solved = st.solve_now()
    np.testing.assert_allclose(solved.scenario.fingers[0].point, [0.0, 2.0, 0.0])
    np.testing.assert_allclose(solved.scenario.fingers[1].point, [0.0, -2.0, 0.0])
    st.set_shape({"pyramid": {"base": [2.0, 2.0], "height": 2.0}})
    pyr = st.solve_now()
    for f in pyr.scenario.fingers:  # on the pyramid's side faces
        assert abs(float(f.normal[2])) < 1.0
    st.set_shape({"pyramid": {"base": [4.0, 4.0], "height": 2.0}})
    big = st.solve_now()
    np.testing.assert_allclose(big.scenario.fingers[0].point[:2], 2.0 * pyr.scenario.fingers[0].point[:2], atol=1e-5)


def test_add_and_remove_fingers_within_limits():
    st = state_of("ex1-pinch")
    st.add_finger()
    three = st.solve_now()
    assert three.scenario.n == 3
    p = three.scenario.fingers[2].point
    assert min(np.linalg.norm(p - f.point) for f in three.scenario.fingers[:2]) > 0.5
    assert float(three.scenario.fingers[2].normal @ np.array([0.0, 0.0, 1.0])) < 0.99  # not under the box
    while len(st.data["fingers"]) < MAX_FINGERS:
        st.add_finger()
    full = st.solve_now()
    assert full.scenario.n == MAX_FINGERS
    with pytest.raises(ScenarioError):
        st.add_finger()
    st.remove_finger(0)
    assert st.solve_now().scenario.n == MAX_FINGERS - 1
    for _ in range(MAX_FINGERS - 3):
        st.remove_finger(0)
    with pytest.raises(ScenarioError):
        st.remove_finger(0)


def test_upload_scenario_and_its_errors(tmp_path):
    st = state_of("ex1-pinch")
    good = st.good
    text = (SCEN / "ex3-pinch-x.json").read_bytes()
    st.upload_scenario("my pyramid.json", text)
    solved = st.solve_now()
    assert solved.name == "my_pyramid"
    assert solved.plan.best.stability == pytest.approx(3.9635, abs=5e-4)
    with pytest.raises(ScenarioError):
        st.upload_scenario("bad.json", b"{not json")
    with pytest.raises(ScenarioError):
        st.upload_scenario("bad.json", b'{"format": "graspless-scenario/1"}')
    assert st.good is not good  # the upload replaced it; failed uploads did not
    bad_mesh = json.loads(text)
    bad_mesh["object"]["shape"] = {"mesh": "../../../../etc/hostname"}
    with pytest.raises(ScenarioError) as exc:
        st.upload_scenario("escape.json", json.dumps(bad_mesh).encode())
    assert exc.value.key == "object.shape.mesh"
    bad_mesh["object"]["shape"] = {"mesh": str(SCEN / "ex1-push.json")}
    with pytest.raises(ScenarioError):
        st.upload_scenario("absolute.json", json.dumps(bad_mesh).encode())


def test_upload_scenario_accepts_a_plan_file():
    st = state_of("ex1-pinch")
    plan_text = solver.plan(solver.load_scenario(SCEN / "ex1-push.json")).to_json().encode()
    st.upload_scenario("ex1-push.plan.json", plan_text)
    assert st.solve_now().name == "ex1-push"


@pytest.mark.parametrize("ext", ["stl", "obj", "ply"])
def test_upload_mesh_becomes_the_object(ext):
    st = state_of("ex1-pinch")
    mesh = trimesh.creation.box(extents=[2.0, 2.0, 1.0])
    buf = io.BytesIO()
    mesh.export(buf, file_type=ext)
    st.upload_mesh(f"part.{ext}", buf.getvalue())
    solved = st.solve_now()
    assert "mesh" in solved.data["object"]["shape"]
    same_plan(solved.plan, direct("ex1-pinch", {}))
    _name, content = st.scenario_file()
    saved = json.loads(content)
    assert "vertices" in saved["object"]["shape"]  # self-contained download
    same_plan(solver.plan(solver.load_scenario(saved)), solved.plan)
    pname, pcontent = st.plan_file()
    assert pname == "ex1-pinch.plan.json"
    solver.read_plan(json.loads(pcontent))
    validate(json.loads(pcontent), "plan")
    validate(saved, "scenario")


def test_upload_mesh_rejects_other_files():
    st = state_of("ex1-pinch")
    with pytest.raises(ScenarioError):
        st.upload_mesh("notes.txt", b"hello")
    with pytest.raises(ScenarioError):
        st.upload_mesh("broken.stl", b"solid x\nfacet nonsense\n")
    open_mesh = trimesh.creation.box()
    open_mesh.faces = open_mesh.faces[:-2]
    buf = io.BytesIO()
    open_mesh.export(buf, file_type="stl")
    before = st.snapshot()
    with pytest.raises(ScenarioError) as exc:
        st.upload_mesh("open.stl", buf.getvalue())
    assert "closed" in exc.value.reason
    assert st.snapshot()[1:] == before[1:]  # nothing changed


def test_downloads_are_the_plan_and_the_scenario_on_screen():
    st = state_of("ex1-pinch")
    name, content = st.plan_file()
    assert name == "ex1-pinch.plan.json"
    plan = solver.read_plan(json.loads(content))
    validate(plan.to_dict(), "plan")
    assert plan.best.modes == (solver.Mode.FORCE, solver.Mode.POSITION)
    sname, scontent = st.scenario_file()
    validate(json.loads(scontent), "scenario")
    assert sname == "ex1-pinch.json"
    assert solver.load_scenario(json.loads(scontent)).n == 2


def test_file_stem():
    assert file_stem("ex1-pinch.json") == "ex1-pinch"
    assert file_stem("a b.plan.json") == "a_b"
    assert file_stem("../../x.json") == "x"
    assert file_stem("....json") == "scenario"


def test_panel_html_shows_the_plan_and_no_stable_reason():
    st = state_of("ex1-pinch")
    good = st.good
    assert good is not None
    html = results_html(good)
    assert 'data-testid="stability"' in html and ">2.372<" in html
    assert ">force<" in html and ">position<" in html
    assert "pruned (superset" in combinations_html(good, "all")
    assert "pruned (superset" not in combinations_html(good)  # the default page lists the admissible ones
    assert "position" in legend_html()
    st.edit(lambda d: d.update(fingers=[{"point": [x, 1, z]} for x in (-0.6, 0.6) for z in (-0.2, 0.2)]))
    bad = st.solve_now()
    assert not bad.plan.stable
    html = results_html(bad)
    assert "no stable mode" in html and 'data-testid="reason"' in html


def test_latest_only_coalesces_and_always_runs_the_last():
    ran: list[int] = []
    started, gate = threading.Event(), threading.Event()

    def job(x: int) -> None:
        if x == 0:
            started.set()
            gate.wait(60)
        ran.append(x)

    with ThreadPoolExecutor(2) as ex:
        w: LatestOnly[int] = LatestOnly(ex, job)
        w.submit(0)
        assert started.wait(60), "job 0 never started"  # running: the next ones must wait and coalesce
        for i in range(1, 50):
            w.submit(i)
        gate.set()
        assert w.wait_idle(60)
    assert ran == [0, 49]
    assert w.coalesced == 48


def test_latest_only_survives_a_failing_job():
    calls: list[int] = []

    def job(x: int) -> None:
        calls.append(x)
        if x == 1:
            raise RuntimeError("boom")

    with ThreadPoolExecutor(1) as ex:
        w: LatestOnly[int] = LatestOnly(ex, job)
        w.submit(1)
        assert w.wait_idle(60)
        w.submit(2)
        assert w.wait_idle(60)
    assert calls == [1, 2]


def test_percentile_helper():
    from app.web.metrics import percentile

    assert math.isnan(percentile([], 95))
    assert percentile([1.0, 2.0, 3.0], 50) == 2.0


def test_tumble_picks_the_sense_the_solver_accepts():
    st = state_of("ex1-pinch")  # a flat box: tumbling about a bottom edge must lift the opposite side
    good = st.good
    assert good is not None
    edges = floor_edges(good.scenario, good.pose)
    assert len(edges) == 4
    for e in edges:
        for sense in (1, -1):
            st.set_tumble(e, sense, auto=True)
            solved = st.solve_now()  # never "pushes into the environment"
            assert np.linalg.norm(solved.scenario.angular) == pytest.approx(1.0)
    ok = 0
    for sense in (1, -1):
        st.set_tumble(edges[0], sense)
        try:
            st.solve_now()
            ok += 1
        except ScenarioError as exc:
            assert exc.key == "motion"
    assert ok == 1


def test_a_tumble_follows_the_new_shape():
    st = state_of("ex2-pinch")
    st.set_shape({"box": [1.0, 1.0, 3.0]})
    solved = st.solve_now()
    edges = floor_edges(solved.scenario, solved.pose)
    mv = classify_motion(solved.scenario, solved.pose, edges)
    assert mv.kind == "tumble"
    np.testing.assert_allclose(solved.scenario.about, [0.5, 0.0, -1.5], atol=1e-9)
    assert solved.plan.model.env  # the floor edge is still the pivot
