"""The planner's state of one browser, without any browser: the scenario being edited and its last good plan.

Every edit builds a new scenario *dict* (the ``graspless-scenario/1`` file as
edited) and the solver checks it (``solver.load_scenario``) and plans it
(``solver.plan``).  The app never builds matrices: what it shows comes from the
frozen ``Scenario`` and ``Plan``.  Geometry used here only places fingertips on
the surface (ray casts, closest faces) and lists floor edges for the motion
menu.

Thread safety: edits and snapshots take ``PlannerState.lock``; solving happens
outside the lock on a snapshot, so a long solve never blocks an edit.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import shutil
import tempfile
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import solver
from app.web.raycast import RayHit, raycast, raycast_near, to_object_frame
from app.web.view import Pose, fibonacci_directions, object_pose
from solver import GrasplessError, Plan, Scenario, ScenarioError
from solver.io.scenario import ASSETS_DIR as SOLVER_ASSETS_DIR
from solver.io.scenario import MAX_FILE_BYTES, load_mesh_bytes, parse_scenario_json
from solver.mechanics.geometry import closest_faces

FloatArray = NDArray[np.float64]

ASSETS_DIR = SOLVER_ASSETS_DIR
PRESET_DIR = ASSETS_DIR / "scenarios"
MIN_FINGERS = 2
#: Most fingers in the planner (added with the button, or in an uploaded scenario): at most 2^8 combinations.
MAX_FINGERS = 8
MESH_TYPES = ("stl", "obj", "ply")

# ---- what a browser may upload: the one place these limits are set.
#
# A scenario (JSON, or a plan file carrying one) or a mesh (STL, OBJ, PLY) of
# more than MAX_UPLOAD_BYTES is refused before it is parsed, and the server
# stops buffering a transfer that announces or exceeds it (app.server).  The
# limit is below the solver's own MAX_FILE_BYTES: a mesh at that size (about
# 330 000 triangles) takes some 15 s to read, solve and draw, and every drag
# re-reads it; at 8 MiB a binary STL has about 170 000 triangles.
#
# An uploaded scenario's ``object.shape.mesh`` must be a relative path without
# ``..`` to an STL, OBJ or PLY file in the browser's own upload folder (the
# meshes it uploaded) or in the assets folder (``solver.io.scenario.ASSETS_DIR``):
# never an absolute path, never another browser's folder, never through a
# symbolic link that leads out (see ``confine_mesh_path``).
MAX_UPLOAD_BYTES = min(8 * 1024 * 1024, MAX_FILE_BYTES)
#: Mesh files kept in one browser's upload folder (older ones not in use are deleted).
MAX_UPLOAD_FILES = 4
#: A pointer ray whose every hit is farther than this (x the object's extent) from the dragged finger
#: has jumped: the finger goes to the face under the pointer, not to the hit nearest to it.
DRAG_JUMP = 0.35
#: The fingertip sphere's radius (x the object's extent; app.web.scene.Sizes.finger_radius): a drag that
#: starts with the pointer ray through the sphere (1.25 x this of its centre) grabbed the finger.
GRAB_RADIUS = 0.055
#: Digits kept of a dragged fingertip's coordinates (the saved scenario stays readable).
POINT_DIGITS = 6

_NORMAL_KEY = re.compile(r"fingers\[(\d+)\]\.normal")


def preset_paths() -> dict[str, Path]:
    """Every scenario in assets/scenarios by file stem, sorted."""
    return {p.stem: p for p in sorted(PRESET_DIR.glob("*.json"))}


def file_stem(name: str) -> str:
    """A safe download stem from a file name (``ex1-pinch.json`` -> ``ex1-pinch``)."""
    base = Path(name).name
    for suffix in (".plan.json", ".json"):
        if base.lower().endswith(suffix):
            base = base[: -len(suffix)]
            break
    else:
        base = Path(base).stem
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", base).strip("._")
    return safe or "scenario"


def _mib(n: int) -> str:
    return f"{n / (1024 * 1024):g} MiB"


def upload_limit_error(key: str, what: str, size: int) -> ScenarioError:
    """The error for an upload over ``MAX_UPLOAD_BYTES`` (it names the limit)."""
    return ScenarioError(key, f"the {what} is {size} bytes ({_mib(size)}), more than the planner's upload limit "
                              f"MAX_UPLOAD_BYTES = {MAX_UPLOAD_BYTES} bytes ({_mib(MAX_UPLOAD_BYTES)})")


def check_upload_size(key: str, what: str, size: int) -> None:
    """Raise ``ScenarioError`` (naming ``MAX_UPLOAD_BYTES``) for an upload that is too big to parse."""
    if size > MAX_UPLOAD_BYTES:
        raise upload_limit_error(key, what, size)


def mesh_roots(upload_dir: Path) -> tuple[Path, Path]:
    """Where an uploaded scenario's mesh may be: the browser's upload folder, then the assets folder."""
    return upload_dir, SOLVER_ASSETS_DIR


def confine_mesh_path(data: Any, upload_dir: Path) -> Path:
    """The folder an uploaded scenario's ``object.shape.mesh`` is read from (its ``base_dir``).

    The path must be relative, without ``..``, name an STL, OBJ or PLY file,
    and resolve (symbolic links followed) inside the browser's upload folder
    or the assets folder, where the file must exist; the upload folder is
    looked at first.  Anything else raises ``ScenarioError`` with key
    ``object.shape.mesh`` -- before the solver opens any file.  A scenario
    without a mesh file gets the upload folder.
    """
    key = "object.shape.mesh"
    obj = data.get("object") if isinstance(data, dict) else None
    shape = obj.get("shape") if isinstance(obj, dict) else None
    if not isinstance(shape, dict) or "mesh" not in shape:
        return upload_dir
    rel = shape["mesh"]
    if not isinstance(rel, str) or not rel.strip():
        raise ScenarioError(key, "must be the name of a mesh file you uploaded, or a path in assets/")
    shown = repr(rel if len(rel) <= 80 else rel[:77] + "...")
    if "\x00" in rel or len(rel) > 255:
        raise ScenarioError(key, f"{shown} is not a usable file name")
    posix = rel.replace("\\", "/")
    if posix.startswith("/") or re.match(r"^[A-Za-z]:", posix):
        raise ScenarioError(key, f"{shown} is an absolute path: an uploaded scenario may only name a mesh you "
                                 "uploaded or one in assets/")
    parts = [p for p in posix.split("/") if p not in ("", ".")]
    if ".." in parts:
        raise ScenarioError(key, f"{shown} contains '..': an uploaded scenario may only name a mesh you "
                                 "uploaded or one in assets/")
    if not parts or Path(parts[-1]).suffix.lower().lstrip(".") not in MESH_TYPES:
        raise ScenarioError(key, f"{shown} is not an STL, OBJ or PLY file")
    for root in mesh_roots(upload_dir):
        try:
            top = root.resolve()
            candidate = top.joinpath(*parts)
            if not (candidate.exists() or candidate.is_symlink()):
                continue
            target = candidate.resolve()
        except (OSError, RuntimeError) as exc:  # symlink loop, name too long, permissions
            raise ScenarioError(key, f"cannot open {shown}: {type(exc).__name__}") from None
        if not target.is_relative_to(top):
            raise ScenarioError(key, f"{shown} is a link that leads out of the allowed folders")
        if not target.is_file():
            raise ScenarioError(key, f"{shown} is not a regular file")
        return root
    raise ScenarioError(key, f"{shown} is neither a mesh you uploaded nor a file in assets/ "
                             "(upload the mesh first, or save scenarios with the mesh inlined)")


@dataclass(frozen=True, eq=False)
class Solved:
    """A scenario dict that the solver accepted, with its plan and the object's pose."""

    data: dict[str, Any]
    scenario: Scenario
    plan: Plan
    pose: Pose
    seconds: float  # wall time of load + plan [s]
    base_dir: Path | None = None
    name: str = "scenario"
    uploaded_mesh: tuple[str, int] | None = None  # (file name, faces) of an uploaded mesh in use


def load_with_hints(
    data: dict[str, Any], base_dir: Path | None, hints: dict[int, list[float]] | None = None
) -> tuple[Scenario, dict[str, Any]]:
    """``solver.load_scenario`` of ``data``; a fingertip on an edge or vertex gets its hinted normal.

    Returns the scenario and the dict actually loaded (with any hinted
    normal written in).  Raises ``ScenarioError``.
    """
    d = copy_data(data)
    hints = hints or {}
    for _ in range(len(d.get("fingers", [])) + 1):
        try:
            return solver.load_scenario(d, base_dir=base_dir), d
        except ScenarioError as exc:
            m = _NORMAL_KEY.fullmatch(exc.key)
            k = int(m.group(1)) if m else -1
            fingers = d.get("fingers")
            if (m is None or k not in hints or not isinstance(fingers, list) or k >= len(fingers)
                    or "normal" in fingers[k]):
                raise
            fingers[k] = {**fingers[k], "normal": list(hints[k])}
    raise ScenarioError("fingers", "could not resolve the fingertip normals")


def solve_data(data: dict[str, Any], base_dir: Path | None, hints: dict[int, list[float]] | None = None,
               warm: solver.WarmStart | None = None) -> Solved:
    """Load and plan a scenario dict.  Raises ``GrasplessError`` (``ScenarioError`` for bad input).

    ``warm``: the browser's ``solver.WarmStart`` (one per session, used by one solve at a time).
    """
    t0 = time.perf_counter()
    scenario, used = load_with_hints(data, base_dir, hints)
    plan = solver.plan(scenario, warm=warm)
    _ = plan.nominal  # the page draws the nominal forces: computed here, in the solve, not while drawing
    return Solved(used, scenario, plan, object_pose(scenario), time.perf_counter() - t0, base_dir)


def surface_normal_hint(scenario: Scenario, point: FloatArray) -> list[float]:
    """Inward normal of the face closest to ``point`` (used only when the point is on an edge)."""
    _, d = closest_faces(scenario.body, np.asarray(point, dtype=float))
    return [float(v) for v in -scenario.body.face_normals[int(np.argmin(d))]]


def copy_data(d: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of a scenario dict that shares ``object.shape`` (never mutated in place; may be a big mesh)."""
    out = {k: copy.deepcopy(v) for k, v in d.items() if k != "object"}
    if "object" in d:
        obj = d["object"]
        out["object"] = ({k: (v if k == "shape" else copy.deepcopy(v)) for k, v in obj.items()}
                         if isinstance(obj, dict) else copy.deepcopy(obj))
    return out


def _round_point(p: FloatArray) -> list[float]:
    return [round(float(v), POINT_DIGITS) + 0.0 for v in p]


# --------------------------------------------------------------------- motion helpers


@dataclass(frozen=True, eq=False)
class FloorEdge:
    """An edge of the environment contact set the object may tumble about (object frame)."""

    a: FloatArray
    b: FloatArray

    @property
    def label(self) -> str:
        def fmt(p: FloatArray) -> str:
            return "(" + ", ".join(f"{round(float(v), 4) + 0.0:g}" for v in p) + ")"

        return f"{fmt(self.a)} – {fmt(self.b)}"

    @property
    def axis(self) -> FloatArray:
        d = self.b - self.a
        return d / np.linalg.norm(d)

    @property
    def midpoint(self) -> FloatArray:
        return 0.5 * (self.a + self.b)


def floor_edges(scenario: Scenario, pose: Pose) -> list[FloorEdge]:
    """Edges of the convex hull of the environment contacts, seen from above."""
    pts: list[FloatArray] = []
    for c in scenario.env:
        if all(np.linalg.norm(c.point - q) > 1e-9 * scenario.body.extent for q in pts):
            pts.append(np.asarray(c.point, dtype=float))
    if len(pts) < 2:
        return []
    P = np.array(pts)
    if len(P) == 2:
        return [FloorEdge(P[0], P[1])]
    xy = pose.to_world(P)[:, :2]
    try:
        from scipy.spatial import ConvexHull

        hull = ConvexHull(xy)
        order = list(hull.vertices)  # counter-clockwise
        return [FloorEdge(P[order[i]], P[order[(i + 1) % len(order)]]) for i in range(len(order))]
    except Exception:  # collinear contacts: the two farthest apart
        d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
        i, j = np.unravel_index(int(np.argmax(d)), d.shape)
        return [FloorEdge(P[i], P[j])]


@dataclass(frozen=True)
class MotionView:
    """How the panel shows a scenario's motion."""

    kind: str  # "slide" | "tumble" | "still" | "custom"
    slide_world: tuple[float, float, float]
    edge: int  # index into floor_edges, -1 when not a tumble
    sense: int  # +1 / -1 along the edge's a -> b
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]
    about: tuple[float, float, float]


MOTION_KINDS = ("slide", "tumble", "still", "custom")


def classify_motion(scenario: Scenario, pose: Pose, edges: list[FloorEdge]) -> MotionView:
    lin, ang, about = (np.asarray(v, dtype=float) for v in (scenario.linear, scenario.angular, scenario.about))
    L = scenario.body.extent

    def t3(v: FloatArray) -> tuple[float, float, float]:
        return (round(float(v[0]), 6) + 0.0, round(float(v[1]), 6) + 0.0, round(float(v[2]), 6) + 0.0)

    slide = t3(pose.rotation @ lin) if np.linalg.norm(lin) > 0 else (-1.0, 0.0, 0.0)
    base = dict(slide_world=slide, linear=t3(lin), angular=t3(ang), about=t3(about))
    nl, na = float(np.linalg.norm(lin)), float(np.linalg.norm(ang))
    if nl == 0.0 and na == 0.0:
        return MotionView("still", edge=-1, sense=1, **base)  # type: ignore[arg-type]
    if na == 0.0:
        return MotionView("slide", edge=-1, sense=1, **base)  # type: ignore[arg-type]
    if nl == 0.0:
        w = ang / na
        for i, e in enumerate(edges):
            ax = e.axis
            off = about - e.a
            on_line = np.linalg.norm(off - (off @ ax) * ax) <= 1e-6 * L
            if on_line and abs(abs(float(w @ ax)) - 1.0) <= 1e-9:
                return MotionView("tumble", edge=i, sense=1 if w @ ax > 0 else -1, **base)  # type: ignore[arg-type]
    return MotionView("custom", edge=-1, sense=1, **base)  # type: ignore[arg-type]


# --------------------------------------------------------------------- the state


class PlannerState:
    """One browser's scenario being edited, and its last good solve.

    ``data`` is the desired scenario dict (edits apply to it at once);
    ``good`` is the last ``Solved`` the solver accepted (what is on screen).
    ``version`` counts edits, so a solve can tell whether it is still current.
    """

    def __init__(self, data: dict[str, Any], base_dir: Path | None, name: str,
                 upload_dir: Path | None = None) -> None:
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
        self._uploads = 0
        #: only one upload of this browser is read at a time (a second one meanwhile is refused)
        self.upload_lock = threading.Lock()
        #: the upload folder is this state's own (created here, deleted by ``close``, or when the state is
        #: garbage-collected or the interpreter exits) unless one was given
        self._own_upload_dir = upload_dir is None
        self.upload_dir = upload_dir if upload_dir is not None else Path(tempfile.mkdtemp(prefix="graspless-upload-"))
        self._cleanup = (weakref.finalize(self, shutil.rmtree, str(self.upload_dir), True)
                         if self._own_upload_dir else None)
        self.closed = False

    # ---- construction and lifetime

    @classmethod
    def from_file(cls, path: Path, upload_dir: Path | None = None) -> PlannerState:
        sc = solver.load_scenario(path)
        return cls(sc.to_dict(), sc.base_dir, file_stem(path.name), upload_dir)

    def close(self) -> None:
        """Delete this browser's upload folder (if it is this state's own); later uploads are refused."""
        self.closed = True
        if self._cleanup is not None:
            self._cleanup()

    # ---- solving

    def snapshot(self) -> tuple[int, dict[str, Any], Path | None, dict[int, list[float]], str,
                                tuple[str, int] | None]:
        with self.lock:
            return (self.version, copy_data(self.data), self.base_dir, dict(self.hints), self.name,
                    self.uploaded_mesh)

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
                # The hinted normals are now part of the accepted dict.
                self.data = copy_data(solved.data)

    def revert(self, version: int) -> bool:
        """Go back to the last good scenario after ``version`` failed, unless newer edits came meanwhile."""
        with self.lock:
            if version != self.version or self.good is None:
                return False
            self.data = copy_data(self.good.data)
            self.base_dir, self.name = self.good.base_dir, self.good.name
            self.uploaded_mesh = self.good.uploaded_mesh
            self.hints = {}
            self.version += 1
            self.good_version = self.version
            return True

    def solve_now(self) -> Solved:
        """Solve and accept synchronously (tests, first load).  Raises ``GrasplessError``."""
        version, solved = self.solve_current()
        self.accept(version, solved)
        return solved

    def _require_good(self) -> Solved:
        if self.good is None:
            raise ScenarioError("scenario", "no scenario has been solved yet")
        return self.good

    # ---- edits (each returns the new version)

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
            self.data = data
            self.base_dir = base_dir
            self.name = name
            self.hints = {}
            self.uploaded_mesh = None
            self.version += 1
            return self.version

    def load_preset(self, stem: str) -> int:
        path = preset_paths().get(stem)
        if path is None:
            raise ScenarioError("preset", f"no preset named {stem!r}")
        sc = solver.load_scenario(path)
        return self.replace(sc.to_dict(), sc.base_dir, stem, fresh=True)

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
                raise ScenarioError("fingers", f"{len(fingers)} fingers, more than the planner's limit "
                                               f"MAX_FINGERS = {MAX_FINGERS}")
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

    def set_shape(self, shape: dict[str, Any]) -> int:
        """New object shape; each fingertip moves to the corresponding point of the new surface."""
        with self.lock:
            base, uploaded = self.base_dir, self.uploaded_mesh
        return self._set_shape(shape, base, uploaded)

    def _set_shape(self, shape: dict[str, Any], base: Path | None, uploaded: tuple[str, int] | None) -> int:
        good = self._require_good()
        with self.lock:
            version = self.version
            data = copy_data(self.data)
        # Outside the lock: reading the new shape may take seconds (a big mesh), and the drag
        # handler, which runs on the server's event loop, must never wait for it.
        old = good.scenario
        data["object"] = {**data["object"], "shape": shape}
        data["object"].pop("inertia", None)
        new = solver.load_scenario({**data, "fingers": []}, base_dir=base)
        old_shape = old.to_dict()["object"]["shape"]
        fingers = []
        hints: dict[int, list[float]] = {}
        for i, f in enumerate(data["fingers"]):
            p = self._carry_point(np.asarray(f["point"], dtype=float), old, old_shape, new, shape)
            f = {k: v for k, v in f.items() if k != "normal"}
            f["point"] = _round_point(p)
            fingers.append(f)
            hints[i] = surface_normal_hint(new, p)
        data["fingers"] = fingers
        with self.lock:
            if self.version != version:
                raise ScenarioError("object.shape", "the scenario changed while the new shape was being read; "
                                                    "try again")
            self.data, self.hints, self.base_dir, self.uploaded_mesh = data, hints, base, uploaded
            self.version += 1
            v = self.version
        # A tumble about a floor edge of the old shape: the nearest floor edge of the new one.
        old_edges = floor_edges(old, good.pose)
        if classify_motion(old, good.pose, old_edges).kind == "tumble":
            edges = floor_edges(new, object_pose(new))
            if edges:
                about = np.asarray(old.about, dtype=float)
                edge = min(edges, key=lambda e: float(np.linalg.norm(e.midpoint - about)))
                sense = 1 if float(np.asarray(old.angular) @ edge.axis) >= 0 else -1
                return self.set_tumble(edge, sense, auto=True)
            return self.set_still()
        return v

    @staticmethod
    def _carry_point(p: FloatArray, old: Scenario, old_shape: dict[str, Any], new: Scenario,
                     shape: dict[str, Any]) -> FloatArray:
        if "box" in shape and "box" in old_shape:
            return np.asarray(p) * np.asarray(shape["box"], float) / np.asarray(old_shape["box"], float)
        if "pyramid" in shape and "pyramid" in old_shape:
            a, b = (np.asarray(s["pyramid"]["base"], float) for s in (shape, old_shape))
            h1, h0 = float(shape["pyramid"]["height"]), float(old_shape["pyramid"]["height"])
            return np.asarray(p) * np.array([a[0] / b[0], a[1] / b[1], h1 / h0])
        # Another kind of shape: cast from the new centre of mass towards where the finger was.
        d = np.asarray(p) - old.body.com
        if not np.linalg.norm(d) > 0:
            d = np.array([0.0, 1.0, 0.0])
        hit = raycast(new.body.com, d, new.body.vertices, new.body.faces, new.body.face_normals)
        if hit.hit:
            return hit.point
        _, dist = closest_faces(new.body, new.body.com)
        k = int(np.argmin(dist))
        return np.asarray(new.body.triangles[k].mean(axis=0))

    def set_tilt(self, axis: tuple[float, float, float], angle_deg: float) -> int:
        def fn(d: dict[str, Any]) -> None:
            d["pose"] = {**d.get("pose", {}), "rotation": {"axis": [float(v) for v in axis],
                                                          "angle_deg": float(angle_deg)}}
        return self.edit(fn)

    def set_motion(self, linear: FloatArray, angular: FloatArray, about: FloatArray | None) -> int:
        def fn(d: dict[str, Any]) -> None:
            # not rounded: a rounded direction can push into the floor by a hair, which the solver rejects
            m: dict[str, Any] = {"linear": [float(v) + 0.0 for v in linear],
                                 "angular": [float(v) + 0.0 for v in angular]}
            if about is not None:
                m["about"] = [float(v) + 0.0 for v in about]
            d["motion"] = m
        return self.edit(fn)

    def set_slide(self, direction_world: tuple[float, float, float]) -> int:
        good = self._require_good()
        lin = good.pose.rotation.T @ np.asarray(direction_world, dtype=float)
        return self.set_motion(lin, np.zeros(3), None)

    def set_tumble(self, edge: FloorEdge, sense: int, *, auto: bool = False) -> int:
        """Rotate about a floor edge.  ``auto``: if the solver says this sense pushes into the floor, the other."""
        sense = 1 if sense >= 0 else -1
        if auto:
            for s in (sense, -sense):
                if self._tumble_allowed(edge, s):
                    sense = s
                    break
        return self.set_motion(np.zeros(3), float(sense) * edge.axis, edge.midpoint)

    def _tumble_allowed(self, edge: FloorEdge, sense: int) -> bool:
        """Whether the solver accepts this rotation (it rejects motions that push into the environment)."""
        with self.lock:
            d = copy_data(self.data)
            base, hints = self.base_dir, dict(self.hints)
        d["motion"] = {"linear": [0.0, 0.0, 0.0], "angular": [float(v) * sense for v in edge.axis],
                       "about": [float(v) for v in edge.midpoint]}
        try:
            scenario, _ = load_with_hints(d, base, hints)
            solver.build_model(scenario)
        except ScenarioError as exc:
            return exc.key != "motion"
        return True

    def set_still(self) -> int:
        return self.set_motion(np.zeros(3), np.zeros(3), None)

    def set_env_mu(self, mu: float) -> int:
        def fn(d: dict[str, Any]) -> None:
            env = d["environment"]
            if "floor" in env:
                env["floor"] = {**env["floor"], "mu": float(mu)}
            for c in env.get("contacts", []) or []:
                c["mu"] = float(mu)
        return self.edit(fn)

    def set_finger_defaults(self, *, mu: float | None = None, f_max: float | None = None) -> int:
        """Friction coefficient / force limit of every finger (per-finger overrides are dropped)."""
        def fn(d: dict[str, Any]) -> None:
            fd = dict(d.get("finger_defaults", {}))
            for key, val in (("mu", mu), ("f_max", f_max)):
                if val is not None:
                    fd[key] = float(val)
                    for f in d["fingers"]:
                        f.pop(key, None)
            d["finger_defaults"] = fd
        return self.edit(fn)

    def set_model(self, **changes: Any) -> int:
        def fn(d: dict[str, Any]) -> None:
            d["model"] = {**d.get("model", {}), **changes}
        return self.edit(fn)

    def set_gravity(self, g: float) -> int:
        def fn(d: dict[str, Any]) -> None:
            d["gravity"] = float(g)
        return self.edit(fn)

    def set_mass(self, mass: float) -> int:
        def fn(d: dict[str, Any]) -> None:
            d["object"] = {**d["object"], "mass": float(mass)}
            d["object"].pop("inertia", None)
        return self.edit(fn)

    def move_finger(self, i: int, point: FloatArray, normal_hint: FloatArray | None = None) -> int:
        """Finger ``i`` to ``point`` (object frame); its normal comes from the face (the hint only on an edge)."""
        with self.lock:
            fingers = self.data["fingers"]
            if not 0 <= i < len(fingers):
                raise ScenarioError(f"fingers[{i}]", f"no finger {i} (there are {len(fingers)})")

            def fn(d: dict[str, Any]) -> None:
                f = {k: v for k, v in d["fingers"][i].items() if k != "normal"}
                f["point"] = _round_point(np.asarray(point, dtype=float))
                d["fingers"][i] = f

            self.hints.pop(i, None)
            if normal_hint is not None:
                self.hints[i] = [float(v) for v in normal_hint]
            return self.edit(fn)

    def drag_ray(self, i: int, origin_world: FloatArray, through_world: FloatArray, *, stay: bool = False) -> RayHit:
        """Cast the pointer ray against the object on screen; on a hit, move finger ``i`` there.

        ``stay`` (a drag that began on the fingertip): the hit nearest to where the finger is, so it
        stays on its own face seen through the object (``raycast_near``); otherwise the first hit.
        """
        good = self._require_good()
        o, d = to_object_frame(origin_world, through_world, good.pose.rotation, good.pose.position)
        body = good.scenario.body
        with self.lock:
            fingers = self.data.get("fingers", [])
            near = (np.asarray(fingers[i]["point"], dtype=float) if stay and 0 <= i < len(fingers)
                    else np.full(3, np.nan))
        hit = raycast_near(o, d, body.vertices, body.faces, body.face_normals, near, DRAG_JUMP * body.extent)
        if hit.hit:
            self.move_finger(i, hit.point, hit.normal)
        return hit

    def grabs(self, i: int, origin_world: FloatArray, through_world: FloatArray) -> bool:
        """Whether the pointer ray passes through finger ``i``'s sphere (a drag that starts on it)."""
        good = self.good
        if good is None or not 0 <= i < good.scenario.n:
            return False
        o, d = to_object_frame(origin_world, through_world, good.pose.rotation, good.pose.position)
        nd = float(np.linalg.norm(d))
        if not (np.all(np.isfinite(o)) and np.isfinite(nd) and nd > 0):
            return False
        f = good.scenario.fingers[i]
        centre = np.asarray(f.point, float) - GRAB_RADIUS * good.scenario.body.extent * np.asarray(f.normal, float)
        off = centre - o
        dist = float(np.linalg.norm(off - (off @ d) / nd**2 * d))
        return dist <= 1.25 * GRAB_RADIUS * good.scenario.body.extent

    def add_finger(self) -> int:
        """A new fingertip at the free spot of the surface farthest from the others (not the bottom)."""
        good = self._require_good()
        with self.lock:
            n = len(self.data["fingers"])
            existing = np.array([f["point"] for f in self.data["fingers"]], dtype=float).reshape(-1, 3)
        if n >= MAX_FINGERS:
            raise ScenarioError("fingers", f"at most MAX_FINGERS = {MAX_FINGERS} fingers in the planner")
        # 96 ray casts: outside the lock (a big mesh takes a while)
        body = good.scenario.body
        up = good.pose.up_in_object()
        best: tuple[float, RayHit] | None = None
        for d in fibonacci_directions(96):
            hit = raycast(body.com, d, body.vertices, body.faces, body.face_normals)
            if not hit.hit or float(-hit.normal @ up) < -0.5:  # a face looking down: under the object
                continue
            height = float((hit.point - body.com) @ up)
            if height < -0.45 * body.extent:
                continue
            gap = float(np.min(np.linalg.norm(existing - hit.point, axis=1))) if len(existing) else math.inf
            if best is None or gap > best[0]:
                best = (gap, hit)
        if best is None:
            raise ScenarioError("fingers", "found no free spot on the surface for another finger")
        hit = best[1]
        f: dict[str, Any] = {"point": _round_point(hit.point)}
        with self.lock:
            if len(self.data["fingers"]) != n:
                raise ScenarioError("fingers", "the fingers changed while a spot was being found; try again")
            self.hints[n] = [float(v) for v in hit.normal]

            def fn(d: dict[str, Any]) -> None:
                d["fingers"].append(f)
            return self.edit(fn)

    def remove_finger(self, i: int) -> int:
        with self.lock:
            n = len(self.data["fingers"])
            if n <= MIN_FINGERS:
                raise ScenarioError("fingers", f"the planner keeps at least MIN_FINGERS = {MIN_FINGERS} fingers")
            if not 0 <= i < n:
                raise ScenarioError(f"fingers[{i}]", f"no finger {i} (there are {n})")
            self.hints = {(k if k < i else k - 1): v for k, v in self.hints.items() if k != i}

            def fn(d: dict[str, Any]) -> None:
                del d["fingers"][i]
            return self.edit(fn)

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
        import json

        good = self._require_good()
        d = self._standalone(good.scenario.to_dict(), good.scenario)
        return f"{good.name}.json", (json.dumps(d, indent=2, allow_nan=False) + "\n").encode()

    def plan_file(self) -> tuple[str, bytes]:
        """``NAME.plan.json``: the plan on screen (graspless-plan/1)."""
        import json

        good = self._require_good()
        d = good.plan.to_dict()
        d["scenario"] = self._standalone(d["scenario"], good.scenario)
        return f"{good.name}.plan.json", (json.dumps(d, indent=2, allow_nan=False) + "\n").encode()


def no_stable_reason(plan: Plan) -> str:
    """Why a plan has no stable mode, in words (from its combinations)."""
    combos = plan.combinations
    if not combos:
        return "there are no combinations to try"
    internal = sum(c.internal_force for c in combos)
    solved = [c for c in combos if c.stability is not None]
    if plan.status is solver.PlanStatus.TIME_LIMIT:
        return "an LP hit its time limit; the result may be incomplete"
    if internal == len(combos):
        return (f"all {len(combos)} combinations allow excessive internal force "
                "(two position-controlled fingers could squeeze the object)")
    if not solved:
        extra = f" ({internal} of {len(combos)} combinations allow excessive internal force)" if internal else ""
        return ("problem (5) is infeasible for every admissible combination: the fingers cannot hold the "
                f"object in this motion within their friction cones and f_max{extra}")
    zmax = max(c.stability for c in solved if c.stability is not None)
    return (f"the best admissible combination has stability z = {zmax:.4g} <= 0: "
            "it cannot resist every disturbance direction")


__all__ = [
    "MAX_FINGERS", "MESH_TYPES", "MIN_FINGERS", "MOTION_KINDS", "FloorEdge", "GrasplessError",
    "MotionView", "PlannerState", "Solved", "classify_motion", "file_stem", "floor_edges",
    "load_with_hints", "no_stable_reason", "preset_paths", "solve_data",
]
