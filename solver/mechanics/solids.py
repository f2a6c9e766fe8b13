"""Boxes and pyramids in closed form: their triangles and mass properties without a mesh library.

The triangles are those of trimesh's ``creation.box`` and of
``geometry.pyramid_mesh`` (same vertex and face order, so contacts, drawing
and the plan file are unchanged); the mass properties are the textbook ones
for uniform density.  A given ``inertia`` replaces the computed one, as for
meshes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.mechanics.geometry import Body, check_extent
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

#: Corners of the unit box in trimesh's order (x slowest, z fastest), from -1/2 to 1/2.
_BOX_CORNERS = (
    np.array(
        [[-1, -1, -1], [-1, -1, 1], [-1, 1, -1], [-1, 1, 1], [1, -1, -1], [1, -1, 1], [1, 1, -1], [1, 1, 1]],
        dtype=float,
    )
    / 2.0
)
#: Triangles of the box, counter-clockwise seen from outside, as trimesh's ``creation.box``.
_BOX_FACES = np.array(
    [
        [1, 3, 0],
        [4, 1, 0],
        [0, 3, 2],
        [2, 4, 0],
        [1, 7, 3],
        [5, 1, 4],
        [5, 7, 1],
        [3, 7, 2],
        [6, 4, 2],
        [2, 7, 6],
        [6, 5, 4],
        [7, 5, 6],
    ],
    dtype=np.int64,
)
#: Triangles of the pyramid (base corners 0..3, apex 4), as ``geometry.pyramid_mesh``.
_PYRAMID_FACES = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]], dtype=np.int64)


def _normals(vertices: FloatArray, faces: NDArray[np.int64]) -> FloatArray:
    """(F, 3) outward unit normals of counter-clockwise triangles."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return n / np.linalg.norm(n, axis=1)[:, None]


def _body(
    vertices: FloatArray,
    faces: NDArray[np.int64],
    mass: float,
    com: FloatArray,
    J: FloatArray,
    volume: float,
    key: str,
    tol: Tolerances,
) -> Body:
    """Make the body, refused as a mesh would be when it is beyond the limits or flat (``tol.degenerate``)."""
    extent = check_extent(vertices, key)
    tri = vertices[faces]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if volume <= tol.degenerate * extent**3:
        raise ScenarioError(key, f"zero-volume mesh (volume {volume:.3g} m^3)")
    if np.any(areas <= tol.degenerate * extent**2):  # as a mesh's zero-area faces, which leave it open
        raise ScenarioError(
            key,
            f"too flat: a face of {float(areas.min()):.3g} m^2 has no area against the "
            f"object's size {extent:g} m (Tolerances.degenerate)",
        )
    J = 0.5 * (J + J.T)
    return Body(
        vertices=vertices,
        faces=faces,
        face_normals=_normals(vertices, faces),
        hull_vertices=vertices.copy(),
        mass=float(mass),
        com=com,
        inertia=J,
        extent=extent,
        volume=volume,
    )


def box_body(
    size: FloatArray,
    mass: float,
    inertia: FloatArray | None = None,
    key: str = "object.shape",
    tol: Tolerances = DEFAULT,
) -> Body:
    """Return a box of edges ``size`` (3,) [m] centred on the origin, mass ``mass`` [kg].

    J = M/12 diag(b^2 + c^2, a^2 + c^2, a^2 + b^2) [kg m^2] about the centre (the origin).
    """
    a, b, c = (float(v) for v in size)
    vertices = _BOX_CORNERS * np.array([a, b, c])
    J = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    if inertia is not None:
        J = np.asarray(inertia, dtype=float)
    return _body(vertices, _BOX_FACES.copy(), mass, np.zeros(3), J, a * b * c, key, tol)


def pyramid_body(
    base: FloatArray,
    height: float,
    mass: float,
    inertia: FloatArray | None = None,
    key: str = "object.shape",
    tol: Tolerances = DEFAULT,
) -> Body:
    """Return a right pyramid, base ``base`` (a, b) [m] in z = -h/4, apex at (0, 0, 3h/4), mass ``mass`` [kg].

    Its centre of mass is the origin; V = a b h / 3 and, about the centre,
    J = M diag(b^2/20 + 3h^2/80, a^2/20 + 3h^2/80, (a^2 + b^2)/20) [kg m^2].
    """
    a, b, h = float(base[0]), float(base[1]), float(height)
    zb = -h / 4.0
    vertices = np.array(
        [[-a / 2, -b / 2, zb], [a / 2, -b / 2, zb], [a / 2, b / 2, zb], [-a / 2, b / 2, zb], [0.0, 0.0, 0.75 * h]]
    )
    J = mass * np.diag([b * b / 20.0 + 3.0 * h * h / 80.0, a * a / 20.0 + 3.0 * h * h / 80.0, (a * a + b * b) / 20.0])
    if inertia is not None:
        J = np.asarray(inertia, dtype=float)
    return _body(vertices, _PYRAMID_FACES.copy(), mass, np.zeros(3), J, a * b * h / 3.0, key, tol)
