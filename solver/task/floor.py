"""The object's states on the floor: the faces it can rest on, its pose on one, and where it stands.

The object rests on a facet of its convex hull (for a convex polyhedron, one
of its faces): a **resting face**, stable when the centre of mass lies over it
(its projection inside the facet, away from the facet's edges).  On a resting
face f the object's rotation is ``yaw_matrix(yaw) @ face.rotation``:
``face.rotation`` is the least rotation that turns the facet's outward normal
straight down, and the yaw turns the object about the vertical.  Its
``position`` is where the object frame's origin stands over the floor
(world x, y) [m]; the floor is world z = 0 under the lowest vertex.

Each resting face lists its **floor edges**: the edges of the facet, each
with the facet across it and the angle a tumble about the edge turns
through (pi minus the dihedral angle) to put that facet down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.faces import faces_of
from solver.mechanics.geometry import Body
from solver.task.rotations import UP, angle_between, between, yaw_matrix, yaw_of

FloatArray = NDArray[np.float64]

#: Hull triangles whose planes agree to this (normal components, and offsets relative to the extent) are
#: one facet; hull vertices this close to a facet's plane (relative) lie on it.
COPLANAR = 1e-9
#: The centre of mass must project at least this far (relative to the extent) inside a facet for the
#: object to rest on it.
RESTING_MARGIN = 1e-6


@dataclass(frozen=True, eq=False)
class FloorEdge:
    """An edge of a resting face: a tumble about it puts ``to_face`` down.

    ``a``, ``b`` : (3,) float, its ends, object frame [m]; ``to_face``: the
    index of the resting face across it (None when the object cannot rest
    there: the facet is not stable); ``angle`` [rad]: what the tumble turns
    through.
    """

    a: FloatArray
    b: FloatArray
    to_face: int | None
    to_facet: int
    angle: float


@dataclass(frozen=True, eq=False)
class RestingFace:
    """A facet of the convex hull the object can stand on.

    Attributes
    ----------
    index : int
        Position among the body's facets (``resting_faces``).
    normal : (3,) float
        Outward unit normal, object frame.
    vertices : (k, 3) float
        The facet's hull vertices [m] (the floor contacts when it rests on it).
    rotation : (3, 3) float
        The least rotation taking ``normal`` to straight down (yaw 0 on this face).
    stable : bool
        The centre of mass projects inside the facet (by ``RESTING_MARGIN``).
    margin : float
        How far inside [m] (negative: outside).
    face : int or None
        The body face (``solver.mechanics.faces.faces_of``) in the facet's plane, None when there is none
        (a facet spanning a concavity).
    edges : tuple of FloorEdge
    """

    index: int
    normal: FloatArray
    vertices: FloatArray
    rotation: FloatArray
    stable: bool
    margin: float
    face: int | None
    edges: tuple[FloorEdge, ...]


def _facets(points: FloatArray, extent: float) -> list[tuple[FloatArray, float, list[int], list[tuple[int, int]]]]:
    """Return the hull's planar facets: (outward normal, offset, vertex indices, boundary edges as index pairs)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    groups: list[tuple[FloatArray, float, list[int]]] = []
    for t, eq in enumerate(hull.equations):
        n, d = eq[:3], float(eq[3])
        for g in groups:
            if np.max(np.abs(g[0] - n)) < COPLANAR and abs(g[1] - d) < COPLANAR * extent:
                g[2].append(t)
                break
        else:
            groups.append((n.copy(), d, [t]))
    out = []
    for n, d, tris in groups:
        counts: dict[tuple[int, int], int] = {}
        for t in tris:
            i, j, k = (int(v) for v in hull.simplices[t])
            for e in ((i, j), (j, k), (k, i)):
                key = (min(e), max(e))
                counts[key] = counts.get(key, 0) + 1
        on = np.flatnonzero(np.abs(points @ n + d) < COPLANAR * extent)
        out.append((n / np.linalg.norm(n), d, [int(v) for v in on], [e for e, c in counts.items() if c == 1]))
    return out


def _inside(normal: FloatArray, vertices: FloatArray, edges: list[FloatArray], com: FloatArray) -> float:
    """Return the least distance [m] of the centre of mass, projected on the facet, inside its edges (negative: out)."""
    centre = vertices.mean(axis=0)
    least = math.inf
    for a, b in edges:
        inward = np.cross(normal, b - a)
        inward /= np.linalg.norm(inward)
        if inward @ (centre - a) < 0:
            inward = -inward
        least = min(least, float(inward @ (com - a)))
    return least


def _edge_lines(
    facet: int, boundary: list[tuple[int, int]], vertex_sets: list[set[int]], points: FloatArray
) -> dict[int, FloatArray]:
    """Return the facet's boundary grouped by the facet across it: ``{other facet: (2, 3) the line's ends}``."""
    lines: dict[int, list[int]] = {}
    for i, j in boundary:
        other = next(g for g, vs in enumerate(vertex_sets) if g != facet and i in vs and j in vs)
        lines.setdefault(other, []).extend((i, j))
    out = {}
    for other, ids in lines.items():
        P = points[sorted(set(ids))]
        d = P[-1] - P[0] if len(P) > 1 else np.zeros(3)
        d = d / max(float(np.linalg.norm(d)), 1e-300)
        s = P @ d
        out[other] = np.array([P[int(np.argmin(s))], P[int(np.argmax(s))]])
    return out


def _body_face(body: Body, normal: FloatArray, offset: float) -> int | None:
    """Return the body face whose plane is the facet's, None if there is none."""
    for f in faces_of(body):
        if np.max(np.abs(f.normal - normal)) < 1e-7 and abs(float(f.triangles[0, 0] @ normal) + offset) < (
            1e-7 * body.extent
        ):
            return f.index
    return None


@lru_cache(maxsize=16)
def resting_faces(body: Body) -> tuple[RestingFace, ...]:
    """Every facet of the body's convex hull as a ``RestingFace`` (stable or not), with its floor edges.

    ``FloorEdge.to_face`` names the facet across each edge when it is stable, None otherwise.
    Cached per body (bodies are frozen, compared by identity).
    """
    points = body.hull_vertices
    facets = _facets(points, body.extent)
    vertex_sets = [set(f[2]) for f in facets]
    margins, lines = [], []
    for k, (n, _d, ids, boundary) in enumerate(facets):
        line = _edge_lines(k, boundary, vertex_sets, points)
        lines.append(line)
        margins.append(_inside(n, points[ids], list(line.values()), body.com))
    stable = [m > RESTING_MARGIN * body.extent for m in margins]
    out = []
    for k, (n, d, ids, _b) in enumerate(facets):
        edges = tuple(
            FloorEdge(ab[0], ab[1], g if stable[g] else None, g, math.pi - _dihedral(n, facets[g][0]))
            for g, ab in sorted(lines[k].items())
        )
        rot = between(n, -UP)
        out.append(RestingFace(k, n, points[ids], rot, stable[k], margins[k], _body_face(body, n, d), edges))
    return tuple(out)


def _dihedral(n1: FloatArray, n2: FloatArray) -> float:
    """Return the interior angle [rad] between two facets of outward normals n1 and n2."""
    return math.pi - math.acos(float(np.clip(n1 @ n2, -1.0, 1.0)))


@dataclass(frozen=True)
class Pose:
    """The object at rest on the floor: resting face (``RestingFace.index``), yaw [rad], position (x, y) [m]."""

    face: int
    yaw: float
    position: tuple[float, float]


def rotation_of(body: Body, pose: Pose) -> FloatArray:
    """(3, 3) float: the object's rotation in ``pose``."""
    return yaw_matrix(pose.yaw) @ resting_faces(body)[pose.face].rotation


def height(body: Body, R: FloatArray) -> float:
    """Return the world height [m] of the object frame's origin with rotation R, the lowest vertex on the floor."""
    return -float(np.min(body.hull_vertices @ R[2]))


def world_points(body: Body, R: FloatArray, position: tuple[float, float], points: FloatArray) -> FloatArray:
    """(k, 3) float: object-frame ``points`` (k, 3) in the world, the object standing at ``position``."""
    origin = np.array([position[0], position[1], height(body, R)])
    return np.asarray(points, dtype=float) @ R.T + origin


def footprint(body: Body, R: FloatArray, position: tuple[float, float]) -> FloatArray:
    """(H, 2) float: the world x, y of every hull vertex."""
    return world_points(body, R, position, body.hull_vertices)[:, :2]


def pose_of(body: Body, R: FloatArray, position: tuple[float, float]) -> tuple[Pose, float]:
    """Return the resting pose nearest to rotation R, and the angle [rad] between R and that pose's rotation.

    The facet whose normal R turns nearest to straight down, and the yaw that is left.
    """
    faces = resting_faces(body)
    down = R.T @ (-UP)
    k = int(np.argmax([f.normal @ down for f in faces]))
    M = R @ faces[k].rotation.T
    pose = Pose(k, yaw_of(M), (float(position[0]), float(position[1])))
    return pose, angle_between(R, rotation_of(body, pose))


__all__ = [
    "FloorEdge",
    "Pose",
    "RestingFace",
    "footprint",
    "height",
    "pose_of",
    "resting_faces",
    "rotation_of",
    "world_points",
]
