"""``object.shape.mesh`` is read only from the scenario's folder or assets/, and the shipped mesh preset works."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

import solver
from solver import ScenarioError
from solver.io import scenario as scn
from tests.helpers import ROOT, SCENARIOS, STRICT, asset

WEDGE = ROOT / "assets" / "meshes" / "wedge.stl"


def load_wedge() -> trimesh.Trimesh:
    mesh = trimesh.load(WEDGE, force="mesh")
    assert isinstance(mesh, trimesh.Trimesh)
    return mesh


def wedge_scenario(mesh: str) -> dict[str, Any]:
    d = asset("mesh-wedge")
    d["object"]["shape"] = {"mesh": mesh}
    return d


def expect(data: Any, words: str, **kw: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(data, **kw)
    assert info.value.key == "object.shape.mesh", str(info.value)
    assert words in info.value.reason, str(info.value)
    return info.value


@pytest.fixture
def folders(tmp_path: Path) -> tuple[Path, Path]:
    """``inside/`` (the scenario's folder, with wedge.stl) and ``outside/`` (with secret.stl) side by side."""
    inside, outside = tmp_path / "inside", tmp_path / "outside"
    inside.mkdir()
    outside.mkdir()
    shutil.copy(WEDGE, inside / "wedge.stl")
    shutil.copy(WEDGE, outside / "secret.stl")
    return inside, outside


def test_relative_path_inside_the_folder_loads(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    (inside / "sub").mkdir()
    for rel in ("wedge.stl", "./wedge.stl", "sub/../wedge.stl"):
        sc = solver.load_scenario(wedge_scenario(rel), base_dir=inside)
        assert sc.body.volume == pytest.approx(2.0)
    path = inside / "s.json"
    path.write_text(json.dumps(wedge_scenario("wedge.stl")))
    assert solver.load_scenario(path).body.volume == pytest.approx(2.0)  # relative to the file's folder


def test_absolute_path_refused(folders: tuple[Path, Path]) -> None:
    inside, outside = folders
    for rel in (
        str(outside / "secret.stl"),
        str(inside / "wedge.stl"),
        "/etc/passwd",
        "\\\\server\\share\\x.stl",
        "C:\\mesh.stl",
    ):
        expect(wedge_scenario(rel), "absolute", base_dir=inside)


def test_dotdot_escape_refused(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    for rel in ("../outside/secret.stl", "../../../../../../etc/passwd", "sub/../../outside/secret.stl"):
        expect(wedge_scenario(rel), "leaves the scenario's folder", base_dir=inside)


def test_symlink_leading_out_refused(folders: tuple[Path, Path]) -> None:
    inside, outside = folders
    (inside / "link.stl").symlink_to(outside / "secret.stl")
    expect(wedge_scenario("link.stl"), "leaves", base_dir=inside)
    (inside / "dir").symlink_to(outside, target_is_directory=True)
    expect(wedge_scenario("dir/secret.stl"), "leaves", base_dir=inside)
    (inside / "good.stl").symlink_to(inside / "wedge.stl")  # a link that stays inside is fine
    assert solver.load_scenario(wedge_scenario("good.stl"), base_dir=inside).body.volume == pytest.approx(2.0)


def test_symlink_loop_is_an_error(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    (inside / "a.stl").symlink_to(inside / "b.stl")
    (inside / "b.stl").symlink_to(inside / "a.stl")
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(wedge_scenario("a.stl"), base_dir=inside)
    assert info.value.key == "object.shape.mesh"


def test_missing_file_is_named(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    err = expect(wedge_scenario("nowhere/shape.stl"), "not found", base_dir=inside)
    assert "nowhere/shape.stl" in err.reason


def test_too_large_file_is_named(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    with (inside / "huge.stl").open("wb") as f:
        f.truncate(scn.MAX_FILE_BYTES + 1)  # sparse
    err = expect(wedge_scenario("huge.stl"), "MAX_FILE_BYTES", base_dir=inside)
    assert "huge.stl" in err.reason and str(scn.MAX_FILE_BYTES + 1) in err.reason


def test_not_a_regular_file(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    expect(wedge_scenario("."), "not a regular file", base_dir=inside)
    os.mkfifo(inside / "pipe.stl")  # reading it would block: it is refused before
    expect(wedge_scenario("pipe.stl"), "not a regular file", base_dir=inside)
    expect(wedge_scenario("we\0dge.stl"), "NUL", base_dir=inside)
    expect(wedge_scenario(""), "non-empty", base_dir=inside)
    with pytest.raises(ScenarioError) as info:
        solver.load_scenario(wedge_scenario("x" * 5000 + ".stl"), base_dir=inside)  # name too long for the OS
    assert info.value.key == "object.shape.mesh"


def test_garbage_mesh_file(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    (inside / "junk.stl").write_bytes(b"solid nothing\nthis is not an stl\n")
    (inside / "junk.xyz").write_bytes(b"\x00\x01\x02")
    sheet = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    data = sheet.export(file_type="stl")
    assert isinstance(data, bytes)
    (inside / "open.stl").write_bytes(data)
    for name in ("junk.stl", "junk.xyz", "open.stl"):
        with pytest.raises(ScenarioError) as info:
            solver.load_scenario(wedge_scenario(name), base_dir=inside)
        assert info.value.key.startswith("object.shape"), str(info.value)


def test_dict_with_base_dir_reads_nothing_else(folders: tuple[Path, Path]) -> None:
    """A scenario given as a dict (the web planner's uploads) reads meshes only under its base_dir or assets/."""
    inside, outside = folders
    for rel in ("../outside/secret.stl", str(outside / "secret.stl"), "../inside/../outside/secret.stl"):
        with pytest.raises(ScenarioError) as info:
            solver.load_scenario(wedge_scenario(rel), base_dir=inside)
        assert info.value.key == "object.shape.mesh"
    # The scenario JSON itself, the test files, the repository: all outside.
    for rel in (
        os.path.relpath(ROOT / "pyproject.toml", inside),
        os.path.relpath(ROOT / "solver" / "scenario.py", inside),
    ):
        expect(wedge_scenario(rel), "leaves", base_dir=inside)


def test_assets_are_allowed_from_anywhere(folders: tuple[Path, Path]) -> None:
    inside, _ = folders
    rel = os.path.relpath(WEDGE, inside)
    assert rel.startswith("..")
    assert solver.load_scenario(wedge_scenario(rel), base_dir=inside).body.volume == pytest.approx(2.0)


def test_assets_folder_from_the_environment(tmp_path: Path) -> None:
    """GRASPLESS_ASSETS names the assets folder (a non-editable install has none beside the package)."""
    copy = tmp_path / "my-assets"
    shutil.copytree(ROOT / "assets", copy)
    code = (
        "import json, sys, solver, solver.io.scenario as s\n"
        "print(s.ASSETS_DIR)\n"
        "p = solver.plan(solver.load_scenario(sys.argv[1]))\n"
        "print(p.status.value)\n"
        "try:\n"
        "    solver.load_scenario(sys.argv[2])\n"
        "    print('loaded')\n"
        "except solver.ScenarioError as e:\n"
        "    print(e.key, '|', e.reason)\n"
    )
    env = {**os.environ, "GRASPLESS_ASSETS": str(copy), "PYTHONPATH": str(ROOT)}
    r = subprocess.run(
        [sys.executable, "-c", code, str(copy / "scenarios" / "mesh-wedge.json"), str(SCENARIOS / "mesh-wedge.json")],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert Path(lines[0]) == copy.resolve()
    assert lines[1] == "stable"
    # the checkout's own assets/ is no longer the assets folder: its scenario may not reach ../meshes
    assert lines[2].startswith("object.shape.mesh | ") and "leaves" in lines[2]


# ------------------------------------------------------------------ the shipped mesh and its preset


def test_shipped_wedge_is_small_and_closed() -> None:
    assert WEDGE.stat().st_size < 1000
    mesh = load_wedge()
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume == pytest.approx(2.0)
    np.testing.assert_allclose(mesh.bounds, [[-1, -1, 0], [1, 1, 1]])


def test_mesh_preset_solves_to_a_stable_plan() -> None:
    sc = solver.load_scenario(SCENARIOS / "mesh-wedge.json")
    p = solver.plan(sc, tol=STRICT)
    assert p.stable and p.best.stability is not None and p.best.stability > 1.0
    assert [m.value for m in p.best.modes] == ["force", "position"]
    full = solver.plan(sc, tol=STRICT, exhaustive=True)
    assert full.best.modes == p.best.modes and full.best.stability == pytest.approx(p.best.stability, rel=1e-6)
    # the same wedge given inline as vertices and faces plans the same
    inline = asset("mesh-wedge")
    mesh = load_wedge()
    inline["object"]["shape"] = {
        "vertices": np.asarray(mesh.vertices).tolist(),
        "faces": np.asarray(mesh.faces).tolist(),
    }
    q = solver.plan(solver.load_scenario(inline), tol=STRICT)
    assert q.best.modes == p.best.modes and q.best.stability == pytest.approx(p.best.stability, rel=1e-9)
