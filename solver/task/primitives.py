"""Manipulation primitives on the floor: a slide, a tumble about a floor edge, a pivot about a floor vertex.

Each primitive is kinematics only: where the object is at each sample
(rotation, position), its desired twist in the object frame, and what stays
unchanged along it.  Whether fingers can carry it out is for the plans of its
samples (``solver.task.samples``) to say.

- **slide**: the object translates along the floor on its resting face by a
  vector (x, y) [m]; every floor contact slides.  Two samples, start and end:
  the object frame sees the same scenario all along.
- **tumble**: the object turns about one edge of its resting face, which stays
  on the floor, until the facet across the edge is down: samples every
  ``step`` of the turn from the lift-off (0) on, and a last one at rest on the
  new face (the landing: the turn would push the new face into the floor).
- **pivot**: the object turns about the vertical line through one vertex of
  its resting face by an angle (a yaw change); that vertex stays, the others
  slide.  Samples every ``step`` of the turn.

The twist is constant in the object frame along every primitive (an edge or
a vertical line fixed in the object), at unit speed: 1 m/s, 1 rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.geometry import Body
from solver.task.floor import Pose, pose_of, resting_faces, rotation_of, world_points
from solver.task.rotations import UP, about_axis, wrap, yaw_matrix

FloatArray = NDArray[np.float64]

KINDS = ("slide", "tumble", "pivot")
#: Digits the object-frame twist is rounded to (so that a primitive's samples share their scenarios).
DIGITS = 12


@dataclass(frozen=True, eq=False)
class SamplePose:
    """Where the object is at one sample: rotation (3, 3), position (x, y) [m]; ``moving`` False at rest.

    ``turned`` [rad]: how far a tumble or pivot has turned (0 for a slide).
    """

    rotation: FloatArray
    position: tuple[float, float]
    moving: bool
    turned: float = 0.0


@dataclass(frozen=True, eq=False)
class Primitive:
    """One primitive: its kind, start and end poses, object-frame twist and samples.

    Attributes
    ----------
    kind : str
        ``slide``, ``tumble`` or ``pivot``.
    start, end : Pose
    linear, angular, about : (3,) float
        The twist, object frame [m/s], [rad/s], and the point [m] the turn is about.
    samples : tuple of SamplePose
    floor_faces : tuple of int
        Body faces (``faces_of``) that touch the floor at some sample: no finger may be on them.
    mechanics : tuple
        What the samples' plans depend on besides the fingers (the resting face, the edge or vertex,
        the object-frame direction): equal keys, equal plans, whatever the yaw and position.
    detail : dict
        For the manipulation file: the edge, the vector or the vertex, the angle.
    """

    kind: str
    start: Pose
    end: Pose
    linear: FloatArray
    angular: FloatArray
    about: FloatArray
    samples: tuple[SamplePose, ...]
    floor_faces: tuple[int, ...]
    mechanics: tuple[Any, ...]
    detail: dict[str, Any] = field(default_factory=dict)

    def motion(self) -> dict[str, list[float]]:
        """Return the scenario's ``motion`` while the object moves."""
        return {"linear": self.linear.tolist(), "angular": self.angular.tolist(), "about": self.about.tolist()}


def _rounded(v: FloatArray) -> FloatArray:
    return np.round(np.asarray(v, dtype=float), DIGITS) + 0.0


def _steps(angle: float, step: float) -> int:
    return max(1, math.ceil(abs(angle) / step - 1e-9))


def _faces_on_floor(body: Body, facets: tuple[int, ...]) -> tuple[int, ...]:
    faces = resting_faces(body)
    return tuple(sorted({faces[f].face for f in facets if faces[f].face is not None}))  # type: ignore[misc]


def slide(body: Body, pose: Pose, vector: tuple[float, float]) -> Primitive:
    """Build the slide from ``pose`` by ``vector`` (x, y) [m] along the floor."""
    R = rotation_of(body, pose)
    d = np.array([vector[0], vector[1], 0.0])
    length = float(np.linalg.norm(d))
    if not length > 0.0:
        raise ValueError("a slide needs a non-zero vector")
    linear = _rounded(R.T @ (d / length))
    end = Pose(pose.face, pose.yaw, (pose.position[0] + float(d[0]), pose.position[1] + float(d[1])))
    samples = (SamplePose(R, pose.position, True), SamplePose(R, end.position, True))
    key = ("slide", pose.face, tuple(linear.tolist()))
    detail = {"vector": [float(d[0]), float(d[1])], "distance": length}
    zero = np.zeros(3)
    return Primitive(
        "slide", pose, end, linear, zero, body.com.copy(), samples, _faces_on_floor(body, (pose.face,)), key, detail
    )


def tumble_axis(body: Body, pose: Pose, edge: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(world axis (3,), its point on the floor (3,), object-frame axis (3,)) of the tumble about ``edge``.

    The axis runs along the edge, turned so that a positive turn lifts the resting face off the floor.
    """
    face = resting_faces(body)[pose.face]
    e = face.edges[edge]
    R = rotation_of(body, pose)
    A, B, C = world_points(body, R, pose.position, np.array([e.a, e.b, face.vertices.mean(axis=0)]))
    u = (B - A) / np.linalg.norm(B - A)
    if float(np.cross(u, C - A)[2]) < 0.0:
        u = -u
    return u, A, R.T @ u


def tumble(body: Body, pose: Pose, edge: int, step: float) -> Primitive:
    """Build the tumble from ``pose`` about floor edge ``edge`` of its face onto the facet across it.

    Samples every ``step`` [rad] or less from the lift-off, the last one at rest on the new face.
    Raises ValueError when the object cannot rest on that facet.
    """
    face = resting_faces(body)[pose.face]
    e = face.edges[edge]
    if e.to_face is None:
        raise ValueError(f"the object cannot rest on the facet across edge {edge}")
    u, A, axis = tumble_axis(body, pose, edge)
    R0 = rotation_of(body, pose)
    O0 = world_points(body, R0, pose.position, np.zeros((1, 3)))[0]
    count = _steps(e.angle, step)
    samples = []
    for k in range(count + 1):
        phi = e.angle * k / count
        turn = about_axis(u, phi)
        origin = A + turn @ (O0 - A)
        samples.append(SamplePose(turn @ R0, (float(origin[0]), float(origin[1])), k < count, phi))
    landed, _off = pose_of(body, samples[-1].rotation, samples[-1].position)
    end = Pose(e.to_face, landed.yaw, landed.position)
    samples[-1] = SamplePose(rotation_of(body, end), end.position, False, e.angle)
    a = _rounded(e.a)  # a point of the axis
    detail = {
        "edge": [e.a.tolist(), e.b.tolist()],
        "from_face": face.face,
        "to_face": resting_faces(body)[e.to_face].face,
        "angle_deg": math.degrees(e.angle),
    }
    key = ("tumble", pose.face, edge, count)
    floor = _faces_on_floor(body, (pose.face, e.to_face))
    return Primitive("tumble", pose, end, np.zeros(3), _rounded(axis), a, tuple(samples), floor, key, detail)


def pivot(body: Body, pose: Pose, vertex: int, angle: float, step: float) -> Primitive:
    """Build the pivot from ``pose`` by ``angle`` [rad] about a vertex of its resting face.

    The object turns about the vertical through vertex ``vertex`` of the face, counter-clockwise seen from
    above for a positive angle; samples every ``step`` [rad] or less.
    """
    face = resting_faces(body)[pose.face]
    v = face.vertices[vertex]
    R0 = rotation_of(body, pose)
    V, O0 = world_points(body, R0, pose.position, np.array([v, np.zeros(3)]))
    sign = 1.0 if angle > 0 else -1.0
    count = _steps(angle, step)
    samples = []
    for k in range(count + 1):
        a = angle * k / count
        turn = yaw_matrix(a)
        origin = V + turn @ (O0 - V)
        samples.append(SamplePose(turn @ R0, (float(origin[0]), float(origin[1])), True, a))
    end = Pose(pose.face, wrap(pose.yaw + angle), samples[-1].position)
    samples[-1] = SamplePose(rotation_of(body, end), end.position, True, angle)
    axis = _rounded(R0.T @ (sign * UP))
    detail = {"vertex": v.tolist(), "angle_deg": math.degrees(angle)}
    key = ("pivot", pose.face, vertex, sign)
    floor = _faces_on_floor(body, (pose.face,))
    return Primitive("pivot", pose, end, np.zeros(3), axis, _rounded(v), tuple(samples), floor, key, detail)


__all__ = ["DIGITS", "KINDS", "Primitive", "SamplePose", "pivot", "slide", "tumble", "tumble_axis"]
