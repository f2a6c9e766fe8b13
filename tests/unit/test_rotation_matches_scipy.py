"""The scenario reader's rotation (Rodrigues, ``solver.io.scenario.rotation_matrix``) is scipy's ``Rotation``.

The reader keeps its own six lines: importing ``scipy.spatial.transform`` on
every scenario load with a pose would add scipy.spatial to the start-up of
``graspless solve``.  This pins it to the library's answer.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from solver.io.scenario import rotation_matrix

finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.tuples(finite, finite, finite).filter(lambda a: max(map(abs, a)) > 1e-6), st.floats(-1080.0, 1080.0))
def test_rotation_matrix_is_scipys(axis: tuple[float, float, float], angle_deg: float) -> None:
    a = np.array(axis)
    expected = Rotation.from_rotvec(a / np.linalg.norm(a) * math.radians(math.fmod(angle_deg, 360.0))).as_matrix()
    assert np.allclose(rotation_matrix(a, angle_deg), expected, rtol=0.0, atol=1e-13)


def test_the_papers_tumble_is_scipys_to_the_last_bit() -> None:
    a = np.array([0.0, 1.0, 0.0])
    assert np.array_equal(rotation_matrix(a, 30.0), Rotation.from_rotvec(a * math.radians(30.0)).as_matrix())
