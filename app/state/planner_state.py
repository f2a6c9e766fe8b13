"""The planner's state of one browser, without any browser: the scenario being edited and its last good plan.

Every edit builds a new scenario *dict* (the ``graspless-scenario/1`` file as
edited) and the solver checks it (``solver.load_scenario``) and plans it
(``solver.plan``).  The app never builds matrices: what it shows comes from the
frozen ``Scenario`` and ``Plan``.

Thread safety: edits and snapshots take ``lock``; solving happens outside the
lock on a snapshot, so a long solve never blocks an edit.  The desired dict is
never changed in place: an edit works on a copy (``copy_data``) and replaces
it, so a snapshot can hand out the dict itself without copying it.
"""

from __future__ import annotations

import copy
import dataclasses
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, Self

import numpy as np
from numpy.typing import NDArray

import solver
from app.state import files as F
from app.state import fingertips, scenario_edits
from app.state.motion import FloorEdge, tumble_after_reshape
from app.state.raycast import RayHit
from app.state.solving import Solved, copy_data, solve_data, tumble_allowed
from app.state.upload_folder import UploadFolder
from app.state.uploads import check_upload_size, file_stem, preset_paths
from solver import ScenarioError
from solver.analysis import PlanAnalysis
from solver.io.known_keys import unknown_keys

FloatArray = NDArray[np.float64]
#: What a solve reads of the state: version, the desired dict, its mesh folder, normal hints, name, upload.
Snapshot = tuple[int, dict[str, Any], Path | None, dict[int, list[float]], str, tuple[str, int] | None]


class PlannerState:
    """One browser's scenario being edited, and its last good solve.

    ``data`` is the desired scenario dict (edits apply to it at once);
    ``good`` is the last ``Solved`` the solver accepted (what is on screen);
    ``version`` counts edits, so a solve can tell whether it is still current.
    ``hints`` are inward normals for fingertips on an edge or vertex;
    ``uploads`` is the browser's upload folder.
    """

    def __init__(self, data: dict[str, Any], base_dir: Path | None, name: str, upload_dir: Path | None = None) -> None:
        self.lock = threading.RLock()
        self.data: dict[str, Any] = copy.deepcopy(data)
        self.base_dir = base_dir
        self.name = name
        self.hints: dict[int, list[float]] = {}
        self.version = 0
        self.good: Solved | None = None
        self.good_version = -1
        self.uploaded_mesh: tuple[str, int] | None = None  # (file name, faces) of the current upload
        #: LP bases of earlier solves of this browser; only one solve at a time uses it
        self.warm = solver.WarmStart()
        self.uploads = UploadFolder(upload_dir)
        #: keys of the last uploaded file this version does not know (skipped): a misspelt key keeps its default
        self.skipped_keys: tuple[str, ...] = ()

    @classmethod
    def from_file(cls, path: Path, upload_dir: Path | None = None) -> Self:
        """Open a scenario file."""
        sc = solver.load_scenario(path)
        return cls(sc.to_dict(), sc.base_dir, file_stem(path.name), upload_dir)

    def close(self) -> None:
        """Delete this browser's upload folder (if it is this state's own); later uploads are refused."""
        self.uploads.close()

    # ---- versions and solves

    def snapshot(self) -> Snapshot:
        """Return the desired dict as it is (not copied: it is never changed in place) and what a solve needs."""
        with self.lock:
            return (self.version, self.data, self.base_dir, dict(self.hints), self.name, self.uploaded_mesh)

    def solve_current(self) -> tuple[int, Solved]:
        """Solve a snapshot of the desired state (outside the lock).  Raises ``GrasplessError``."""
        version, data, base, hints, name, mesh = self.snapshot()
        solved = solve_data(data, base, hints, self.warm)
        return version, dataclasses.replace(solved, name=name, uploaded_mesh=mesh)

    def accept(self, version: int, solved: Solved) -> None:
        """Record a successful solve of ``version`` as the state on screen."""
        with self.lock:
            if version < self.good_version:
                return
            self.good, self.good_version = solved, version
            if version == self.version:
                self.data = copy_data(solved.data)  # the hinted normals are now part of the accepted dict

    def revert(self, version: int) -> bool:
        """Go back to the last good scenario after ``version`` failed, unless newer edits came meanwhile."""
        with self.lock:
            if version != self.version or self.good is None:
                return False
            good = self.good
            self.put_back(good.data, good.base_dir, good.name, {}, good.uploaded_mesh)
            self.good_version = self.version
            return True

    def solve_now(self) -> Solved:
        """Solve and accept synchronously (tests, first load).  Raises ``GrasplessError``."""
        version, solved = self.solve_current()
        self.accept(version, solved)
        return solved

    def require_good(self) -> Solved:
        """Return the scenario on screen; ``ScenarioError`` before the first solve."""
        if self.good is None:
            raise ScenarioError("scenario", "no scenario has been solved yet")
        return self.good

    # ---- changing the desired dict (each returns the new version)

    def edit(self, fn: Callable[[dict[str, Any]], dict[str, Any] | None]) -> int:
        """Apply ``fn`` to a copy of the desired dict (``fn`` may mutate it or return a new one)."""
        with self.lock:
            d = copy_data(self.data)
            out = fn(d)
            self.data = d if out is None else out
            self.version += 1
            return self.version

    def replace(self, data: dict[str, Any], base_dir: Path | None, name: str, *, fresh: bool = False) -> int:
        """Start over from another scenario (preset or upload).  ``fresh``: ``data`` is a copy we may keep."""
        data = data if fresh else copy.deepcopy(data)  # outside the lock: it may hold a big mesh
        with self.lock:
            return self.put_back(data, base_dir, name, {}, None, copy=False)

    def put_back(
        self,
        data: dict[str, Any],
        base_dir: Path | None,
        name: str,
        hints: dict[int, list[float]],
        uploaded_mesh: tuple[str, int] | None,
        *,
        copy: bool = True,
    ) -> int:
        """Make a scenario seen before the one being edited (undo, redo, a refused edit); solve it next."""
        with self.lock:
            self.data = copy_data(data) if copy else data
            self.base_dir, self.name = base_dir, name
            self.hints = dict(hints)
            self.uploaded_mesh = uploaded_mesh
            self.version += 1
            return self.version

    def load_preset(self, stem: str) -> int:
        """Open the scenario ``assets/scenarios/STEM.json``."""
        path = preset_paths().get(stem)
        if path is None:
            raise ScenarioError("preset", f"no preset named {stem!r}")
        sc = solver.load_scenario(path)
        return self.replace(sc.to_dict(), sc.base_dir, stem, fresh=True)

    # ---- the object and its motion

    def set_shape(self, shape: dict[str, Any]) -> int:
        """Give the object a new shape; each fingertip moves to the corresponding point of the new surface."""
        with self.lock:
            base, uploaded = self.base_dir, self.uploaded_mesh
        return self._set_shape(shape, base, uploaded)

    def _set_shape(self, shape: dict[str, Any], base: Path | None, uploaded: tuple[str, int] | None) -> int:
        good = self.require_good()
        with self.lock:
            version, data = self.version, copy_data(self.data)
        # Outside the lock: reading the new shape may take seconds (a big mesh), and the drag
        # handler, which runs on the server's event loop, must never wait for it.
        data, hints, new = fingertips.carried_onto(data, good.scenario, shape, base)
        with self.lock:
            if self.version != version:
                raise ScenarioError(
                    "object.shape", "the scenario changed while the new shape was being read; try again"
                )
            self.data, self.hints, self.base_dir, self.uploaded_mesh = data, hints, base, uploaded
            self.version += 1
            v = self.version
        carried = tumble_after_reshape(good.scenario, good.pose, new)
        if carried is None:
            return v
        edge, sense = carried
        return self.set_still() if edge is None else self.set_tumble(edge, sense, auto=True)

    def set_tilt(self, axis: tuple[float, float, float], angle_deg: float) -> int:
        """Turn the object relative to the world (``pose.rotation``)."""
        return self.edit(lambda d: scenario_edits.tilt(d, axis, angle_deg))

    def set_motion(self, linear: FloatArray, angular: FloatArray, about: FloatArray | None) -> int:
        """Set the desired twist (object frame)."""
        return self.edit(lambda d: scenario_edits.motion(d, linear, angular, about))

    def set_slide(self, direction_world: tuple[float, float, float]) -> int:
        """Slide along ``direction_world`` (world frame)."""
        lin = self.require_good().pose.rotation.T @ np.asarray(direction_world, dtype=float)
        return self.set_motion(lin, np.zeros(3), None)

    def set_tumble(self, edge: FloorEdge, sense: int, *, auto: bool = False) -> int:
        """Rotate about a floor edge.  ``auto``: if the solver says this sense pushes into the floor, the other."""
        sense = 1 if sense >= 0 else -1
        if auto:
            with self.lock:
                d, base, hints = self.data, self.base_dir, dict(self.hints)
            sense = next((s for s in (sense, -sense) if tumble_allowed(d, base, hints, edge, s)), sense)
        return self.set_motion(np.zeros(3), float(sense) * edge.axis, edge.midpoint)

    def set_still(self) -> int:
        """Keep the object still (no motion)."""
        return self.set_motion(np.zeros(3), np.zeros(3), None)

    # ---- parameters

    def set_env_mu(self, mu: float) -> int:
        """Set the friction coefficient of the floor and every environment contact."""
        return self.edit(lambda d: scenario_edits.environment_mu(d, mu))

    def set_finger_defaults(self, *, mu: float | None = None, f_max: float | None = None) -> int:
        """Set the friction coefficient / force limit of every finger (per-finger overrides are dropped)."""
        return self.edit(lambda d: scenario_edits.finger_defaults(d, mu=mu, f_max=f_max))

    def set_model(self, **changes: Any) -> int:
        """Change entries of the ``model`` section (``cone_edges=8``)."""
        return self.edit(lambda d: scenario_edits.model(d, changes))

    def set_gravity(self, g: float) -> int:
        """Set the gravitational acceleration [m/s^2]."""
        return self.edit(lambda d: scenario_edits.gravity(d, g))

    def set_mass(self, mass: float) -> int:
        """Set the object's mass [kg]."""
        return self.edit(lambda d: scenario_edits.mass(d, mass))

    # ---- fingers

    def move_finger(self, i: int, point: FloatArray, normal_hint: FloatArray | None = None) -> int:
        """Put finger ``i`` at ``point`` (object frame); its normal comes from the face (the hint only on an edge)."""
        with self.lock:
            scenario_edits.check_finger(self.data, i)
            self.hints.pop(i, None)
            if normal_hint is not None:
                self.hints[i] = [float(v) for v in normal_hint]
            return self.edit(lambda d: scenario_edits.finger_point(d, i, point))

    def drag_ray(self, i: int, origin_world: FloatArray, through_world: FloatArray, *, stay: bool = False) -> RayHit:
        """Cast the pointer ray against the object on screen; on a hit, move finger ``i`` there.

        ``stay`` (a drag that began on the fingertip): the hit nearest to where the finger is, so it
        stays on its own face seen through the object; otherwise the first hit.
        """
        good = self.require_good()
        with self.lock:
            fingers = self.data.get("fingers", [])
            near = np.asarray(fingers[i]["point"], float) if stay and 0 <= i < len(fingers) else np.full(3, np.nan)
        hit = fingertips.drag_hit(good.scenario, good.pose, origin_world, through_world, near)
        if hit.hit:
            self.move_finger(i, hit.point, hit.normal)
        return hit

    def grabs(self, i: int, origin_world: FloatArray, through_world: FloatArray) -> bool:
        """Whether the pointer ray passes through finger ``i``'s sphere (a drag that starts on it)."""
        good = self.good
        return good is not None and fingertips.grabs(good.scenario, good.pose, i, origin_world, through_world)

    def add_finger(self) -> int:
        """Add a fingertip at the free spot of the surface farthest from the others (not the bottom)."""
        good = self.require_good()
        with self.lock:
            n = len(self.data["fingers"])
            existing = np.array([f["point"] for f in self.data["fingers"]], dtype=float).reshape(-1, 3)
        scenario_edits.check_can_add(n)
        hit = fingertips.free_spot(good.scenario, good.pose, existing)  # outside the lock: many ray casts
        if hit is None:
            raise ScenarioError("fingers", "found no free spot on the surface for another finger")
        with self.lock:
            if len(self.data["fingers"]) != n:
                raise ScenarioError("fingers", "the fingers changed while a spot was being found; try again")
            self.hints[n] = [float(v) for v in hit.normal]
            point = fingertips.round_point(hit.point)
            return self.edit(lambda d: d["fingers"].append({"point": point}))

    def remove_finger(self, i: int) -> int:
        """Remove finger ``i`` (at least ``MIN_FINGERS`` stay)."""
        with self.lock:
            scenario_edits.check_can_remove(len(self.data["fingers"]))
            scenario_edits.check_finger(self.data, i)
            self.hints = {(k if k < i else k - 1): v for k, v in self.hints.items() if k != i}
            return self.edit(lambda d: scenario_edits.remove_finger(d, i))

    # ---- files

    def upload_scenario(self, filename: str, content: bytes) -> int:
        """Open a scenario (or plan) file from the browser (see ``app.state.files``); errors name the file."""
        with F.naming(filename):
            check_upload_size("file", "scenario file", len(content))
            with self.uploads.slot():
                data, base, stem = F.read_scenario_upload(filename, content, self.uploads.path)
                self.skipped_keys = unknown_keys(data)
                return self.replace(data, base, stem, fresh=True)

    def upload_mesh(self, filename: str, content: bytes) -> int:
        """Make a mesh file (STL, OBJ, PLY) the object; fingers are carried over onto it."""
        ext = F.mesh_type(filename, len(content))
        with self.uploads.slot():
            with F.naming(filename):
                faces = F.mesh_faces(content, ext)
            safe = self.uploads.store(filename, ext, content)
            try:
                v = self._set_shape({"mesh": safe}, self.uploads.path, (safe, faces))
            except BaseException:
                self.uploads.discard(safe)
                raise
            with self.lock:
                keep = {F.mesh_named(self.data), F.mesh_named(self.good.data if self.good is not None else {})}
            self.uploads.prune(keep)
            return v

    def scenario_file(self) -> tuple[str, bytes]:
        """Return ``NAME.json``: the scenario on screen, as edited, defaults filled in."""
        return F.scenario_file(self.require_good())

    def plan_file(self, analysis_of: Callable[[solver.Plan], PlanAnalysis | None] | None = None) -> tuple[str, bytes]:
        """Return ``NAME.plan.json``: the plan on screen (graspless-plan/1).

        ``analysis_of(plan)``: the analysis computed of that plan, if any (written into the file).
        """
        good = self.require_good()
        return F.plan_file(good, None if analysis_of is None else analysis_of(good.plan))


__all__ = ["PlannerState", "Snapshot"]
