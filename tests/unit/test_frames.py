"""Frames: moments about the centre of mass whatever the shape's coordinates; pose; mesh shapes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import solver
from tests.helpers import STRICT, asset


def test_offset_mesh_coordinates_give_the_same_plan() -> None:
    """The pinch cuboid given as a vertex/face mesh shifted by (5, -2, 3): same plan."""
    ref = solver.plan(solver.load_scenario(asset("ex1-pinch")), tol=STRICT)
    shift = np.array([5.0, -2.0, 3.0])
    box = trimesh.creation.box(extents=[2, 2, 1])
    d = asset("ex1-pinch")
    d["object"]["shape"] = {"vertices": (box.vertices + shift).tolist(), "faces": box.faces.tolist()}
    for f in d["fingers"]:
        f["point"] = (np.array(f["point"]) + shift).tolist()
    sc = solver.load_scenario(d)
    assert sc.body.com == pytest.approx(shift)
    p = solver.plan(sc, tol=STRICT)
    assert p.best.modes == ref.best.modes
    assert p.best.stability == pytest.approx(ref.best.stability, rel=1e-9)
    assert p.best.f_com[0] == pytest.approx(ref.best.f_com[0], rel=1e-9)


def test_pose_rotation_about_vertical_changes_nothing() -> None:
    """Turning the object about world z (gravity's axis) leaves every answer unchanged."""
    ref = solver.plan(solver.load_scenario(asset("ex1-pinch")), tol=STRICT)
    d = asset("ex1-pinch")
    d["pose"] = {"rotation": {"axis": [0, 0, 1], "angle_deg": 37.0}}
    p = solver.plan(solver.load_scenario(d), tol=STRICT)
    assert p.best.modes == ref.best.modes
    assert p.best.stability == pytest.approx(ref.best.stability, rel=1e-7)


def test_mesh_file_is_read(tmp_path) -> None:
    box = trimesh.creation.box(extents=[2, 2, 1])
    box.export(tmp_path / "box.stl")
    d = asset("ex1-pinch")
    d["object"]["shape"] = {"mesh": "box.stl"}
    (tmp_path / "s.json").write_text(__import__("json").dumps(d))
    p = solver.plan(solver.load_scenario(tmp_path / "s.json"), tol=STRICT)
    ref = solver.plan(solver.load_scenario(asset("ex1-pinch")), tol=STRICT)
    assert p.best.stability == pytest.approx(ref.best.stability, rel=1e-9)


def test_explicit_contacts_equal_floor() -> None:
    """The floor's four corner contacts given explicitly: the same plan."""
    ref = solver.plan(solver.load_scenario(asset("ex1-pinch")), tol=STRICT)
    d = asset("ex1-pinch")
    d["environment"] = {
        "contacts": [{"point": [x, y, -0.5], "normal": [0, 0, 1], "mu": 0.2} for x in (-1, 1) for y in (-1, 1)]
    }
    p = solver.plan(solver.load_scenario(d), tol=STRICT)
    assert p.best.modes == ref.best.modes
    assert p.best.stability == pytest.approx(ref.best.stability, rel=1e-9)


def test_identity_scaling_and_phase_options() -> None:
    d = asset("ex1-pinch")
    d["model"]["scaling"] = "identity"
    p = solver.plan(solver.load_scenario(d), tol=STRICT)
    assert np.allclose(p.model.R_half, np.eye(6))
    assert p.stable
    d["model"]["cone_phase_deg"] = 30.0
    q = solver.plan(solver.load_scenario(d), tol=STRICT)
    assert q.best.stability != pytest.approx(p.best.stability, rel=1e-6)  # the phase is part of the model


def test_body_cache_sees_a_changed_mesh_file(tmp_path) -> None:
    """Bodies are reused between loads (a drag), but a rewritten mesh file is read again."""
    import json
    import os

    d = asset("ex1-pinch")
    d["object"]["shape"] = {"mesh": "box.stl"}
    (tmp_path / "s.json").write_text(json.dumps(d))
    trimesh.creation.box(extents=[2, 2, 1]).export(tmp_path / "box.stl")
    a = solver.load_scenario(tmp_path / "s.json")
    b = solver.load_scenario(tmp_path / "s.json")
    assert a.body is b.body  # reused
    trimesh.creation.box(extents=[2, 2, 1.5]).export(tmp_path / "box.stl")
    st = (tmp_path / "box.stl").stat()
    os.utime(tmp_path / "box.stl", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    c = solver.load_scenario(tmp_path / "s.json")
    assert c.body is not a.body and c.body.volume == pytest.approx(6.0)
    assert solver.load_scenario(tmp_path / "s.json").body is c.body  # and cached again
