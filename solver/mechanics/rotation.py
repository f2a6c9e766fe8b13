"""Rotations by an axis and an angle (Rodrigues' formula), the one copy solver/ uses.

scipy's ``Rotation`` would do the same, but importing ``scipy.spatial`` costs
about 0.15-0.18 s on an idle machine (0.6 s on a busy one) that ``graspless solve``
otherwise never pays (the start-up budget of ``tests/unit/test_imports.py``);
the app, which imports it anyway, uses scipy's (``app/state/rotations.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def about_axis(axis: FloatArray, angle: float) -> FloatArray:
    """(3, 3) float: the rotation by ``angle`` [rad] about the unit ``axis`` (3,) (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)
