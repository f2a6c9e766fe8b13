"""The edits of a planner state (each returns the new version): shape, pose, motion, parameters, fingers.

Geometry used here only places fingertips on the surface (ray casts, closest
faces); the solver checks every edited dict when it is solved.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

import solver
from app.state.core import StateCore
from app.state.motion import FloorEdge, classify_motion, floor_edges
from app.state.solving import FloatArray, copy_data, load_with_hints, round_point, surface_normal_hint
from app.web.raycast import RayHit, raycast, raycast_near, to_object_frame
from app.web.view import fibonacci_directions, object_pose
from solver import Scenario, ScenarioError
from solver.mechanics.geometry import closest_faces

MIN_FINGERS = 2
#: Most fingers in the planner (added with the button, or in an uploaded scenario); plans of more than 10
#: list the decided combinations only (``solver.formulation.search.LIST_ALL_UP_TO``).
MAX_FINGERS = 16
#: A pointer ray whose every hit is farther than this (x the object's extent) from the dragged finger
#: has jumped: the finger goes to the face under the pointer, not to the hit nearest to it.
DRAG_JUMP = 0.35
#: The fingertip sphere's radius (x the object's extent; app.web.scene.Sizes.finger_radius): a drag that
#: starts with the pointer ray through the sphere (1.25 x this of its centre) grabbed the finger.
GRAB_RADIUS = 0.055


class Edits(StateCore):
    """The edits of ``PlannerState`` (see ``StateCore`` for the data they change)."""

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
            f["point"] = round_point(p)
            fingers.append(f)
            hints[i] = surface_normal_hint(new, p)
        data["fingers"] = fingers
        with self.lock:
            if self.version != version:
                raise ScenarioError(
                    "object.shape", "the scenario changed while the new shape was being read; try again"
                )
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
    def _carry_point(
        p: FloatArray, old: Scenario, old_shape: dict[str, Any], new: Scenario, shape: dict[str, Any]
    ) -> FloatArray:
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
            d["pose"] = {
                **d.get("pose", {}),
                "rotation": {"axis": [float(v) for v in axis], "angle_deg": float(angle_deg)},
            }

        return self.edit(fn)

    def set_motion(self, linear: FloatArray, angular: FloatArray, about: FloatArray | None) -> int:
        def fn(d: dict[str, Any]) -> None:
            # not rounded: a rounded direction can push into the floor by a hair, which the solver rejects
            m: dict[str, Any] = {
                "linear": [float(v) + 0.0 for v in linear],
                "angular": [float(v) + 0.0 for v in angular],
            }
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
        d["motion"] = {
            "linear": [0.0, 0.0, 0.0],
            "angular": [float(v) * sense for v in edge.axis],
            "about": [float(v) for v in edge.midpoint],
        }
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
                f["point"] = round_point(np.asarray(point, dtype=float))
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
            near = (
                np.asarray(fingers[i]["point"], dtype=float) if stay and 0 <= i < len(fingers) else np.full(3, np.nan)
            )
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
        f: dict[str, Any] = {"point": round_point(hit.point)}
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
