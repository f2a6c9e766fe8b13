"""Issue 15, items 10 and 13, pinned through the CLI and the planner state.

10: values outside the mesh arrays are capped (``solver.io.value_count``), in the CLI and in an upload;
    unknown keys are shared between edits, never deep-copied.  13: only STL, OBJ and PLY meshes are read
    (an archive is never decompressed); a file name that is not UTF-8 is a clear error and nothing is
    written; plan files honour the umask.
"""

from __future__ import annotations

import bz2
import gzip
import io
import json
import os
import tarfile
import zipfile

import pytest
import trimesh

from app.cli.common import atomic_write
from app.cli.main import main
from app.state.planner_state import PlannerState
from solver import ScenarioError
from solver.io.value_count import MAX_VALUES_OUTSIDE_MESH, check_values_outside_mesh
from tests.helpers import ROOT

PINCH = ROOT / "assets" / "scenarios" / "ex1-pinch.json"


def pinch() -> dict:
    return json.loads(PINCH.read_text())


# ---- 10: the cap on values outside the mesh arrays


def test_the_cap_counts_everything_but_the_mesh_arrays():
    d = pinch()
    check_values_outside_mesh(d)
    d["object"]["shape"] = {
        "vertices": [[0.0, 0.0, 0.0]] * (2 * MAX_VALUES_OUTSIDE_MESH),
        "faces": [[0, 1, 2]] * MAX_VALUES_OUTSIDE_MESH,
    }
    check_values_outside_mesh(d)  # the mesh arrays have limits of their own
    for where in ("junk", "fingers", "object.shape.extra"):
        d = pinch()
        filler: list[list[object]] = [[]] * MAX_VALUES_OUTSIDE_MESH
        if where == "junk":
            d["junk"] = filler
        elif where == "fingers":
            d["fingers"][0]["junk"] = filler
        else:
            d["object"]["shape"]["extra"] = filler
        with pytest.raises(ScenarioError) as exc:
            check_values_outside_mesh(d)
        assert exc.value.key == where and "MAX_VALUES_OUTSIDE_MESH" in exc.value.reason


@pytest.mark.parametrize(
    "count, key, words", [(100_000, "junk", "MAX_VALUES_OUTSIDE_MESH"), (700_000, "file", "MAX_CONTAINERS")]
)
def test_the_cli_refuses_many_empty_lists_under_an_unknown_key(tmp_path, capsys, count, key, words):
    """100k: parsed, then refused by the cap; 700k (the issue's 2 MiB upload): refused before parsing."""
    d = pinch()
    d["junk"] = [[]] * count
    src = tmp_path / "junk.json"
    src.write_text(json.dumps(d))
    out = tmp_path / "out"
    out.mkdir()
    assert main(["solve", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{key}: " in err and words in err, err
    assert not list(out.iterdir())


@pytest.mark.parametrize("count, key", [(100_000, "junk"), (700_000, "file")])
def test_an_upload_with_many_empty_lists_is_refused(tmp_path, count, key):
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    st.solve_now()
    d = pinch()
    d["junk"] = [[]] * count
    with pytest.raises(ScenarioError) as exc:
        st.upload_scenario("junk.json", json.dumps(d).encode())
    assert exc.value.key == key


def test_the_bound_before_parsing_admits_the_largest_mesh():
    from solver.io.value_count import MAX_CONTAINERS, check_containers_before_parsing

    check_containers_before_parsing(b"[]" * (MAX_CONTAINERS // 2))
    check_containers_before_parsing("{}" * MAX_CONTAINERS)
    with pytest.raises(ScenarioError) as exc:
        check_containers_before_parsing(b"[" * (MAX_CONTAINERS + 1))
    assert exc.value.key == "file" and "MAX_CONTAINERS" in exc.value.reason


def test_unknown_keys_are_shared_not_copied_by_edits_and_solves(tmp_path):
    d = pinch()
    d["notes"] = {"by": "test", "values": list(range(1000))}
    src = tmp_path / "notes.json"
    src.write_text(json.dumps(d))
    st = PlannerState.from_file(src, upload_dir=tmp_path / "up")
    st.solve_now()
    notes = st.data["notes"]
    st.set_mass(2.0)
    assert st.data["notes"] is notes and st.snapshot()[1]["notes"] is notes
    st.solve_now()
    assert st.data["notes"] is notes and st.good is not None and st.good.data["notes"] is notes
    assert st.data["notes"] == d["notes"]  # and carried into the plan
    assert json.loads(st.plan_file()[1])["scenario"]["notes"] == d["notes"]


# ---- 13: mesh types, file names, the umask


def stl_bytes() -> bytes:
    buf = io.BytesIO()
    trimesh.creation.box((1.0, 1.0, 1.0)).export(buf, file_type="stl")
    return buf.getvalue()


def archive(kind: str, content: bytes) -> bytes:
    if kind == "bz2":
        return bz2.compress(content)
    if kind == "gz":
        return gzip.compress(content)
    buf = io.BytesIO()
    if kind == "zip":
        with zipfile.ZipFile(buf, "w") as z:
            z.writestr("box.stl", content)
    else:
        with tarfile.open(fileobj=buf, mode="w:gz") as t:
            info = tarfile.TarInfo("box.stl")
            info.size = len(content)
            t.addfile(info, io.BytesIO(content))
    return buf.getvalue()


@pytest.mark.parametrize(
    "name, kind", [("box.stl.bz2", "bz2"), ("box.zip", "zip"), ("box.tar.gz", "tar"), ("box.stl.gz", "gz")]
)
def test_a_compressed_mesh_is_refused_not_unpacked(tmp_path, capsys, name, kind):
    (tmp_path / name).write_bytes(archive(kind, stl_bytes()))
    d = pinch()
    d["object"]["shape"] = {"mesh": name}
    d["fingers"] = [{"point": [-0.5, 0.0, 0.0]}, {"point": [0.5, 0.0, 0.0]}]
    src = tmp_path / "s.json"
    src.write_text(json.dumps(d))
    out = tmp_path / "out"
    out.mkdir()
    assert main(["solve", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "object.shape.mesh" in err and "not a mesh type" in err, err
    assert not list(out.iterdir())


def test_a_plain_stl_mesh_still_solves(tmp_path):
    (tmp_path / "box.stl").write_bytes(stl_bytes())
    d = pinch()
    d["object"]["shape"] = {"mesh": "box.stl"}
    d["fingers"] = [{"point": [-0.5, 0.0, 0.0]}, {"point": [0.5, 0.0, 0.0]}]
    src = tmp_path / "s.json"
    src.write_text(json.dumps(d))
    assert main(["solve", "-q", str(src), "-o", str(tmp_path / "s.plan.json")]) == 0
    assert (tmp_path / "s.plan.json").is_file()


def test_a_file_name_that_is_not_utf8_is_an_error_and_nothing_is_written(tmp_path, capsys):
    folder = os.fsencode(tmp_path)
    bad = os.path.join(folder, b"a\xff.json")
    with open(bad, "wb") as f:
        f.write(PINCH.read_bytes())
    name = os.fsdecode(bad)
    assert "\udcff" in name  # Python hands the byte over as a lone surrogate
    out = tmp_path / "out"
    out.mkdir()
    assert main(["solve", name, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not valid UTF-8" in err and "\\udcff" in err
    assert not list(out.iterdir())
    assert main(["solve", str(PINCH), "-o", str(out / "b\udcff.plan.json")]) == 2
    assert not list(out.iterdir())


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664), (0o027, 0o640)])
def test_plan_files_honour_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        atomic_write(tmp_path / "a.json", "{}\n")
        assert main(["solve", "-q", str(PINCH), "-o", str(tmp_path / "p.plan.json")]) == 0
    finally:
        os.umask(old)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == mode
    assert (tmp_path / "p.plan.json").stat().st_mode & 0o777 == mode


def test_the_cap_is_far_below_the_total_limit():
    from solver.io.scenario import MAX_VALUES

    assert MAX_VALUES_OUTSIDE_MESH * 100 < MAX_VALUES
