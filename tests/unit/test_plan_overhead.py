"""What a plan reuses from the plans before it: the environment's part of the model, the finger contacts and columns.

Each is kept by what it is computed from, so a scenario that differs in any of those gets its own.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import solver
from solver.mechanics.model import build_model

SCENARIOS = Path(__file__).resolve().parents[2] / "assets" / "scenarios"


def _pinch() -> solver.Scenario:
    return solver.load_scenario(SCENARIOS / "ex1-pinch.json")


def test_a_moved_finger_keeps_the_environment_and_the_other_finger() -> None:
    sc = _pinch()
    moved = sc.with_finger(0, sc.fingers[0].point + np.array([0.0, 0.0, 0.001]))
    a, b = build_model(sc), build_model(moved)
    assert a.W_env is b.W_env and a.G_env is b.G_env and a.env is b.env
    assert a.fingers[1] is b.fingers[1]
    assert a.fingers[0] is not b.fingers[0]
    assert not a.G_env.flags.writeable and not a.fingers[1].edges.flags.writeable


def test_a_tilted_scenario_plans_the_contacts_its_reading_classified() -> None:
    from solver.mechanics.contacts import env_contacts

    data = solver.load_scenario(SCENARIOS / "ex2-pinch.json").to_dict()
    data["pose"]["rotation"]["angle_deg"] = 37.0  # a pose no other test plans
    sc = solver.load_scenario(data, base_dir=SCENARIOS)
    assert build_model(sc).env is env_contacts(sc)


def test_another_motion_gets_its_own_environment() -> None:
    sc = _pinch()
    data = sc.to_dict()
    data["motion"] = {"linear": [0.0, 1.0, 0.0]}
    other = solver.load_scenario(data, base_dir=sc.base_dir)
    a, b = build_model(sc), build_model(other)
    assert a.env is not b.env
    assert [c.state for c in b.env] == [c.state for c in solver.mechanics.contacts.env_contacts(other)]


def test_the_kept_parts_are_those_built_from_scratch() -> None:
    from solver.mechanics import contacts, model

    sc = _pinch()
    kept = build_model(sc)
    model._ENVIRONMENTS.clear()
    contacts._ENV.clear()
    contacts._FINGERS.clear()
    model._FINGER_PARTS.clear()
    fresh = build_model(sc)
    moved = sc.with_finger(1, sc.fingers[1].point + np.array([0.0, 0.0, 0.001]))
    based = build_model(moved, base=fresh)
    model._FINGER_PARTS.clear()
    for a, b in ((kept, fresh), (based, build_model(moved))):
        for name in ("W_env", "C_env", "G_env", "Q_known", "W_rob", "C_rob", "N_rob", "G_rob", "R_half_G"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
        assert a.rob_edges_normal.tobytes() == b.rob_edges_normal.tobytes()


def test_a_symmetry_maps_the_sphere_vertices_once_per_axis_map() -> None:
    from solver.exact.shared_block import prepared
    from solver.exact.symmetry import candidates, verify

    sc = solver.load_scenario(SCENARIOS / "ex2-pinch.json")
    found = []
    for _ in range(2):
        m = build_model(sc)
        prep = prepared(m)
        (c,) = candidates(m)
        sym = verify(m, prep.P, prep.d, c)
        assert sym is not None
        found.append(sym)
    a, b = found
    assert a.vertices is b.vertices and not a.vertices.flags.writeable
    # T l_j is the vertex l_vertices[j]: the axis map permutes and signs the vertices' coordinates
    from solver.exact.symmetry import _stacked

    _, _, perm, sign = _stacked()
    l = build_model(sc).l
    assert np.array_equal(l[:, perm[c.index]] * sign[c.index], l[a.vertices])


def test_a_kept_contact_does_not_follow_its_callers_arrays() -> None:
    from solver.io.scenario import Finger
    from solver.mechanics.contacts import finger_contact

    point, normal = np.array([0.123, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])
    first = finger_contact(Finger(point, normal, 0.5, 10.0), 6, 0.0)
    point[0] = 0.456  # the caller reuses its array for another finger
    again = finger_contact(Finger(np.array([0.123, 0.0, 0.0]), normal.copy(), 0.5, 10.0), 6, 0.0)
    assert again is first and again.point[0] == 0.123 and not again.point.flags.writeable
