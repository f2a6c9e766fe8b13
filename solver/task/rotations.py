"""Rotations of the object on the floor: about the vertical, about a line, between two directions.

Everything is (3, 3) float, object to world (x_world = R @ x_object), the
world's z pointing up.  ``axis_angle`` writes a rotation as a scenario's
``pose.rotation`` (axis and degrees), which ``solver.io.scenario.rotation_matrix``
reads back to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.rotation import about_axis

FloatArray = NDArray[np.float64]

UP = np.array([0.0, 0.0, 1.0])
UP.setflags(write=False)


def yaw_matrix(yaw: float) -> FloatArray:
    """(3, 3) float: the rotation by ``yaw`` [rad] about the world's vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of(M: FloatArray) -> float:
    """Return the yaw [rad] of a rotation about the vertical (the nearest one for a rotation that is almost one)."""
    return math.atan2(float(M[1, 0] - M[0, 1]), float(M[0, 0] + M[1, 1]))


def between(u: FloatArray, v: FloatArray) -> FloatArray:
    """(3, 3) float: the least rotation taking unit ``u`` (3,) onto unit ``v`` (3,).

    Opposite vectors turn half a turn about an axis perpendicular to ``u`` (the
    first of x, y that is not almost parallel to it, made perpendicular).
    """
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    v = np.asarray(v, dtype=float) / np.linalg.norm(v)
    c = float(np.clip(u @ v, -1.0, 1.0))
    w = np.cross(u, v)
    s = float(np.linalg.norm(w))
    if s < 1e-12:
        if c > 0.0:
            return np.eye(3)
        ref = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        axis = ref - (ref @ u) * u
        return about_axis(axis / np.linalg.norm(axis), math.pi)
    return about_axis(w / s, math.atan2(s, c))


def angle_between(A: FloatArray, B: FloatArray) -> float:
    """Return the angle [rad] of the rotation taking ``A`` to ``B`` (both (3, 3) rotations)."""
    c = (float(np.trace(A.T @ B)) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, c)))


def axis_angle(R: FloatArray) -> tuple[list[float], float]:
    """Return a rotation (3, 3) as (unit axis, angle in degrees from 0 to 180), as a scenario's ``pose.rotation``.

    The identity is ``([0, 0, 1], 0)``; a half turn takes its axis from the
    largest diagonal entry of (R + I) / 2.
    """
    angle = math.acos(min(1.0, max(-1.0, (float(np.trace(R)) - 1.0) / 2.0)))
    if angle < 1e-12:
        return [0.0, 0.0, 1.0], 0.0
    if math.pi - angle < 1e-6:
        B = (R + np.eye(3)) / 2.0
        j = int(np.argmax(np.diag(B)))
        axis = B[:, j] / math.sqrt(max(float(B[j, j]), 1e-300))
    else:
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * math.sin(angle))
    axis = axis / np.linalg.norm(axis)
    return [float(x) + 0.0 for x in axis], math.degrees(angle)


def wrap(angle: float) -> float:
    """``angle`` [rad] wrapped into (-pi, pi]."""
    out = math.remainder(angle, 2.0 * math.pi)
    return math.pi if out == -math.pi else out


__all__ = ["UP", "about_axis", "angle_between", "axis_angle", "between", "wrap", "yaw_matrix", "yaw_of"]
