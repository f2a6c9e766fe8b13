"""The planner's state of one browser, without any browser: the scenario being edited and its last good plan.

Every edit builds a new scenario *dict* (the ``graspless-scenario/1`` file as
edited) and the solver checks it (``solver.load_scenario``) and plans it
(``solver.plan``).  The app never builds matrices: what it shows comes from the
frozen ``Scenario`` and ``Plan``.

The rooms: ``app.state.core`` (the dict, versions, the last good solve),
``app.state.edits`` (every edit), ``app.state.solving`` (load + plan of a dict),
``app.state.motion`` (floor edges, the motion menu), ``app.state.uploads``
(upload limits, mesh paths); this module adds uploads and downloads and
re-exports the names the app and the tests use.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import solver
from app.state.core import StateCore
from app.state.edits import MAX_FINGERS, MIN_FINGERS, Edits
from app.state.motion import MOTION_KINDS, FloorEdge, MotionView, classify_motion, floor_edges
from app.state.solving import (
    POINT_DIGITS,
    Solved,
    copy_data,
    load_with_hints,
    no_stable_reason,
    solve_data,
    surface_normal_hint,
)
from app.state.uploads import (
    ASSETS_DIR,
    MAX_UPLOAD_BYTES,
    MAX_UPLOAD_FILES,
    MESH_TYPES,
    PRESET_DIR,
    check_upload_size,
    confine_mesh_path,
    file_stem,
    mesh_roots,
    preset_paths,
    upload_limit_error,
)
from solver import GrasplessError, Scenario, ScenarioError
from solver.io.scenario import load_mesh_bytes, parse_scenario_json


class PlannerState(Edits):
    """One browser's scenario being edited, and its last good solve; uploads and downloads.

    ``data`` is the desired scenario dict (edits apply to it at once);
    ``good`` is the last ``Solved`` the solver accepted (what is on screen).
    ``version`` counts edits, so a solve can tell whether it is still current.
    """

    def _upload_slot(self) -> None:
        if self.closed:
            raise ScenarioError("file", "this browser's session has ended")
        if not self.upload_lock.acquire(blocking=False):
            raise ScenarioError("file", "another upload of this browser is still being read; try again when it is done")

    def upload_scenario(self, filename: str, content: bytes) -> int:
        """A scenario (or plan) file from the browser.

        Refused before parsing beyond ``MAX_UPLOAD_BYTES``; more than
        ``MAX_FINGERS`` fingers are refused; its mesh file, if any, must be one
        this browser uploaded or one in assets/ (``confine_mesh_path``).
        """
        check_upload_size("file", "scenario file", len(content))
        self._upload_slot()
        try:
            data = parse_scenario_json(content)
            if data.get("format") == solver.PLAN_FORMAT and isinstance(data.get("scenario"), dict):
                data = data["scenario"]  # a plan file: open its scenario
            fingers = data.get("fingers")
            if isinstance(fingers, list) and len(fingers) > MAX_FINGERS:
                raise ScenarioError(
                    "fingers", f"{len(fingers)} fingers, more than the planner's limit MAX_FINGERS = {MAX_FINGERS}"
                )
            base = confine_mesh_path(data, self.upload_dir)
            sc = solver.load_scenario(data, base_dir=base)
            return self.replace(sc.to_dict(), base, file_stem(filename), fresh=True)
        finally:
            self.upload_lock.release()

    def upload_mesh(self, filename: str, content: bytes) -> int:
        """A mesh file (STL, OBJ, PLY) becomes the object; fingers are carried over onto it.

        Refused before parsing beyond ``MAX_UPLOAD_BYTES``.  The file is kept in
        this browser's upload folder (at most ``MAX_UPLOAD_FILES`` of them).
        """
        ext = Path(filename).suffix.lower().lstrip(".")
        if ext not in MESH_TYPES:
            raise ScenarioError("object.shape.mesh", f"{filename[:80]!r}: upload an STL, OBJ or PLY file")
        check_upload_size("object.shape.mesh", "mesh file", len(content))
        self._upload_slot()
        try:
            mesh = load_mesh_bytes(content, ext)  # fails early on unreadable files
            with self.lock:
                self._uploads += 1
                safe = f"{file_stem(filename)[:64]}-{self._uploads}.{ext}"
            path = self.upload_dir / safe
            try:
                path.write_bytes(content)
            except OSError as exc:
                raise ScenarioError("object.shape.mesh", f"could not store the upload: {exc.strerror or exc}") from None
            try:
                v = self._set_shape({"mesh": safe}, self.upload_dir, (safe, len(mesh.faces)))
            except BaseException:
                path.unlink(missing_ok=True)
                raise
            self._prune_uploads()
            return v
        finally:
            self.upload_lock.release()

    def _prune_uploads(self) -> None:
        """Delete uploaded meshes beyond the newest ``MAX_UPLOAD_FILES`` that no scenario here refers to."""
        with self.lock:
            keep = {self.data.get("object", {}).get("shape", {}).get("mesh")}
            if self.good is not None:
                keep.add(self.good.data.get("object", {}).get("shape", {}).get("mesh"))
        try:
            files = sorted((p for p in self.upload_dir.iterdir() if p.is_file()), key=lambda p: p.stat().st_mtime_ns)
        except OSError:
            return
        for p in files[:-MAX_UPLOAD_FILES]:
            if p.name not in keep:
                p.unlink(missing_ok=True)

    # ---- downloads

    def _standalone(self, scenario_dict: dict[str, Any], scenario: Scenario) -> dict[str, Any]:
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

    def scenario_file(self) -> tuple[str, bytes]:
        """``NAME.json``: the scenario on screen, as edited, defaults filled in."""
        good = self._require_good()
        d = self._standalone(good.scenario.to_dict(), good.scenario)
        return f"{good.name}.json", (json.dumps(d, indent=2, allow_nan=False) + "\n").encode()

    def plan_file(self) -> tuple[str, bytes]:
        """``NAME.plan.json``: the plan on screen (graspless-plan/1)."""
        good = self._require_good()
        d = good.plan.to_dict()
        d["scenario"] = self._standalone(d["scenario"], good.scenario)
        return f"{good.name}.plan.json", (json.dumps(d, indent=2, allow_nan=False) + "\n").encode()


__all__ = [
    "ASSETS_DIR",
    "MAX_FINGERS",
    "MAX_UPLOAD_BYTES",
    "MAX_UPLOAD_FILES",
    "MESH_TYPES",
    "MIN_FINGERS",
    "MOTION_KINDS",
    "POINT_DIGITS",
    "PRESET_DIR",
    "FloorEdge",
    "GrasplessError",
    "MotionView",
    "PlannerState",
    "Solved",
    "StateCore",
    "check_upload_size",
    "classify_motion",
    "confine_mesh_path",
    "copy_data",
    "file_stem",
    "floor_edges",
    "load_with_hints",
    "mesh_roots",
    "no_stable_reason",
    "preset_paths",
    "solve_data",
    "surface_normal_hint",
    "upload_limit_error",
]
