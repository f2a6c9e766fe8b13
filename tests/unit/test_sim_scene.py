"""The MuJoCo scene is the scenario's, exactly: geometry, mass, centre of mass, inertia, pose, friction, fingertips;
and what MuJoCo cannot represent is refused naming the key."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

import solver
from solver.modes import Mode
from solver.sim.mjcf import compile_model, model_xml, physics_of
from solver.sim.scene import Scene, scene_of
from tests.helpers import SCENARIOS, asset, box_scenario

P, F = Mode.POSITION, Mode.FORCE


def model_of(data: dict, modes: tuple[Mode, ...]) -> tuple[solver.Scenario, Scene, mujoco.MjModel, mujoco.MjData]:
    scenario = solver.load_scenario(data)
    scene = scene_of(scenario)
    model = compile_model(model_xml(scene, modes, physics_of(scene)))
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    return scenario, scene, model, d


def world_inertia(model: mujoco.MjModel, d: mujoco.MjData, body: int) -> np.ndarray:
    """The body's inertia about its centre of mass, in its own (object) frame, from MuJoCo's principal axes."""
    flat = np.zeros(9)
    mujoco.mju_quat2Mat(flat, model.body_iquat[body])
    R = flat.reshape(3, 3)
    return R @ np.diag(model.body_inertia[body]) @ R.T


def test_a_box_has_the_scenarios_mass_inertia_pose_and_friction() -> None:
    data = box_scenario([2, 2, 1], [[0, 1, 0], [0, -1, 0]], mu_env=0.3, mu=0.7)
    data["object"]["mass"] = 2.5
    data["object"]["inertia"] = [[1.0, 0.1, 0.0], [0.1, 1.2, 0.05], [0.0, 0.05, 0.9]]  # given, not the box's own
    scenario, scene, model, d = model_of(data, (F, P))
    body = model.body("object").id
    assert model.body_mass[body] == pytest.approx(2.5)
    np.testing.assert_allclose(world_inertia(model, d, body), data["object"]["inertia"], atol=1e-9)
    np.testing.assert_allclose(model.body_ipos[body], scenario.body.com, atol=1e-12)
    geom = model.geom("object").id
    assert model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(model.geom_size[geom], [1.0, 1.0, 0.5])
    assert d.xpos[body][2] == pytest.approx(0.5)  # resting on the floor z = 0
    names = [
        {model.geom(int(model.pair_geom1[k])).name, model.geom(int(model.pair_geom2[k])).name}
        for k in range(model.npair)
    ]
    frictions = {"".join(sorted(pair - {"object"})): model.pair_friction[k][0] for k, pair in enumerate(names)}
    assert frictions == pytest.approx({"floor": 0.3, "tip0": 0.7, "tip1": 0.7})
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert model.opt.gravity[2] == pytest.approx(-9.8)
    r = physics_of(scene).tip_radius
    tip = d.site_xpos[model.site("tip0").id]
    gap = np.linalg.norm(tip - np.array([0.0, 1.0, 0.5])) - r  # the fingertip starts just off its point
    assert 0.0 < gap <= 2e-3


def test_a_tilted_pyramid_and_a_mesh_keep_their_vertices_where_the_scenario_puts_them() -> None:
    for name in ("ex3-pinch-x", "mesh-wedge", "ex2-pinch"):
        scenario = solver.load_scenario(SCENARIOS / f"{name}.json")
        scene = scene_of(scenario)
        model = compile_model(model_xml(scene, (F, P), physics_of(scene)))
        d = mujoco.MjData(model)
        mujoco.mj_forward(model, d)
        body = model.body("object").id
        R = d.xmat[body].reshape(3, 3)
        np.testing.assert_allclose(R, scenario.rotation, atol=1e-9)
        hull_world = scenario.body.hull_vertices @ R.T + d.xpos[body]
        assert hull_world[:, 2].min() == pytest.approx(0.0, abs=1e-9)  # on the floor
        geom = model.geom("object").id
        if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.geom_dataid[geom]
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            V = model.mesh_vert[start : start + count] @ d.geom_xmat[geom].reshape(3, 3).T + d.geom_xpos[geom]
            far = max(float(np.min(np.linalg.norm(hull_world - v, axis=1))) for v in V)
            assert far < 1e-6  # float32 vertices
        assert model.body_mass[body] == pytest.approx(scenario.body.mass)
        np.testing.assert_allclose(world_inertia(model, d, body), scenario.body.inertia, atol=1e-9)


def l_shape(finger: list[float]) -> dict:
    """An L-shaped prism (a concave mesh) with one finger."""
    outline = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
    vertices = [[x, y, z] for z in (0.0, 1.0) for x, y in outline]
    faces = []
    for i in range(6):
        j = (i + 1) % 6
        faces += [[i, j, 6 + j], [i, 6 + j, 6 + i]]
    faces += [[0, 2, 1], [0, 3, 2], [0, 5, 3], [3, 5, 4]]
    faces += [[6, 7, 8], [6, 8, 9], [6, 9, 11], [9, 10, 11]]
    return {
        "format": "graspless-scenario/1",
        "object": {"shape": {"vertices": vertices, "faces": faces}, "mass": 1.0},
        "environment": {"floor": {"mu": 0.2}},
        "motion": {},
        "fingers": [{"point": finger}],
    }


def test_a_fingertip_in_a_concave_part_of_a_mesh_is_refused_naming_it() -> None:
    on_hull = solver.load_scenario(l_shape([0.5, 0.0, 0.5]))
    scene_of(on_hull)  # the outer face: fine
    inside = solver.load_scenario(l_shape([1.5, 1.0, 0.5]))  # the inner corner's face
    with pytest.raises(solver.ScenarioError) as err:
        scene_of(inside)
    assert err.value.key == "fingers[0].point" and "convex hull" in err.value.reason


def test_an_inertia_no_rigid_body_has_is_refused_naming_it() -> None:
    data = box_scenario([2, 2, 1], [[0, 1, 0]])
    data["object"]["inertia"] = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 1.0]]  # 0.1 + 0.1 < 1: no body has it
    with pytest.raises(solver.ScenarioError) as err:
        scene_of(solver.load_scenario(data))
    assert err.value.key == "object.inertia" and "A + B >= C" in err.value.reason


def walls(points: list[list[float]]) -> dict:
    data = box_scenario([2, 2, 1], [[1, 0, 0]], linear=[0, 0, 0])
    data["environment"] = {"contacts": [{"point": p, "normal": [0, 0, 1], "mu": 0.3} for p in points]}
    return data


def test_explicit_contacts_become_planes_only_where_the_hull_rests_on_them() -> None:
    corners = [[x, y, -0.5] for x in (-1, 1) for y in (-1, 1)]
    scene = scene_of(solver.load_scenario(walls(corners)))
    assert len(scene.planes) == 1 and scene.planes[0].mu == 0.3
    with pytest.raises(solver.ScenarioError) as err:
        scene_of(solver.load_scenario(walls(corners[:3])))  # the plane would touch the fourth corner too
    assert err.value.key == "environment.contacts[0]" and "list them all" in err.value.reason
    with pytest.raises(solver.ScenarioError) as err:
        scene_of(solver.load_scenario(walls([*corners, [0, 0, -0.5]])))  # a point inside the bottom face
    assert err.value.key == "environment.contacts[4].point"


def test_a_fingertip_that_would_pass_through_the_floor_is_refused() -> None:
    data = box_scenario([2, 2, 1], [[1, 0, -0.495]])
    with pytest.raises(solver.ScenarioError) as err:
        scene_of(solver.load_scenario(data))
    assert err.value.key == "fingers[0].point" and "floor" in err.value.reason


def test_the_scene_is_picklable_for_the_executors_workers() -> None:
    import pickle

    scene = scene_of(solver.load_scenario(asset("ex1-pinch")))
    again = pickle.loads(pickle.dumps(scene))
    np.testing.assert_array_equal(again.hull, scene.hull)
    assert copy.deepcopy(scene).scales == scene.scales
