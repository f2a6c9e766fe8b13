"""Object geometry: the polyhedron of a scenario and its mass properties.

Shapes of ``graspless-scenario/1`` (box, pyramid, vertex/face mesh, mesh file)
become a closed triangle mesh with uniform density.  Everything here is in the
object frame, in metres, kilograms and kg m^2.  Boxes and pyramids are built
in closed form (``solver.mechanics.solids``); only general meshes need trimesh,
which is imported where they are checked, so solving a box never loads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.limits import MAX_COORDINATE, MAX_FACES, MAX_VERTICES, MIN_EXTENT, limits
from solver.tolerances import DEFAULT, Tolerances

if TYPE_CHECKING:
    import trimesh

FloatArray = NDArray[np.float64]

__all__ = [
    "MAX_COORDINATE",
    "MAX_FACES",
    "MAX_VERTICES",
    "MIN_EXTENT",
    "Body",
    "body_from_mesh",
    "box_mesh",
    "check_extent",
    "closest_faces",
    "closest_points_on_triangles",
    "cross3",
    "pyramid_mesh",
    "robust_norm",
]


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid polyhedron with uniform density.

    Attributes
    ----------
    vertices : (V, 3) float
        Mesh vertices in the object frame [m].
    faces : (F, 3) int
        Triangles, counter-clockwise seen from outside.
    face_normals : (F, 3) float
        Outward unit normals of the triangles.
    hull_vertices : (H, 3) float
        Vertices of the convex hull [m].
    mass : float
        M [kg].
    com : (3,) float
        Centre of mass in the object frame [m].
    inertia : (3, 3) float
        J, inertia tensor about the centre of mass, object axes [kg m^2].
    extent : float
        Largest edge of the axis-aligned bounding box [m].
    volume : float
        [m^3].
    """

    vertices: FloatArray
    faces: NDArray[np.int64]
    face_normals: FloatArray
    hull_vertices: FloatArray
    mass: float
    com: FloatArray
    inertia: FloatArray
    extent: float
    volume: float

    @property
    def triangles(self) -> FloatArray:
        """(F, 3, 3) float: the corners of every triangle [m]."""
        return self.vertices[self.faces]


def box_mesh(size: FloatArray) -> trimesh.Trimesh:
    """Return a box centred on the origin with edges ``size`` (3,) along the axes (as trimesh's ``box``)."""
    import trimesh

    return trimesh.creation.box(extents=np.asarray(size, dtype=float))


def pyramid_mesh(base: FloatArray, height: float) -> trimesh.Trimesh:
    """Return a right pyramid: base (a, b) in z = -h/4, apex at (0, 0, 3h/4).

    Its centre of mass is the origin.
    """
    import trimesh

    a, b = float(base[0]) / 2.0, float(base[1]) / 2.0
    zb = -height / 4.0
    points = np.array([[-a, -b, zb], [a, -b, zb], [a, b, zb], [-a, b, zb], [0.0, 0.0, 0.75 * height]])
    faces = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    return trimesh.Trimesh(points, faces, process=False)


def _check_size(mesh: trimesh.Trimesh, key: str) -> None:
    """Refuse a mesh beyond ``MAX_VERTICES`` or ``MAX_FACES``, or with too few faces to be closed."""
    lim = limits()
    if len(mesh.vertices) > lim.max_vertices:
        raise ScenarioError(
            key, f"{len(mesh.vertices)} vertices, more than the limit MAX_VERTICES = {lim.max_vertices}"
        )
    if len(mesh.faces) > lim.max_faces:
        raise ScenarioError(key, f"{len(mesh.faces)} faces, more than the limit MAX_FACES = {lim.max_faces}")
    if len(mesh.faces) < 4:
        raise ScenarioError(key, f"a closed mesh needs at least 4 faces, got {len(mesh.faces)}")


def _closed(mesh: trimesh.Trimesh, vertices: FloatArray, extent: float, key: str, tol: Tolerances) -> trimesh.Trimesh:
    """Return the mesh without its zero-area faces, refused unless it is closed and consistently oriented."""
    import trimesh

    # Zero-area triangles carry no normal: drop them, they change nothing else.
    areas = np.asarray(mesh.area_faces)
    keep = areas > tol.degenerate * extent**2
    if not np.all(keep):
        if mesh.is_watertight and abs(float(mesh.volume)) <= tol.degenerate * extent**3:
            raise ScenarioError(key, f"zero-volume mesh (volume {float(mesh.volume):.3g} m^3)")
        mesh = trimesh.Trimesh(vertices, np.asarray(mesh.faces)[keep], process=False)
        if not mesh.is_watertight:
            raise ScenarioError(key, "the mesh is not closed (watertight) without its zero-area faces")
    if not mesh.is_watertight:
        raise ScenarioError(key, "the mesh is not closed (watertight); every edge must join two faces")
    if not mesh.is_winding_consistent:
        raise ScenarioError(key, "the mesh's faces are not consistently oriented")
    return mesh


def body_from_mesh(
    mesh: trimesh.Trimesh,
    mass: float,
    key: str = "object.shape",
    inertia: FloatArray | None = None,
    tol: Tolerances = DEFAULT,
) -> Body:
    """Check a closed mesh and give it uniform density and mass ``mass``.

    Raises ``ScenarioError`` (naming ``key``) for an open, degenerate or
    oversized mesh, or one beyond ``MAX_COORDINATE`` / below ``MIN_EXTENT``.
    Zero-area faces are dropped (they carry no normal); a mesh that is then no
    longer closed is refused.  Self-intersection is not detected: such a mesh
    gets the mass properties of its signed volume, or is refused when that
    volume is zero.
    """
    import trimesh

    _check_size(mesh, key)
    vertices = np.asarray(mesh.vertices, dtype=float)
    extent = check_extent(vertices, key)
    mesh = _closed(mesh, vertices, extent, key, tol)
    volume = float(mesh.volume)
    if abs(volume) <= tol.degenerate * extent**3:
        raise ScenarioError(key, f"zero-volume mesh (volume {volume:.3g} m^3)")
    if volume < 0.0:  # inside-out: flip every face so normals point outward
        mesh = trimesh.Trimesh(vertices, np.asarray(mesh.faces)[:, ::-1], process=False)
        volume = -volume
    mesh.density = mass / volume
    com = np.asarray(mesh.center_mass, dtype=float)
    J = np.asarray(mesh.moment_inertia, dtype=float) if inertia is None else np.asarray(inertia, float)
    J = 0.5 * (J + J.T)
    try:
        hull = mesh.convex_hull
    except Exception as exc:  # qhull on nearly flat input
        raise ScenarioError(key, f"no convex hull: {str(exc)[:200]}") from None
    return Body(
        vertices=np.asarray(mesh.vertices, dtype=float),
        faces=np.asarray(mesh.faces, dtype=np.int64),
        face_normals=np.asarray(mesh.face_normals, dtype=float),
        hull_vertices=np.asarray(hull.vertices, dtype=float),
        mass=float(mass),
        com=com,
        inertia=J,
        extent=extent,
        volume=volume,
    )


def check_extent(vertices: FloatArray, key: str) -> float:
    """Return the largest bounding-box edge [m] of finite ``vertices`` (V, 3), checked against the limits.

    Every coordinate within ``MAX_COORDINATE``, the extent at least ``MIN_EXTENT``.
    """
    lim = limits()
    if not np.all(np.isfinite(vertices)):
        raise ScenarioError(key, "vertices must be finite numbers")
    reach = float(np.max(np.abs(vertices)))
    if reach > lim.max_coordinate:
        raise ScenarioError(
            key, f"a vertex coordinate is {reach:g} m, more than the limit MAX_COORDINATE = {lim.max_coordinate:g} m"
        )
    extent = float(np.max(np.ptp(vertices, axis=0)))
    if not extent > 0.0:
        raise ScenarioError(key, "zero-size mesh")
    if extent < lim.min_extent:
        raise ScenarioError(
            key, f"the object is {extent:g} m across, less than the limit MIN_EXTENT = {lim.min_extent:g} m"
        )
    return extent


def cross3(a: FloatArray, b: FloatArray) -> FloatArray:
    """Return a x b of two (3,) vectors: the products and differences of ``np.cross``, without its overhead."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def robust_norm(v: FloatArray) -> float:
    """|v| without overflow or underflow for finite ``v`` (1e300 or 1e-300 components); 0.0 for NaN.

    ``math.hypot`` scales internally, and costs a tenth of numpy's norm on a 3-vector.
    """
    r = math.hypot(*np.ravel(v).tolist())
    return r if r > 0.0 else 0.0


def closest_points_on_triangles(tri: FloatArray, p: FloatArray) -> FloatArray:
    """(F, 3) float: the point of each triangle ``tri`` (F, 3, 3) closest to ``p`` (3,) [m].

    Ericson's region test (Real-Time Collision Detection, 5.1.5), vectorised
    over the triangles: the closest point is a corner, a point of an edge or of
    the inside, told apart by the signs of the barycentric quantities.  The
    triangles must not be degenerate (zero-area faces are dropped on reading).
    """
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, ac = b - a, c - a
    ap, bp, cp = p - a, p - b, p - c
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = 1.0 / (va + vb + vc)
        # (condition, closest point) by region, first match wins, as Ericson's early returns
        regions = [
            (d1 <= 0.0) & (d2 <= 0.0),
            (d3 >= 0.0) & (d4 <= d3),
            (vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0),
            (d6 >= 0.0) & (d5 <= d6),
            (vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0),
            (va <= 0.0) & (d4 >= d3) & (d5 >= d6),
        ]
        points = [
            a,
            b,
            a + (d1 / (d1 - d3))[:, None] * ab,
            c,
            a + (d2 / (d2 - d6))[:, None] * ac,
            b + ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None] * (c - b),
        ]
        out = a + ab * (vb * inside)[:, None] + ac * (vc * inside)[:, None]
    for cond, q in zip(reversed(regions), reversed(points)):
        out = np.where(cond[:, None], q, out)
    return out


def closest_faces(body: Body, point: FloatArray) -> tuple[float, FloatArray]:
    """Distance from ``point`` (3,) to the surface and the distance to each face.

    Returns ``(d_min, d)`` with ``d : (F,) float`` [m].
    """
    p = np.asarray(point, dtype=float)
    closest = closest_points_on_triangles(body.triangles, p)
    d = np.linalg.norm(closest - p[None, :], axis=1)
    return float(d.min()), d
