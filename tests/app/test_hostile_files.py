"""Hostile scenario files through the CLI and an upload: keys a shape does not use, every array counted,
strings that are not Unicode text.  Each ends in a refusal naming the key, and nothing is written.
"""

from __future__ import annotations

import json

import pytest

import solver
from app.cli.main import main
from app.state.planner_state import PlannerState
from solver import ScenarioError
from solver.io.value_count import MESH_ARRAY_VALUES, check_values_outside_mesh
from tests.helpers import ROOT

PINCH = ROOT / "assets" / "scenarios" / "ex1-pinch.json"
PYRAMID = ROOT / "assets" / "scenarios" / "ex3-pinch-x.json"


def pinch() -> dict:
    return json.loads(PINCH.read_text())


def _solve_refused(tmp_path, capsys, d: dict, key: str) -> str:
    src = tmp_path / "in.json"
    src.write_text(json.dumps(d))
    out = tmp_path / "out"
    out.mkdir()
    assert main(["solve", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f": {key}: " in err, err
    assert "Traceback" not in err
    assert not list(out.iterdir()), "a refused scenario wrote a file"
    return err


# ---- a shape's unused keys, and the cap on every array


@pytest.mark.parametrize(
    "shape, key",
    [
        ({"box": [2, 2, 1], "faces": [0] * 200_000}, "object.shape.faces"),
        ({"box": [2, 2, 1], "vertices_extra": [[0, 0, 0]]}, "object.shape.vertices_extra"),
        ({"pyramid": {"base": [1, 1], "height": 1, "apex": [0] * 1000}}, "object.shape.pyramid.apex"),
        ({"mesh": "../meshes/wedge.stl", "faces": [[0, 1, 2]]}, "object.shape.faces"),
    ],
)
def test_a_key_the_shape_does_not_use_is_refused_by_name(tmp_path, capsys, shape, key):
    d = pinch()
    d["object"]["shape"] = shape
    err = _solve_refused(tmp_path, capsys, d, key)
    assert "does not use this key" in err and "takes only" in err


def test_a_key_that_is_no_name_is_refused_on_the_shape():
    d = pinch()
    d["object"]["shape"]["a key"] = 1
    with pytest.raises(ScenarioError) as exc:
        solver.load_scenario(d)
    assert exc.value.key == "object.shape" and "'a key'" in exc.value.reason


def test_faces_beside_a_box_count_against_the_cap():
    """Only a vertex shape has mesh arrays; a box's ``faces`` is counted as any other value."""
    d = pinch()
    d["object"]["shape"]["faces"] = [0] * 40_000
    with pytest.raises(ScenarioError) as exc:
        check_values_outside_mesh(d)
    assert exc.value.key == "object.shape.faces"


def test_the_mesh_arrays_are_counted_against_their_own_bounds():
    d = pinch()
    d["object"]["shape"] = {"vertices": [[0.0, 0.0, 0.0]] * 10, "faces": [[0, 1, 2]] * 10}
    check_values_outside_mesh(d)
    cap = MESH_ARRAY_VALUES["object.shape.vertices"]
    d["object"]["shape"]["vertices"] = [[0.0, 0.0, 0.0, [0] * cap]]
    with pytest.raises(ScenarioError) as exc:
        check_values_outside_mesh(d)
    assert exc.value.key == "object.shape.vertices" and "rows of three numbers" in exc.value.reason


def test_a_box_with_faces_is_refused_in_an_upload(tmp_path):
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    st.solve_now()
    d = pinch()
    d["object"]["shape"]["faces"] = [0] * 200_000
    with pytest.raises(ScenarioError) as exc:
        st.upload_scenario("big.json", json.dumps(d).encode())
    assert exc.value.key == "object.shape.faces"


def test_the_plan_carries_no_more_than_the_scenario(tmp_path):
    sc = solver.load_scenario(PYRAMID)
    shape = solver.plan(sc).to_dict()["scenario"]["object"]["shape"]
    assert set(shape) == {"pyramid"} and set(shape["pyramid"]) == {"base", "height"}


# ---- strings that are not Unicode text


@pytest.mark.parametrize(
    "where, key",
    [("name", "name"), ("finger", "fingers[0].label"), ("key", "fingers[0]")],
)
def test_a_lone_surrogate_is_refused_and_nothing_is_written(tmp_path, capsys, where, key):
    d = pinch()
    if where == "name":
        d["name"] = "\ud800 x"
    elif where == "finger":
        d["fingers"][0]["label"] = "a\udfff"
    else:
        d["fingers"][0]["\ud800"] = 1
    err = _solve_refused(tmp_path, capsys, d, key)
    assert "lone surrogate" in err


def test_a_lone_surrogate_in_an_upload_is_refused(tmp_path):
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    st.solve_now()
    d = pinch()
    d["name"] = "\ud800 x"
    with pytest.raises(ScenarioError) as exc:
        st.upload_scenario("s.json", json.dumps(d).encode())
    assert exc.value.key == "name"


def test_unicode_names_still_solve(tmp_path):
    d = pinch()
    d["name"] = "Würfel 🎲 x"
    src = tmp_path / "u.json"
    src.write_text(json.dumps(d, ensure_ascii=False), encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    assert main(["solve", str(src), "-o", str(out)]) == 0
    assert json.loads((out / "u.plan.json").read_text(encoding="utf-8"))["scenario"]["name"] == d["name"]
