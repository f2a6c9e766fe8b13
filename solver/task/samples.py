"""The scenarios of a manipulation's samples: the task's scenario posed, moving and grasped as the sample is.

A sample's scenario (``sample_data``) is the task's scenario as read with the
sample's ``pose.rotation``, its ``motion`` (the primitive's twist, or none at
rest) and the fingers that touch the object there, each with its point,
inward normal, mu and f_max: complete, so ``graspless solve`` re-solves it.

The plans of a scenario depend on its rotation only through the vertical in
the object frame (the floor contacts, gravity's direction): a yaw changes
nothing.  ``solved_data`` is the scenario the planner solves in its place, its
rotation the least one that keeps that vertical (rounded to ``DIGITS``), so
that the samples of a slide, of a pivot, or of one tumble at any yaw share
their plans (memoised by ``key_of``).  Its z equals the sample's own to
rounding (about 1e-12 relative).
"""

from __future__ import annotations

import copy
import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.faces import faces_of
from solver.mechanics.geometry import Body
from solver.task.primitives import DIGITS
from solver.task.rotations import UP, axis_angle, between

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Grasp:
    """Where the fingers are on the object: points (n, 3) [m], inward unit normals (n, 3), body faces (n,)."""

    points: FloatArray
    normals: FloatArray
    faces: tuple[int, ...]

    @property
    def n(self) -> int:
        """Number of fingers."""
        return len(self.faces)

    def key(self) -> tuple[float, ...]:
        """Return a hashable key of the finger points (rounded to 1e-12 m)."""
        return tuple(np.round(self.points, 12).ravel().tolist())

    def moved(self, others: Grasp, fingers: Sequence[int]) -> Grasp:
        """Return a copy of the grasp with ``fingers`` where ``others`` has them."""
        P, N, F = self.points.copy(), self.normals.copy(), list(self.faces)
        for i in fingers:
            P[i], N[i], F[i] = others.points[i], others.normals[i], others.faces[i]
        return Grasp(P, N, tuple(F))

    def differs(self, other: Grasp) -> tuple[int, ...]:
        """Return the fingers whose points differ (by more than 1e-12 m)."""
        d = np.max(np.abs(self.points - other.points), axis=1)
        return tuple(int(i) for i in np.flatnonzero(d > 1e-12))


def grasp_from_points(body: Body, points: FloatArray) -> Grasp:
    """Return the grasp of finger points (n, 3) lying on faces: each finger's nearest face and its inward normal."""
    faces = faces_of(body)
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    F, N = [], []
    for p in P:
        off = [abs(float((p - f.triangles[0, 0]) @ f.normal)) for f in faces]  # from each face's plane
        inside = [k for k, f in enumerate(faces) if _in_face(f, p)]
        k = min(inside or range(len(faces)), key=off.__getitem__)
        F.append(k)
        N.append(-faces[k].normal)
    return Grasp(P.copy(), np.array(N), tuple(F))


def _in_face(face: Any, p: FloatArray) -> bool:
    """``p`` projected on the face's plane lies in one of its triangles (and near the plane)."""
    return bool(face.covers(p, slack=1e-9))


def finger_entries(fingers: Sequence[Mapping[str, Any]], grasp: Grasp, present: Sequence[int]) -> list[dict[str, Any]]:
    """Return a scenario's ``fingers`` list for the fingers ``present``.

    Each finger's point and normal come from the grasp, its mu and f_max from the task's fingers
    (``fingers``: the entries of the scenario as read).
    """
    out = []
    for i in present:
        out.append(
            {
                "point": [float(v) + 0.0 for v in grasp.points[i]],
                "normal": [float(v) + 0.0 for v in grasp.normals[i]],
                "mu": float(fingers[i]["mu"]),
                "f_max": float(fingers[i]["f_max"]),
            }
        )
    return out


def sample_data(
    read: Mapping[str, Any],
    rotation: FloatArray,
    motion: Mapping[str, Any] | None,
    fingers: list[dict[str, Any]],
) -> dict[str, Any]:
    """Return a sample's complete scenario: the task's scenario as read, posed, moving (None: at rest) and grasped."""
    data = copy.deepcopy(dict(read))
    axis, angle = axis_angle(rotation)
    data["pose"] = {"rotation": {"axis": axis, "angle_deg": angle}}
    data["motion"] = {} if motion is None else copy.deepcopy(dict(motion))
    data["fingers"] = copy.deepcopy(fingers)
    return data


def vertical(rotation: FloatArray) -> FloatArray:
    """(3,) float: the world's vertical in the object frame, rounded to ``DIGITS`` and made unit."""
    up = np.round(rotation.T @ UP, DIGITS)
    return np.asarray(up / np.linalg.norm(up))


def solved_data(data: Mapping[str, Any], rotation: FloatArray) -> dict[str, Any]:
    """Return the scenario the planner solves for a sample: ``data`` with the least rotation that keeps its vertical."""
    out = dict(data)
    axis, angle = axis_angle(between(vertical(rotation), UP))
    out["pose"] = {"rotation": {"axis": axis, "angle_deg": angle}}
    return out


def key_of(data: Mapping[str, Any]) -> str:
    """Return a short key of a scenario (its canonical JSON's digest)."""
    return hashlib.sha1(json.dumps(data, sort_keys=True, allow_nan=False).encode()).hexdigest()


__all__ = ["Grasp", "finger_entries", "grasp_from_points", "key_of", "sample_data", "solved_data", "vertical"]
