"""The JSON Schemas of docs/schemas/ against the files graspless reads and writes.

Every file in assets/ (by its ``format``), every plan ``solver.plan`` gives for
the paper's seven scenarios and the mesh one, plans of generated scenarios, and
the examples in docs/guide/file-formats.md follow their schema; documents with a
required key missing or a known key of the wrong type do not; unknown keys are
allowed, as every reader ignores them.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings

import solver
from tests.helpers import ROOT, SCENARIOS, asset, box_scenario, plan_of
from tests.schemas import SCHEMAS, errors, validate, validator
from tests.strategies import scenarios

KINDS = [
    "scenario",
    "plan",
    "sweep",
    "schedule",
    "map",
    "placement",
    "batch-summary",
    "task",
    "manipulation",
    "simulation",
]
#: The ``format`` string of each file format (the batch summary's lines have none).
FORMATS = {f"graspless-{k}/1": k for k in KINDS if k != "batch-summary"}
DOC = ROOT / "docs" / "guide" / "file-formats.md"
PAPER = ["ex1-push", "ex1-pinch", "ex1-drag", "ex2-pinch", "ex2-top-side", "ex3-pinch-x", "ex3-pinch-y"]


def kind_of(doc: dict[str, Any]) -> str:
    """The schema a document follows: by its ``format``, or a batch summary line."""
    if "format" in doc:
        return FORMATS[doc["format"]]
    assert {"name", "kind", "status"} <= set(doc), f"neither a format nor a summary line: {sorted(doc)}"
    return "batch-summary"


def test_the_schemas_are_draft_2020_12_with_their_ids() -> None:
    assert sorted(p.name for p in SCHEMAS.glob("*.schema.json")) == sorted(f"{k}.schema.json" for k in KINDS)
    for kind in KINDS:
        schema = json.loads((SCHEMAS / f"{kind}.schema.json").read_text())
        assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        assert schema["$id"] == f"urn:graspless:schema:{kind}"
        assert schema["type"] == "object" and schema["required"], kind
        validator(kind)  # checks the schema itself against the draft's meta-schema


# ------------------------------------------------------------------ files that exist


def stored_documents(folder: str) -> list[Path]:
    """Every JSON file under ROOT/folder that names one of our formats (scenarios, sweeps, golden plans, ...)."""
    found = []
    for path in sorted((ROOT / folder).rglob("*.json")):
        try:
            data = json.loads(path.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError):
            continue  # not ours (test fixtures of broken files may live here)
        if isinstance(data, dict) and data.get("format") in FORMATS:
            found.append(path)
    return found


def asset_documents() -> list[Path]:
    return stored_documents("assets")


def test_assets_hold_the_papers_scenarios_and_the_mesh_one() -> None:
    names = {p.stem for p in asset_documents() if p.parent == SCENARIOS}
    assert set(PAPER) | {"mesh-wedge"} <= names


@pytest.mark.parametrize(
    "path", asset_documents() + stored_documents("tests"), ids=lambda p: p.relative_to(ROOT).as_posix()
)
def test_every_stored_file_follows_its_schema(path: Path) -> None:
    """Every file in assets/, and any stored in tests/ (golden plans, for instance)."""
    data = json.loads(path.read_text())
    validate(data, kind_of(data))


@pytest.mark.parametrize("name", [*PAPER, "mesh-wedge"])
def test_plans_of_the_presets_follow_the_plan_schema(name: str) -> None:
    p = solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json"))
    d = json.loads(p.to_json())  # what a plan file holds
    validate(d, "plan")
    validate(d["scenario"], "scenario")  # the copy with every default filled in
    if name != "mesh-wedge":  # read_plan resolves a mesh path against the working directory
        validate(solver.read_plan(d).to_dict(), "plan")


def test_exhaustive_unstable_and_fingerless_plans_follow_the_plan_schema() -> None:
    exhaustive = plan_of(asset("ex2-pinch"), exhaustive=True).to_dict()
    assert exhaustive["solver"]["search"] == "exhaustive"
    validate(exhaustive, "plan")
    sliding_alone = plan_of(box_scenario([2, 2, 1], []))
    assert sliding_alone.status is solver.PlanStatus.NO_STABLE_MODE
    validate(sliding_alone.to_dict(), "plan")
    d = sliding_alone.to_dict()
    assert d["best"]["stability"] is None and d["solver"]["best_index"] is None


def test_a_plan_with_an_unbounded_combination_follows_the_plan_schema() -> None:
    """Static contacts on two opposite walls: problem (5) is unbounded, written as null + a flag."""
    walls = [
        {"point": [x, y, z], "normal": [0, -y, 0], "mu": 0.8}
        for y in (1.0, -1.0)
        for x in (-0.9, 0.9)
        for z in (-0.4, 0.4)
    ]
    d = box_scenario([2, 2, 1], [[1, 0, 0], [-1, 0, 0]], linear=[0, 0, 0])
    d["environment"] = {"contacts": walls}
    plan = plan_of(d, exhaustive=True).to_dict()
    validate(plan, "plan")
    validate(plan["scenario"], "scenario")


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_generated_scenarios_and_their_plans_follow_the_schemas(data: dict[str, Any]) -> None:
    validate(data, "scenario")
    validate(json.loads(plan_of(data).to_json()), "plan")


# ------------------------------------------------------------------ the documentation's examples


def doc_examples() -> list[dict[str, Any]]:
    """The ```json blocks of docs/guide/file-formats.md, parsed."""
    blocks = re.findall(r"```json\n(.*?)```", DOC.read_text(), flags=re.S)
    return [json.loads(b) for b in blocks]


def filled(doc: Any, sweep: dict[str, Any]) -> Any:
    """``doc`` with each ``{"...": "..."}`` placeholder replaced by a real document of its key's kind."""
    if isinstance(doc, dict):
        out = {}
        for k, v in doc.items():
            if isinstance(v, dict) and set(v) == {"..."}:
                v = {"scenario": asset("ex1-pinch"), "sweep": sweep}[k]
            out[k] = filled(v, sweep)
        return out
    if isinstance(doc, list):
        return [filled(v, sweep) for v in doc]
    return doc


def test_the_documentation_shows_an_example_of_every_format() -> None:
    kinds = sorted({kind_of(d) for d in doc_examples()})
    assert kinds == sorted(KINDS)


def test_the_documentations_examples_follow_their_schemas() -> None:
    examples = doc_examples()
    sweep = next(d for d in examples if d.get("format") == "graspless-sweep/1")
    for d in examples:
        validate(filled(d, sweep), kind_of(d))
    scenario = next(d for d in examples if d.get("format") == "graspless-scenario/1")
    assert scenario == asset("ex1-pinch"), "the page says its scenario example is assets/scenarios/ex1-pinch.json"
    solver.load_scenario(scenario)


# ------------------------------------------------------------------ what the schemas refuse and allow


def good(kind: str) -> dict[str, Any]:
    """A valid document of ``kind`` (the documentation's example, placeholders filled)."""
    examples = doc_examples()
    sweep = next(d for d in examples if d.get("format") == "graspless-sweep/1")
    return copy.deepcopy(filled(next(d for d in examples if kind_of(d) == kind), sweep))


@pytest.mark.parametrize("kind", KINDS)
def test_a_missing_required_key_fails(kind: str) -> None:
    doc = good(kind)
    required = json.loads((SCHEMAS / f"{kind}.schema.json").read_text())["required"]
    assert not errors(doc, kind)
    for key in required:
        broken = {k: v for k, v in doc.items() if k != key}
        assert any(f"'{key}' is a required property" in e for e in errors(broken, kind)), (kind, key)


def _set(doc: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A copy of ``doc`` with the value at ``a.b[0].c`` replaced (or removed when ``value`` is ``...``)."""
    out = copy.deepcopy(doc)
    parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", path)]
    node: Any = out
    for p in parts[:-1]:
        node = node[p]
    if value is ...:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return out


BAD = [
    ("scenario", "format", "graspless-scenario/2"),
    ("scenario", "object.shape", {"box": [1, 1, 1], "pyramid": {"base": [1, 1], "height": 1}}),
    ("scenario", "object.shape", {"sphere": 1.0}),
    ("scenario", "object.shape.box", [1, 1]),
    ("scenario", "object.shape.box", [1, 0, 1]),
    ("scenario", "object.mass", 0),
    ("scenario", "object.mass", "1 kg"),
    (
        "scenario",
        "environment",
        {"floor": {"mu": 0.2}, "contacts": [{"point": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.2}]},
    ),
    ("scenario", "environment", {}),
    ("scenario", "environment.floor.mu", 0.00001),
    ("scenario", "environment.floor.mu", -0.1),
    ("scenario", "environment.floor.mu", ...),
    ("scenario", "fingers[0].point", [0, 1]),
    ("scenario", "fingers[0].point", ...),
    ("scenario", "fingers[1].f_max", 0),
    ("scenario", "motion.linear", [1, 0, "0"]),
    ("scenario", "model.cone_edges", 2),
    ("scenario", "model.cone_edges", 6.5),
    ("scenario", "model.sphere", "fine-1000"),
    ("scenario", "model.scaling", "unit"),
    ("plan", "status", "maybe"),
    ("plan", "best.modes[0]", "hybrid"),
    ("plan", "best.stability", "2.37"),
    ("plan", "best.f_com", 6.48),
    ("plan", "combinations[0].internal_force", "yes"),
    ("plan", "combinations[0].internal_force", ...),
    ("plan", "combinations[3].pruned.superset_of", -1),
    ("plan", "scenario.fingers", ...),
    ("plan", "solver.search", "greedy"),
    ("sweep", "samples", 1),
    ("sweep", "samples", 10001),
    ("sweep", "vary", []),
    ("sweep", "vary[0].to", ...),
    ("sweep", "vary[0].key", ...),
    ("sweep", "schedule.min_fraction", 1.5),
    ("schedule", "status", "partial"),
    ("schedule", "switches", -1),
    ("schedule", "samples[0].scheduled", {"modes": ["force"]}),
    ("map", "finger", -1),
    ("map", "points[0].point", [0, 1]),
    ("placement", "placements", [{"points": [], "stability": 1.0}] * 11),
    ("placement", "budget", 0),
    ("batch-summary", "seconds", -1),
    ("batch-summary", "stability", "high"),
    ("task", "goal.position", ...),
    ("task", "goal.position", [1, 2, 3]),
    ("task", "goal", {"face": 5, "rotation": {"axis": [0, 1, 0], "angle_deg": 90}, "position": [0, 0]}),
    ("task", "primitives", ["slide", "roll"]),
    ("task", "primitives", []),
    ("task", "min_stability", -0.1),
    ("task", "budget.primitives", 0),
    ("task", "tolerance.angle_deg", 0),
    ("task", "start_grasp", "given"),
    ("manipulation", "status", "maybe"),
    ("manipulation", "steps[0].kind", "jump"),
    ("manipulation", "steps[0].samples", []),
    ("manipulation", "steps[0].samples[0].modes[0]", "hybrid"),
    ("manipulation", "steps[0].samples[0].scenario.fingers", ...),
    ("manipulation", "totals.switches", -1),
    ("simulation", "engine.cone", "conical"),
    ("simulation", "runs", []),
    ("simulation", "runs[0].success", "yes"),
    ("simulation", "runs[0].modes[0]", "hybrid"),
    ("simulation", "runs[0].disturbance.thresholds[0]", -1.0),
    ("simulation", "runs[0].disturbance.min_direction", [0, 1, 0]),
    ("simulation", "runs[1].peak_internal_force", -2.0),
]


@pytest.mark.parametrize(("kind", "path", "value"), BAD, ids=[f"{k}:{p}" for k, p, _ in BAD])
def test_a_known_key_of_the_wrong_shape_fails(kind: str, path: str, value: Any) -> None:
    assert errors(_set(good(kind), path, value), kind)


@pytest.mark.parametrize(
    "path",
    [
        "format",
        "name",
        "object",
        "object.shape",
        "object.mass",
        "pose",
        "pose.rotation.axis",
        "environment",
        "environment.floor.mu",
        "motion",
        "gravity",
        "finger_defaults",
        "finger_defaults.f_max",
        "fingers",
        "fingers[0].point",
        "model",
        "model.cone_edges",
    ],
)
def test_the_scenario_schema_requires_what_the_reader_requires(path: str) -> None:
    """A key left out: the schema refuses the scenario exactly when ``load_scenario`` does."""
    d = _set(asset("ex1-pinch"), path, ...)
    try:
        solver.load_scenario(d)
        reader = None
    except solver.ScenarioError as exc:
        reader = exc.key
    schema = errors(d, "scenario")
    assert bool(schema) == (reader is not None), (path, reader, schema)
    if reader is not None:
        assert reader == path, reader


ANALYSIS_BAD = [
    ("best.f_com_band", [[5.1, 7.9], ["a", 1]]),
    ("best.f_com_band", [[5.1], None]),
    ("best.band_fraction", 2.0),
    ("best.stability_bracket", [2.5, 2.6, 2.7]),
    ("best.stability_bracket_directions", 0),
    ("best.limiting_disturbance", [0, 0, 1]),
    ("combinations[0].witness", {"environment": [0, 1]}),
    ("combinations[0].witness", {"environment": [0, -1], "fingers": []}),
    ("objective", {"min_stability": 1.0}),
    ("objective", {"kind": "fastest"}),
]


def analysed_plan() -> dict[str, Any]:
    """The pinch plan with every optional analysis key (values of the right shape)."""
    d = json.loads(solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json")).to_json())
    d["best"].update(
        f_com_band=[[5.1, 7.9], None],
        band_fraction=0.1,
        stability_bracket=[2.37, 2.6],
        stability_bracket_directions=76,
        limiting_disturbance=[0, 0, -2.37, 0, 0, 0],
    )
    d["combinations"][0]["witness"] = {"environment": [0, 1], "fingers": [0, 1]}
    d["objective"] = {"kind": "min-force", "min_stability": 1.0}
    return d


def test_the_analysis_keys_are_typed() -> None:
    d = analysed_plan()
    validate(d, "plan")
    for path, value in ANALYSIS_BAD:
        assert errors(_set(d, path, value), "plan"), (path, value)


def test_unknown_keys_are_allowed_everywhere() -> None:
    for kind in KINDS:
        doc = good(kind)
        doc["x_future_key"] = {"anything": [1, "two", None]}
        for value in doc.values():
            if isinstance(value, dict):
                value["x_future_key"] = 3
        validate(doc, kind)
    plan = analysed_plan()
    plan["combinations"][0]["x_future_key"] = True
    plan["contacts"]["fingers"][0]["x_future_key"] = True
    validate(plan, "plan")
