"""Files in and out of one browser's planner: uploaded scenarios and meshes read, downloads written.

An upload is refused before it is parsed beyond ``MAX_UPLOAD_BYTES``
(``app.state.uploads``); an uploaded scenario may name only meshes of the
browser's upload folder or of assets/ (``confine_mesh_path``).  A download
stands alone: a mesh file the scenario names is inlined as vertices and faces.
"""

from __future__ import annotations

import contextlib
import copy
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import solver
from app.state.scenario_edits import MAX_FINGERS
from app.state.solving import Solved
from app.state.uploads import MESH_TYPES, check_upload_size, confine_mesh_path, file_stem
from solver import Scenario, ScenarioError
from solver.analysis import PlanAnalysis, analysis_keys
from solver.io.scenario import load_mesh_bytes, parse_scenario_json


@contextlib.contextmanager
def naming(filename: str) -> Iterator[None]:
    """Name the uploaded file in a ``ScenarioError`` raised inside (``not valid JSON ... (in 'a.txt')``)."""
    try:
        yield
    except ScenarioError as exc:
        raise ScenarioError(exc.key, f"{exc.reason} (in {str(filename)[:80]!r})") from None


def read_scenario_upload(filename: str, content: bytes, upload_dir: Path) -> tuple[dict[str, Any], Path, str]:
    """Read an uploaded scenario (or plan) file: its checked dict, the folder of its mesh, its name.

    More than ``MAX_FINGERS`` fingers are refused.  Raises ``ScenarioError``.
    """
    data = parse_scenario_json(content)
    if data.get("format") == solver.PLAN_FORMAT and isinstance(data.get("scenario"), dict):
        data = data["scenario"]  # a plan file: open its scenario
    fingers = data.get("fingers")
    if isinstance(fingers, list) and len(fingers) > MAX_FINGERS:
        raise ScenarioError(
            "fingers", f"{len(fingers)} fingers, more than the planner's limit MAX_FINGERS = {MAX_FINGERS}"
        )
    base = confine_mesh_path(data, upload_dir)
    sc = solver.load_scenario(data, base_dir=base)
    return sc.to_dict(), base, file_stem(filename)


def mesh_type(filename: str, size: int) -> str:
    """Return the mesh file type (``stl``, ``obj``, ``ply``) of an upload; ``ScenarioError`` if refused."""
    ext = Path(filename).suffix.lower().lstrip(".")
    if ext not in MESH_TYPES:
        raise ScenarioError("object.shape.mesh", f"{filename[:80]!r}: upload an STL, OBJ or PLY file")
    check_upload_size("object.shape.mesh", "mesh file", size)
    return ext


def mesh_faces(content: bytes, ext: str) -> int:
    """Return the number of triangles of an uploaded mesh (fails early on unreadable files)."""
    return len(load_mesh_bytes(content, ext).faces)


def mesh_named(data: dict[str, Any]) -> str | None:
    """Return the mesh file a scenario dict names (``object.shape.mesh``), if any."""
    mesh = data.get("object", {}).get("shape", {}).get("mesh")
    return mesh if isinstance(mesh, str) else None


def standalone(scenario_dict: dict[str, Any], scenario: Scenario) -> dict[str, Any]:
    """Inline a mesh file (uploaded or from assets/) as vertices/faces, so the download stands alone.

    (A path would not survive the trip: an uploaded scenario may only name
    meshes of its browser's upload folder or assets/, without ``..``.)
    """
    shape = scenario_dict.get("object", {}).get("shape", {})
    if isinstance(shape, dict) and "mesh" in shape:
        out = copy.deepcopy(scenario_dict)
        out["object"]["shape"] = {
            "vertices": [[float(v) for v in p] for p in scenario.body.vertices],
            "faces": [[int(v) for v in f] for f in scenario.body.faces],
        }
        return out
    return scenario_dict


def _json_bytes(d: dict[str, Any]) -> bytes:
    return (json.dumps(d, indent=2, allow_nan=False) + "\n").encode()


def scenario_file(good: Solved) -> tuple[str, bytes]:
    """Return ``NAME.json``: the scenario on screen, as edited, defaults filled in."""
    return f"{good.name}.json", _json_bytes(standalone(good.scenario.to_dict(), good.scenario))


def plan_file(good: Solved, analysis: PlanAnalysis | None = None) -> tuple[str, bytes]:
    """Return ``NAME.plan.json``: the plan on screen (graspless-plan/1).

    ``analysis``: what the panel computed of this plan (band, bracket, limiting
    disturbance, witnesses), written as the plan file's optional analysis keys;
    the caller makes sure it belongs to ``good.plan``.
    """
    d = good.plan.to_dict()
    if analysis is not None and good.plan.analysis is None:
        analysis_keys(d, analysis)
    d["scenario"] = standalone(d["scenario"], good.scenario)
    return f"{good.name}.plan.json", _json_bytes(d)


__all__ = ["mesh_faces", "mesh_named", "mesh_type", "plan_file", "read_scenario_upload", "scenario_file", "standalone"]
