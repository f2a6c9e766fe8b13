"""Keys a scenario file holds that this version does not know: listed by path, never refused."""

from __future__ import annotations

import json
from typing import Any

import pytest

import solver
from solver.io.known_keys import KNOWN_KEYS, skipped_keys_text, unknown_keys
from tests.helpers import ROOT

PINCH = ROOT / "assets" / "scenarios" / "ex1-pinch.json"
SCHEMA = ROOT / "docs" / "schemas" / "scenario.schema.json"


def pinch() -> dict[str, Any]:
    return json.loads(PINCH.read_text())


def _schema_rows(node: Any, path: str, rows: dict[str, frozenset[str]]) -> None:
    """Every object of the schema with its properties, by path (``[]`` for a list's elements)."""
    if not isinstance(node, dict):
        return
    if "properties" in node and not path.startswith("object.shape"):
        rows[path] = frozenset(node["properties"])
        for key, sub in node["properties"].items():
            _schema_rows(sub, f"{path}.{key}" if path else key, rows)
    for key in ("oneOf", "anyOf", "allOf"):
        for sub in node.get(key, []):
            _schema_rows(sub, path, rows)
    if isinstance(node.get("items"), dict):
        _schema_rows(node["items"], f"{path}[]", rows)


def test_the_table_is_the_schemas():
    rows: dict[str, frozenset[str]] = {}
    _schema_rows(json.loads(SCHEMA.read_text()), "", rows)
    assert rows == KNOWN_KEYS


def test_no_preset_holds_a_key_this_version_does_not_know():
    presets = sorted((ROOT / "assets" / "scenarios").glob("*.json"))
    assert presets
    for path in presets:
        assert solver.load_scenario(path).unknown_keys == (), path.name


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda d: d["pose"].update({"axis": [0, 1, 0], "angle_deg": 30}), ("pose.axis", "pose.angle_deg")),
        (lambda d: d["pose"]["rotation"].update({"angle": 30}), ("pose.rotation.angle",)),
        (lambda d: d["fingers"][1].update({"force": 3.0}), ("fingers[1].force",)),
        (lambda d: d.update({"comment": "by hand"}), ("comment",)),
        (lambda d: d["model"].update({"cone_edge": 8}), ("model.cone_edge",)),
    ],
)
def test_a_misspelt_key_is_named_by_its_path_and_the_file_still_loads(change, expected):
    d = pinch()
    d.setdefault("pose", {"rotation": {"axis": [0, 0, 1], "angle_deg": 0}})
    d.setdefault("model", {})
    change(d)
    assert unknown_keys(d) == expected
    sc = solver.load_scenario(d)  # skipped, not refused: the format grows by optional keys
    assert sc.unknown_keys == expected


def test_an_environment_contact_and_the_floor_are_walked():
    d = pinch()
    d["environment"] = {"floor": {"mu": 0.5, "friction": 1}, "contacts": [{"point": [0, 0, 0], "mu": 1, "n": 2}]}
    assert unknown_keys(d) == ("environment.floor.friction", "environment.contacts[0].n")


def test_the_words_name_the_keys_and_count_the_rest():
    keys = [f"k{i}" for i in range(11)]
    text = skipped_keys_text(keys)
    assert "k0, k1" in text and "k7" in text and "k8" not in text and "and 3 more" in text
    assert "misspelt" in text
