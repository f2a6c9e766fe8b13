"""The presets by name: ``solver.preset`` / ``solver.presets`` and the CLI's bare names, from any folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import solver
from app.cli.main import main
from solver.io import paths
from tests.helpers import ROOT


def test_presets_are_the_assets_folders_files() -> None:
    scenarios = solver.presets()
    assert list(scenarios) == sorted(p.stem for p in (ROOT / "assets" / "scenarios").glob("*.json"))
    assert {"ex1-pinch", "mesh-wedge"} <= set(scenarios)
    assert list(solver.presets("sweep")) == ["ex1-pinch-slide", "ex2-tumble"]
    assert list(solver.presets("mesh")) == ["wedge.stl"]
    assert (
        solver.preset("ex1-pinch") == solver.preset("ex1-pinch.json") == paths.ASSETS_DIR / "scenarios/ex1-pinch.json"
    )


@pytest.mark.parametrize(("name", "kind"), [("ex1-pinhc", "scenario"), ("ex1-pinch", "sweep"), (3, "scenario")])
def test_an_unknown_preset_names_the_presets(name: object, kind: str) -> None:
    with pytest.raises(solver.ScenarioError) as e:
        solver.preset(name, kind)  # type: ignore[arg-type]
    assert e.value.key == "preset" and "ex" in e.value.reason


def test_an_unknown_kind_is_named() -> None:
    with pytest.raises(solver.ScenarioError) as e:
        solver.presets("meshes")
    assert e.value.key == "kind"


def test_the_cli_takes_a_preset_by_name_from_any_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["solve", "ex1-pinch", "-q", "-o", "p.json"]) == 0
    plan = json.loads((tmp_path / "p.json").read_text())
    assert plan["best"]["modes"] == ["force", "position"]
    assert plan["scenario"]["name"] == json.loads(solver.preset("ex1-pinch").read_text())["name"]
    assert main(["solve", "ex1-pinhc", "-q"]) == 2
    assert "ex1-pinhc" in capsys.readouterr().err


def test_a_file_of_a_presets_name_wins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A bare name is a preset only when no such file is here."""
    monkeypatch.chdir(tmp_path)
    mine = json.loads(solver.preset("ex1-push").read_text())
    (tmp_path / "ex1-pinch").write_text(json.dumps(mine))
    assert main(["solve", "ex1-pinch", "-q", "-o", "p.json"]) == 0
    assert json.loads((tmp_path / "p.json").read_text())["best"]["modes"] == ["position", "position"]
