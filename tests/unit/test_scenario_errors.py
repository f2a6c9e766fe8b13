"""Bad input: the project's own error naming the key and the reason."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pytest

import solver
from solver import ScenarioError
from tests.helpers import asset, box_scenario


def pinch() -> dict[str, Any]:
    return asset("ex1-pinch")


def expect(data: dict[str, Any], key: str, words: str, **kw: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(data, **kw)
    assert info.value.key == key, str(info.value)
    assert words in info.value.reason, str(info.value)
    assert str(info.value).startswith(f"{key}: ")
    return info.value


def test_finger_off_surface() -> None:
    d = pinch()
    d["fingers"][1]["point"] = [0, -1.31, 0]
    err = expect(d, "fingers[1].point", "off the object's surface")
    assert "0.31 m" in err.reason


def test_finger_inside_object_is_off_surface() -> None:
    d = pinch()
    d["fingers"][0]["point"] = [0, 0.5, 0]
    expect(d, "fingers[0].point", "off the object's surface")


def test_finger_on_edge_needs_normal() -> None:
    d = pinch()
    d["fingers"][0]["point"] = [1, 1, 0]
    expect(d, "fingers[0].normal", "edge")
    d["fingers"][0]["normal"] = [-0.7071067811865476, -0.7071067811865476, 0]
    sc = solver.load_scenario(d)
    assert sc.fingers[0].normal == pytest.approx([-(2**-0.5), -(2**-0.5), 0])


def test_typed_decimals_accepted() -> None:
    d = box_scenario([2, 2, 1], [[0.3333, 1.0004, 0.1], [0, -1, 0]])
    sc = solver.load_scenario(d)
    assert sc.fingers[0].normal == pytest.approx([0, -1, 0])


@pytest.mark.parametrize(
    "path,value,key,words",
    [
        (("environment", "floor", "mu"), -0.1, "environment.floor.mu", ">= 0"),
        (("finger_defaults", "mu"), -1, "finger_defaults.mu", ">= 0"),
        (("finger_defaults", "f_max"), 0, "finger_defaults.f_max", "> 0"),
        (("finger_defaults", "f_max"), -3.0, "finger_defaults.f_max", "> 0"),
        (("gravity",), math.nan, "gravity", "finite"),
        (("gravity",), math.inf, "gravity", "finite"),
        (("object", "mass"), 0.0, "object.mass", "> 0"),
        (("object", "mass"), "heavy", "object.mass", "number"),
        (("format",), "graspless-scenario/2", "format", "graspless-scenario/1"),
        (("model", "cone_edges"), 2, "model.cone_edges", "integer"),
        (("model", "scaling"), "mass", "model.scaling", "inertia"),
        (("model", "sphere"), "paper-12", "model.sphere", "paper-76"),
        (("motion", "linear"), [1, 0], "motion.linear", "3 numbers"),
        (("object", "shape", "box"), [2, 0, 1], "object.shape.box", "> 0"),
    ],
)
def test_bad_values(path: tuple[str, ...], value: Any, key: str, words: str) -> None:
    d = pinch()
    node = d
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    expect(d, key, words)


def test_per_finger_values() -> None:
    d = pinch()
    d["fingers"][1]["mu"] = -0.5
    expect(d, "fingers[1].mu", ">= 0")
    d = pinch()
    d["fingers"][0]["f_max"] = 0
    expect(d, "fingers[0].f_max", "> 0")
    d = pinch()
    d["fingers"][0]["point"] = [0, math.nan, 0]
    expect(d, "fingers[0].point[1]", "finite")


def test_nan_in_json_text_refused(tmp_path: Path) -> None:
    p = tmp_path / "s.json"
    p.write_text('{"format": "graspless-scenario/1", "gravity": NaN}')
    expect_file = pytest.raises(ScenarioError)
    with expect_file as info:
        solver.load_scenario(p)
    assert info.value.key == "file" and "NaN" in info.value.reason


def test_motion_into_floor() -> None:
    d = pinch()
    d["motion"] = {"linear": [-1, 0, -0.5]}
    expect(d, "motion", "pushes into the environment")


def test_lift_drops_floor_contacts() -> None:
    d = pinch()
    d["motion"] = {"linear": [0, 0, 1]}
    model = solver.build_model(solver.load_scenario(d))
    assert {c.state.value for c in model.env} == {"dropped"}


def test_open_mesh() -> None:
    d = pinch()
    import trimesh

    cube = trimesh.creation.box(extents=[2, 2, 1])
    d["object"]["shape"] = {"vertices": cube.vertices.tolist(), "faces": cube.faces[:-1].tolist()}
    expect(d, "object.shape", "not closed")


def test_zero_volume_mesh() -> None:
    d = pinch()
    d["object"]["shape"] = {
        "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]],
        "faces": [[0, 1, 2], [1, 3, 2], [0, 2, 1], [1, 2, 3]],
    }
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(d)
    assert info.value.key.startswith("object.shape")


def test_bad_face_index() -> None:
    d = pinch()
    d["object"]["shape"] = {
        "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
        "faces": [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 7]],
    }
    expect(d, "object.shape.faces[3]", "index 7")


def test_missing_mesh_file(tmp_path: Path) -> None:
    d = pinch()
    d["object"]["shape"] = {"mesh": "nowhere.stl"}
    expect(d, "object.shape.mesh", "not found", base_dir=tmp_path)


def test_mesh_path_escape(tmp_path: Path) -> None:
    d = pinch()
    d["object"]["shape"] = {"mesh": "../../etc/passwd"}
    expect(d, "object.shape.mesh", "leaves", base_dir=tmp_path)
    d["object"]["shape"] = {"mesh": "/etc/passwd"}
    expect(d, "object.shape.mesh", "absolute", base_dir=tmp_path)


def test_required_keys() -> None:
    for key in ("object", "fingers"):
        d = pinch()
        del d[key]
        expect(d, key, "required")
    d = pinch()
    del d["fingers"][0]["point"]
    expect(d, "fingers[0].point", "required")
    d = pinch()
    d["environment"] = {}
    expect(d, "environment", "exactly one")


def test_input_not_mutated() -> None:
    d = pinch()
    before = copy.deepcopy(d)
    solver.load_scenario(d)
    assert d == before


def test_defaults_filled_in() -> None:
    d = box_scenario([2, 2, 1], [[0, 1, 0], [0, -1, 0]])
    out = solver.load_scenario(d).to_dict()
    assert out["gravity"] == 9.8
    assert out["model"] == {"cone_edges": 6, "cone_phase_deg": 0.0, "sphere": "paper-76", "scaling": "inertia"}
    assert out["fingers"][0]["mu"] == 0.5 and out["fingers"][0]["f_max"] == 10.0
    assert out["motion"]["about"] == [0.0, 0.0, 0.0]


def test_lp_size_is_bounded() -> None:
    """1000 static contacts x 128 cone edges would make problem (5) ~10M columns: refused up front."""
    d = pinch()
    d["motion"] = {}
    d["model"]["cone_edges"] = 128
    d["environment"] = {
        "contacts": [{"point": [x, y, -0.5], "normal": [0, 0, 1], "mu": 0.2} for x in (-1, 1) for y in (-1, 1)] * 5
    }
    expect(d, "model.cone_edges", "MAX_BLOCK_COLUMNS = 2048")
