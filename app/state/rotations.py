"""The app's one rotation helper: conversions between rotation matrices, quaternions and axis-angle pairs.

Everything goes through scipy's ``Rotation`` (no hand-written quaternion or
Rodrigues code in the app).  Quaternions are (w, x, y, z), the order viser's
scene nodes take, with w >= 0.

Building a ``Rotation`` costs far more than the arithmetic it does, and every
drawn plan converts the object's pose; the pose changes only when the tilt
does (never during a drag), so the conversion of a matrix is kept
(``wxyz_of_matrix``, a small cache by the matrix's bytes).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

FloatArray = NDArray[np.float64]

#: Rotations by less than this angle [rad] count as none (their axis is not defined).
NO_ANGLE = 1e-12


def _positive_w(q: FloatArray) -> FloatArray:
    """Flip each quaternion (rows of ``q``) whose w is negative: the same rotation, a unique sign."""
    q = np.asarray(q, dtype=float)
    return np.where(q[..., :1] < 0.0, -q, q)


#: Rotation matrices whose quaternion is kept (the poses a few browsers show).
KEPT_POSES = 64


@functools.lru_cache(maxsize=KEPT_POSES)
def _wxyz_of_bytes(matrix: bytes) -> tuple[float, ...]:
    R = np.frombuffer(matrix, dtype=np.float64).reshape(3, 3)
    return tuple(float(v) for v in _positive_w(Rotation.from_matrix(R).as_quat(scalar_first=True)))


def wxyz_of_matrix(R: FloatArray) -> FloatArray:
    """Return the unit quaternion (w, x, y, z), w >= 0, of a rotation matrix.

    Parameters
    ----------
    R : (3, 3) float
        A rotation matrix (x_world = R @ x_object).

    Returns
    -------
    (4,) float
        A new array (the conversion of the same matrix is kept: see the module docstring).
    """
    return np.array(_wxyz_of_bytes(np.ascontiguousarray(R, dtype=np.float64).tobytes()))


def wxyz_turning_z_to(normals: FloatArray) -> FloatArray:
    """Return the quaternions (w, x, y, z) of the shortest rotations taking +z to each unit normal.

    Parameters
    ----------
    normals : (N, 3) float
        Unit vectors.

    Returns
    -------
    (N, 4) float
        A normal opposite to +z gets the half turn about x.
    """
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    axis = np.cross(np.array([0.0, 0.0, 1.0]), n)
    sin = np.linalg.norm(axis, axis=1)
    angle = np.arctan2(sin, n[:, 2])
    unit = np.where(sin[:, None] > NO_ANGLE, axis / np.maximum(sin, NO_ANGLE)[:, None], [1.0, 0.0, 0.0])
    return _positive_w(Rotation.from_rotvec(unit * angle[:, None]).as_quat(scalar_first=True))


def turned_about(axis_world: FloatArray, angle_deg: float, R0: FloatArray) -> tuple[list[float], float]:
    """Return the axis and angle [deg] of the rotation ``Rot(axis_world, angle_deg) @ R0``.

    Parameters
    ----------
    axis_world : (3,) float
        The axis of the extra turn, world frame (any length but zero).
    angle_deg : float
        The extra turn [deg], right-handed about ``axis_world``.
    R0 : (3, 3) float
        The rotation turned.

    Returns
    -------
    axis : list of 3 float
        Unit axis of the product (``[0, 0, 1]`` when it is no rotation).
    angle : float
        Its angle [deg], in [0, 180].
    """
    a = np.asarray(axis_world, dtype=float)
    turn = Rotation.from_rotvec(a / np.linalg.norm(a) * math.radians(angle_deg))
    rotvec = (turn * Rotation.from_matrix(np.asarray(R0, dtype=float))).as_rotvec()
    angle = float(np.linalg.norm(rotvec))
    if angle < NO_ANGLE:
        return [0.0, 0.0, 1.0], 0.0
    return [float(v) + 0.0 for v in rotvec / angle], math.degrees(angle)


__all__ = ["KEPT_POSES", "NO_ANGLE", "turned_about", "wxyz_of_matrix", "wxyz_turning_z_to"]
