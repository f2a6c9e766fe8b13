"""Where a fingertip goes on the object's surface: pointer rays, a free spot, a new shape.

Pure geometry on frozen scenarios (ray casts of ``app.state.raycast``, closest
faces): nothing here changes a scenario; ``PlannerState`` turns the answers
into edits, and the solver checks every edited dict when it is solved.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

import solver
from app.state.pose import Pose
from app.state.raycast import RayHit, raycast, raycast_near, to_object_frame
from solver import Scenario
from solver.mechanics.geometry import closest_faces

FloatArray = NDArray[np.float64]

#: Digits kept of a dragged fingertip's coordinates (the saved scenario stays readable).
POINT_DIGITS = 6
#: A pointer ray whose every hit is farther than this (x the object's extent) from the dragged finger
#: has jumped: the finger goes to the face under the pointer, not to the hit nearest to it.
DRAG_JUMP = 0.35
#: The fingertip sphere's radius (x the object's extent; ``app.web.view.Sizes.finger_radius``): a drag
#: that starts with the pointer ray through the sphere (1.25 x this of its centre) grabbed the finger.
GRAB_RADIUS = 0.055
#: Directions cast from the centre of mass to find a free spot for a new finger.
SPOT_RAYS = 96


def round_point(p: FloatArray) -> list[float]:
    """Return ``p`` rounded to ``POINT_DIGITS`` digits, as a list (no negative zeros)."""
    return [round(float(v), POINT_DIGITS) + 0.0 for v in p]


def surface_normal_hint(scenario: Scenario, point: FloatArray) -> list[float]:
    """Return the inward normal of the face closest to ``point`` (used only when the point is on an edge)."""
    _, d = closest_faces(scenario.body, np.asarray(point, dtype=float))
    return [float(v) for v in -scenario.body.face_normals[int(np.argmin(d))]]


def fibonacci_directions(n: int) -> FloatArray:
    """Return n roughly evenly spread unit vectors (n, 3)."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1.0 - 2.0 * i / n)
    theta = math.pi * (1.0 + 5.0**0.5) * i
    return np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], axis=1)


def drag_hit(
    scenario: Scenario, pose: Pose, origin_world: FloatArray, through_world: FloatArray, near: FloatArray
) -> RayHit:
    """Cast the pointer ray (world frame) against the object; the hit nearest to ``near`` (object frame).

    ``near`` is where the dragged finger is (all NaN: the first hit), so a finger
    on a back face seen through the object stays on its own face; a pointer that
    jumped farther than ``DRAG_JUMP`` x the extent takes the face under it.
    """
    o, d = to_object_frame(origin_world, through_world, pose.rotation, pose.position)
    body = scenario.body
    return raycast_near(o, d, body.vertices, body.faces, body.face_normals, near, DRAG_JUMP * body.extent)


def grabs(scenario: Scenario, pose: Pose, i: int, origin_world: FloatArray, through_world: FloatArray) -> bool:
    """Whether the pointer ray (world frame) passes through finger ``i``'s sphere (a drag that starts on it)."""
    if not 0 <= i < scenario.n:
        return False
    o, d = to_object_frame(origin_world, through_world, pose.rotation, pose.position)
    nd = float(np.linalg.norm(d))
    if not (np.all(np.isfinite(o)) and np.isfinite(nd) and nd > 0):
        return False
    f = scenario.fingers[i]
    extent = scenario.body.extent
    centre = np.asarray(f.point, float) - GRAB_RADIUS * extent * np.asarray(f.normal, float)
    off = centre - o
    dist = float(np.linalg.norm(off - (off @ d) / nd**2 * d))
    return dist <= 1.25 * GRAB_RADIUS * extent


def free_spot(scenario: Scenario, pose: Pose, existing: FloatArray) -> RayHit | None:
    """Return the spot of the surface farthest from the ``existing`` fingertips (k, 3), not under the object.

    Casts ``SPOT_RAYS`` rays from the centre of mass; faces looking down and
    points in the lowest part of the object are left out.  None if no ray finds one.
    """
    body = scenario.body
    up = pose.up_in_object()
    best: tuple[float, RayHit] | None = None
    for d in fibonacci_directions(SPOT_RAYS):
        hit = raycast(body.com, d, body.vertices, body.faces, body.face_normals)
        if not hit.hit or float(-hit.normal @ up) < -0.5:  # a face looking down: under the object
            continue
        if float((hit.point - body.com) @ up) < -0.45 * body.extent:
            continue
        gap = float(np.min(np.linalg.norm(existing - hit.point, axis=1))) if len(existing) else math.inf
        if best is None or gap > best[0]:
            best = (gap, hit)
    return None if best is None else best[1]


def carry_point(
    p: FloatArray, old: Scenario, old_shape: dict[str, Any], new: Scenario, shape: dict[str, Any]
) -> FloatArray:
    """Return the point of the ``new`` shape that corresponds to ``p`` on the ``old`` one (object frames).

    A box or pyramid resized keeps the point's place relative to its size;
    another kind of shape takes the hit of a ray from the new centre of mass
    towards where the finger was.
    """
    if "box" in shape and "box" in old_shape:
        return np.asarray(p) * np.asarray(shape["box"], float) / np.asarray(old_shape["box"], float)
    if "pyramid" in shape and "pyramid" in old_shape:
        a, b = (np.asarray(s["pyramid"]["base"], float) for s in (shape, old_shape))
        h1, h0 = float(shape["pyramid"]["height"]), float(old_shape["pyramid"]["height"])
        return np.asarray(p) * np.array([a[0] / b[0], a[1] / b[1], h1 / h0])
    d = np.asarray(p) - old.body.com
    if not np.linalg.norm(d) > 0:
        d = np.array([0.0, 1.0, 0.0])
    hit = raycast(new.body.com, d, new.body.vertices, new.body.faces, new.body.face_normals)
    if hit.hit:
        return hit.point
    _, dist = closest_faces(new.body, new.body.com)
    return np.asarray(new.body.triangles[int(np.argmin(dist))].mean(axis=0))


def carried_onto(
    data: dict[str, Any], old: Scenario, shape: dict[str, Any], base_dir: Any
) -> tuple[dict[str, Any], dict[int, list[float]], Scenario]:
    """Give a scenario dict (a copy to edit) the new ``shape``, each fingertip carried onto it.

    Returns the edited dict, the fingertips' normal hints (for points on an
    edge) and the new shape's scenario without fingers.  Reading the shape may
    take seconds (a big mesh).  Raises ``ScenarioError``.
    """
    data["object"] = {**data["object"], "shape": shape}
    data["object"].pop("inertia", None)
    new = solver.load_scenario({**data, "fingers": []}, base_dir=base_dir)
    old_shape = old.to_dict()["object"]["shape"]
    fingers = []
    hints: dict[int, list[float]] = {}
    for i, f in enumerate(data["fingers"]):
        p = carry_point(np.asarray(f["point"], dtype=float), old, old_shape, new, shape)
        moved = {k: v for k, v in f.items() if k != "normal"}
        moved["point"] = round_point(p)
        fingers.append(moved)
        hints[i] = surface_normal_hint(new, p)
    data["fingers"] = fingers
    return data, hints, new


__all__ = [
    "DRAG_JUMP",
    "GRAB_RADIUS",
    "POINT_DIGITS",
    "SPOT_RAYS",
    "carried_onto",
    "carry_point",
    "drag_hit",
    "fibonacci_directions",
    "free_spot",
    "grabs",
    "round_point",
    "surface_normal_hint",
]
