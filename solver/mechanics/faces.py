"""The faces of the object as planar polygons: coplanar triangles merged, with normals and edges.

A box has 6 faces (12 triangles), the paper's pyramid 5.  A fingertip placed
inside a face (away from its edges) has that face's inward normal; the
stability map and the placement search put fingers on these faces.
Everything is in the object frame, in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.geometry import Body

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
#: Neighbouring triangles whose normals differ by less than this (1 - cos) are coplanar, by more than
#: ``SURELY_BENT`` they are not: between the two, trimesh's facet rule decides.
SURELY_FLAT, SURELY_BENT = 1e-10, 1.0 - np.cos(np.radians(5.0))


@dataclass(frozen=True, eq=False)
class Face:
    """One planar face of the object.

    Attributes
    ----------
    index : int
        Position in ``faces_of(body)``.
    triangles : (k, 3, 3) float
        The face's triangles [m].
    normal : (3,) float
        Outward unit normal (a finger on the face pushes along ``-normal``).
    area : float
        [m^2].
    edges : (E, 2, 3) float
        The segments of the face's boundary (edges used by one of its triangles only) [m].
    """

    index: int
    triangles: FloatArray
    normal: FloatArray
    area: float
    edges: FloatArray

    def edge_distance(self, points: FloatArray) -> FloatArray:
        """(P,) distance [m] from each of ``points`` (P, 3) to the nearest boundary edge."""
        return segment_distance(points, self.edges)

    def covers(self, point: FloatArray, slack: float = 0.0) -> bool:
        """Whether ``point`` (3,) [m], projected on the face's plane, lies in one of its triangles.

        Barycentric coordinates of each triangle, each allowed ``slack`` beyond [0, 1].
        """
        tri = self.triangles
        v0, v1, v2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], point[None, :] - tri[:, 0]
        d00, d01, d11 = np.sum(v0 * v0, 1), np.sum(v0 * v1, 1), np.sum(v1 * v1, 1)
        d20, d21 = np.sum(v2 * v0, 1), np.sum(v2 * v1, 1)
        den = d00 * d11 - d01 * d01
        b1, b2 = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
        return bool(np.any((b1 >= -slack) & (b2 >= -slack) & (b1 + b2 <= 1 + slack)))


def segment_distance(points: FloatArray, segments: FloatArray) -> FloatArray:
    """(P,) distance from points (P, 3) to the nearest of the segments (E, 2, 3).

    Per segment on the coordinate columns (E is a face's few edges, P the many points): the foot
    t = clip((p - a) . d / |d|^2, 0, 1), then the squared distance, its least over the segments rooted.
    """
    x, y, z = (np.ascontiguousarray(points[:, k]) for k in range(3))
    best = np.full(len(points), np.inf)
    for a, b in segments:
        d = b - a
        dd = max(float(d @ d), 1e-300)
        ux, uy, uz = x - a[0], y - a[1], z - a[2]
        t = ux * d[0]
        t += uy * d[1]
        t += uz * d[2]
        t /= dd
        np.clip(t, 0.0, 1.0, out=t)
        ux -= t * d[0]
        uy -= t * d[1]
        uz -= t * d[2]
        ux *= ux
        uy *= uy
        uz *= uz
        ux += uy
        ux += uz
        np.minimum(best, ux, out=best)
    return np.asarray(np.sqrt(best))


@lru_cache(maxsize=32)
def faces_of(body: Body) -> tuple[Face, ...]:
    """Return the planar faces of ``body``: trimesh's facets (coplanar neighbours) and the lone triangles.

    Cached per body (bodies are frozen and compared by identity).
    """
    groups = _plain_facets(body)
    if groups is None:
        import trimesh  # only for meshes with nearly flat folds (trimesh's import takes as long as a map)

        mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)
        groups = [np.asarray(f, dtype=np.int64) for f in mesh.facets]
    used = np.zeros(len(body.faces), dtype=bool)
    for g in groups:
        used[g] = True
    groups += [np.array([i], dtype=np.int64) for i in np.flatnonzero(~used)]
    groups.sort(key=lambda g: int(g.min()))  # deterministic order: by first triangle
    out = []
    for k, g in enumerate(groups):
        tri = body.faces[g]
        edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
        uniq, counts = np.unique(edges, axis=0, return_counts=True)
        boundary = uniq[counts == 1]
        normal = body.face_normals[g].mean(axis=0)
        normal /= np.linalg.norm(normal)
        corners = body.vertices[tri]
        area = float(
            0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1).sum()
        )
        out.append(Face(k, corners, normal, area, body.vertices[boundary]))
    return tuple(out)


def _plain_facets(body: Body) -> list[IntArray] | None:
    """Trimesh's facets (groups of two or more coplanar neighbours) where every fold is plainly flat or bent.

    Neighbours are triangles sharing an edge that exactly two triangles use (as trimesh's
    ``face_adjacency``); each group lists its triangles in trimesh's order.  None when a fold lies
    between ``SURELY_FLAT`` and ``SURELY_BENT`` or a triangle has no area: trimesh's rule decides then.
    """
    tri = np.asarray(body.faces, dtype=np.int64)
    normals = np.asarray(body.face_normals, dtype=float)
    if len(tri) == 0 or not np.all(np.isfinite(normals)) or np.any(np.abs(np.linalg.norm(normals, axis=1) - 1) > 1e-6):
        return None
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(tri), dtype=np.int64), 3)
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    e, o = edges[order], owner[order]
    starts = np.flatnonzero(np.r_[True, np.any(e[1:] != e[:-1], axis=1)])
    counts = np.diff(np.r_[starts, len(e)])
    pairs = starts[counts == 2]
    a, b = o[pairs], o[pairs + 1]
    bend = 1.0 - np.einsum("ij,ij->i", normals[a], normals[b])
    if np.any((bend >= SURELY_FLAT) & (bend <= SURELY_BENT)):
        return None
    flat = bend < SURELY_FLAT
    parent = np.arange(len(tri))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    for i, j in zip(a[flat].tolist(), b[flat].tolist()):
        ri, rj = root(i), root(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    # trimesh's own steps from here: scipy's component labels (numbered from the lowest triangle up,
    # int32) grouped by their argsort, whose order within a group is the triangles' order in the face
    _, labels = np.unique(np.array([root(i) for i in range(len(tri))]), return_inverse=True)
    labels = labels.astype(np.int32)
    order = labels.argsort()
    values = labels[order]
    starts = np.append(0, np.nonzero(values[1:] != values[:-1])[0] + 1)
    lengths = np.diff(np.concatenate((starts, [len(values)])))
    return [order[i : i + n].astype(np.int64) for i, n in zip(starts, lengths) if n >= 2]
