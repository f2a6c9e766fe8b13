"""Ray casting against a triangle mesh: a vectorised Moller-Trumbore test in numpy.

Used by the planner to keep a dragged fingertip on the object's surface:
the pointer ray (camera position through the pointer) is brought into the
object frame and intersected with every triangle at once.  Pure numpy, no
spatial index: the test is O(F) per ray, which the few thousand triangles of
a typical object afford on every drag update.

Everything is in the frame the triangles are given in (the object frame for a
``Body``); ``to_object_frame`` converts a world ray with the object's pose
(x_world = rotation @ x_object + position).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Relative tolerance of the barycentric tests (lets a ray through a shared edge hit one of its faces).
EDGE_EPS = 1e-9
#: Relative size under which the ray is taken as parallel to a triangle.
PARALLEL_EPS = 1e-12


@dataclass(frozen=True, eq=False)
class RayHit:
    """Result of a ray cast.

    hit : bool
        Whether the ray meets a triangle in front of its origin.
    point : (3,) float
        The nearest intersection [m] (NaN when ``hit`` is False).
    face : int
        Index of the triangle hit (-1 when ``hit`` is False).
    normal : (3,) float
        Inward unit normal of that triangle (the opposite of its outward,
        counter-clockwise normal; NaN when ``hit`` is False).
    distance : float
        Ray parameter t of the hit, in units of the direction's length (inf
        when ``hit`` is False).
    """

    hit: bool
    point: FloatArray
    face: int
    normal: FloatArray
    distance: float


def _miss() -> RayHit:
    nan = np.full(3, np.nan)
    return RayHit(False, nan, -1, nan.copy(), float("inf"))


def _inward(V: FloatArray, F: NDArray[np.int64], face_normals: FloatArray | None, k: int) -> FloatArray:
    """Return the inward unit normal of triangle ``k`` (from ``face_normals``, else from its winding)."""
    if face_normals is not None:
        outward = np.asarray(face_normals, dtype=float)[k]
    else:
        a, b, c = V[F[k]]
        outward = np.cross(b - a, c - a)
    return -(outward / np.linalg.norm(outward))


def ray_triangles(origin: FloatArray, direction: FloatArray, triangles: FloatArray) -> FloatArray:
    """Ray parameters t of the hits with every triangle (Moller-Trumbore), vectorised.

    Parameters
    ----------
    origin, direction : (3,) float
        The ray origin + t direction, t >= 0.
    triangles : (F, 3, 3) float
        Corners of each triangle.

    Returns
    -------
    t : (F,) float
        The ray parameter of the hit with each triangle, ``inf`` where the
        ray misses it (parallel, outside the triangle, or behind the origin).
        Both sides of a triangle count (no back-face culling).
    """
    o = np.asarray(origin, dtype=float).reshape(3)
    d = np.asarray(direction, dtype=float).reshape(3)
    tri = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    v0 = tri[:, 0, :]
    e1 = tri[:, 1, :] - v0
    e2 = tri[:, 2, :] - v0
    p = np.cross(d[None, :], e2)
    det = np.einsum("ij,ij->i", e1, p)
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1) * float(np.linalg.norm(d))
    ok = np.abs(det) > PARALLEL_EPS * np.maximum(scale, 1e-300)
    inv = np.zeros_like(det)
    inv[ok] = 1.0 / det[ok]
    s = o[None, :] - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    ok &= (u >= -EDGE_EPS) & (v >= -EDGE_EPS) & (u + v <= 1.0 + EDGE_EPS) & (t >= 0.0)
    return np.where(ok, t, np.inf)


def raycast(
    origin: FloatArray,
    direction: FloatArray,
    vertices: FloatArray,
    faces: NDArray[np.integer],
    face_normals: FloatArray | None = None,
) -> RayHit:
    """Return the nearest hit of the ray ``origin + t direction`` (t >= 0) with a triangle mesh.

    Parameters
    ----------
    origin, direction : (3,) float
        Ray, in the mesh's frame; ``direction`` need not be unit.
    vertices : (V, 3) float
    faces : (F, 3) int
    face_normals : (F, 3) float, optional
        Outward unit normals (a ``Body``'s); computed from the winding when
        not given (counter-clockwise seen from outside).
    """
    d = np.asarray(direction, dtype=float).reshape(3)
    if not np.all(np.isfinite(d)) or not float(np.linalg.norm(d)) > 0.0:
        return _miss()
    o = np.asarray(origin, dtype=float).reshape(3)
    if not np.all(np.isfinite(o)):
        return _miss()
    V = np.asarray(vertices, dtype=float)
    F = np.asarray(faces, dtype=np.int64)
    if len(F) == 0:
        return _miss()
    t = ray_triangles(o, d, V[F])
    k = int(np.argmin(t))
    if not np.isfinite(t[k]):
        return _miss()
    return RayHit(True, o + t[k] * d, k, _inward(V, F, face_normals, k), float(t[k]))


def raycast_near(
    origin: FloatArray,
    direction: FloatArray,
    vertices: FloatArray,
    faces: NDArray[np.integer],
    face_normals: FloatArray | None,
    near: FloatArray,
    jump: float = np.inf,
) -> RayHit:
    """Return the hit of the ray with a triangle mesh that lies nearest to the point ``near`` (not the first).

    For a dragged fingertip ``near`` is where the finger is: where the object
    is translucent, the pointer ray meets the face in front first, but the
    finger on the back face should stay on its own face and cross an edge
    only where the pointer leaves that face (then the nearest hit is on the
    neighbouring face).  Same parameters as ``raycast`` plus ``near`` : (3,)
    float, in the mesh's frame [m], and ``jump`` [m]: when every hit is
    farther than this from ``near`` the pointer has jumped (it was not
    dragged there), and the first hit, the face under the pointer, is taken.
    """
    d = np.asarray(direction, dtype=float).reshape(3)
    o = np.asarray(origin, dtype=float).reshape(3)
    q = np.asarray(near, dtype=float).reshape(3)
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(o)) and float(np.linalg.norm(d)) > 0.0):
        return _miss()
    if not np.all(np.isfinite(q)):
        return raycast(o, d, vertices, faces, face_normals)
    V = np.asarray(vertices, dtype=float)
    F = np.asarray(faces, dtype=np.int64)
    if len(F) == 0:
        return _miss()
    t = ray_triangles(o, d, V[F])
    hit = np.flatnonzero(np.isfinite(t))
    if len(hit) == 0:
        return _miss()
    points = o[None, :] + t[hit, None] * d[None, :]
    dist = np.linalg.norm(points - q[None, :], axis=1)
    j = int(np.argmin(dist))
    if dist[j] > jump:
        j = int(np.argmin(t[hit]))
    k = int(hit[j])
    return RayHit(True, points[j], k, _inward(V, F, face_normals, k), float(t[k]))


def to_object_frame(
    origin_world: FloatArray, through_world: FloatArray, rotation: FloatArray, position: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Bring a world ray from ``origin_world`` through ``through_world`` into the object frame.

    The object's pose is x_world = rotation @ x_object + position.  Returns
    ``(origin, direction)`` in the object frame.
    """
    R = np.asarray(rotation, dtype=float)
    t = np.asarray(position, dtype=float).reshape(3)
    o = R.T @ (np.asarray(origin_world, dtype=float).reshape(3) - t)
    p = R.T @ (np.asarray(through_world, dtype=float).reshape(3) - t)
    return o, p - o


__all__ = ["RayHit", "ray_triangles", "raycast", "raycast_near", "to_object_frame"]
