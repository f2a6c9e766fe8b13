"""Points spread evenly by area over the object's faces, at least a margin from every edge.

``surface_points(body, n, margin, seed)`` draws many candidates uniformly by
area on the faces (``solver.mechanics.faces``), keeps those at least
``margin`` from their face's boundary, and picks ``n`` of them by farthest-point
sampling, so that the points are spread evenly and each face gets a share
proportional to its usable area.  The same seed gives the same points.
Given a ``Reach`` (``solver.mechanics.reach``), the faces lying against the
environment get no points, nor does anything nearer it than the reach's margin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.errors import GrasplessError
from solver.mechanics.faces import Face, faces_of
from solver.mechanics.geometry import Body
from solver.mechanics.reach import DEFAULT_MARGIN, Reach
from solver.mechanics.reach import reach_of as reach_of  # the studies' callers (the CLI) take it from here

FloatArray = NDArray[np.float64]

#: Candidates drawn per requested point before the farthest-point selection.
OVERSAMPLE = 8


class StudyError(GrasplessError, ValueError):
    """A study's option is unusable: ``key`` names the option, ``reason`` says why."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


@dataclass(frozen=True, eq=False)
class SurfacePoints:
    """Points on faces: ``points`` (N, 3) [m], ``face`` (N,) face indices, ``normal`` (N, 3) outward unit."""

    points: FloatArray
    face: NDArray[np.int64]
    normal: FloatArray
    margin: float

    def __len__(self) -> int:
        """Count the points."""
        return len(self.points)


def default_margin(body: Body) -> float:
    """2 % of the largest extent [m]."""
    return DEFAULT_MARGIN * body.extent


def _uniform_on(face: Face, k: int, rng: np.random.Generator) -> FloatArray:
    """Return k points (k, 3) uniform by area on the face's triangles."""
    tri = face.triangles
    a = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    which = rng.choice(len(tri), size=k, p=a / a.sum())
    u, v = rng.random(k), rng.random(k)
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    t = tri[which]
    return np.asarray(t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0]))


def candidates(
    body: Body,
    k: int,
    margin: float,
    rng: np.random.Generator,
    allow_faces: Sequence[int] | None = None,
    reach: Reach | None = None,
) -> SurfacePoints:
    """About ``k`` points uniform by area over the usable part of the (allowed) faces.

    ``reach`` (``solver.mechanics.reach``): its blocked faces are left out and
    its points nearer the environment than its margin are not drawn.  Raises
    ``StudyError`` (key ``margin``) when no allowed face has any point
    ``margin`` from its edges, and (key ``allow_faces``) for a face index out
    of range or when every allowed face lies against the environment.
    """
    faces = faces_of(body)
    chosen = _reachable(_allowed(faces, allow_faces), reach)
    areas = np.array([faces[f].area for f in chosen])
    pts, ids = [], []
    for f, share in zip(chosen, areas / areas.sum()):
        want = max(int(np.ceil(k * share)), 1)
        for _ in range(8):  # draw until the face's share of usable points is reached (or it has none)
            p = _uniform_on(faces[f], 4 * want, rng)
            usable = faces[f].edge_distance(p) >= margin
            if reach is not None:
                usable &= reach.heights(p) >= reach.margin
            keep = p[usable]
            if len(keep) or _ == 7:
                break
        # the usable fraction scales the share, so the density is the same on every face
        keep = keep[: round(want * len(keep) / (4 * want)) or (1 if len(keep) else 0)]
        pts.append(keep)
        ids.append(np.full(len(keep), f, dtype=np.int64))
    allp = np.concatenate(pts)
    if len(allp) == 0:
        widest = max(_inradius_guess(faces[f], rng) for f in chosen)
        off = "" if reach is None else " (away from its edges and from the environment)"
        raise StudyError(
            "margin", f"{margin:.3g} m leaves no room on any face{off} (the widest face allows about {widest:.3g} m)"
        )
    face = np.concatenate(ids)
    normal = np.array([faces[f].normal for f in face]).reshape(-1, 3)
    return SurfacePoints(allp, face, normal, margin)


def _allowed(faces: tuple[Face, ...], allow_faces: Sequence[int] | None) -> list[int]:
    if allow_faces is None:
        return list(range(len(faces)))
    bad = [f for f in allow_faces if not 0 <= int(f) < len(faces)]
    if bad or not allow_faces:
        raise StudyError(
            "allow_faces",
            f"face indices must be 0 .. {len(faces) - 1} (the object has {len(faces)} faces), got {list(allow_faces)}",
        )
    return sorted({int(f) for f in allow_faces})


def _reachable(chosen: list[int], reach: Reach | None) -> list[int]:
    """Return the chosen faces less those lying against the environment; ``StudyError`` when none is left."""
    if reach is None:
        return chosen
    left = [f for f in chosen if f not in reach.blocked]
    if not left:
        raise StudyError(
            "allow_faces",
            f"every allowed face ({chosen}) lies against the environment: no fingertip reaches it",
        )
    return left


def _inradius_guess(face: Face, rng: np.random.Generator) -> float:
    p = _uniform_on(face, 2000, rng)
    return float(face.edge_distance(p).max())


def surface_points(
    body: Body,
    n: int,
    margin: float | None = None,
    seed: int = 0,
    allow_faces: Sequence[int] | None = None,
    reach: Reach | None = None,
) -> SurfacePoints:
    """``n`` points spread evenly by area over the faces, each at least ``margin`` [m] from its face's edges.

    ``margin`` None: 2 % of the largest extent.  Deterministic for a seed.
    ``reach``: only points a fingertip can reach (``candidates``).
    The points come ordered face by face, along a nearest-neighbour path
    within each face (so that neighbouring solves are alike).
    """
    if n < 1:
        raise StudyError("samples", f"must be at least 1, got {n}")
    m = default_margin(body) if margin is None else float(margin)
    if not m >= 0.0:
        raise StudyError("margin", f"must be 0 or more, got {margin}")
    rng = np.random.default_rng(seed)
    pool = candidates(body, max(OVERSAMPLE * n, 256), m, rng, allow_faces, reach)
    pick = farthest_points(pool.points, n)
    pick = _path_order(pool, pick)
    return SurfacePoints(pool.points[pick], pool.face[pick], pool.normal[pick], m)


def farthest_points(points: FloatArray, n: int) -> NDArray[np.int64]:
    """Return indices of ``n`` of ``points`` (P, 3) chosen greedily, each the farthest from those before.

    Squared distances on the three coordinate columns, updated in place: the same choices as
    distances (a monotone map), at an eighth of the time of ``np.linalg.norm`` on (P, 3) rows.
    """
    n = min(n, len(points))
    centre = points.mean(axis=0)
    first = int(np.argmax(np.linalg.norm(points - centre, axis=1)))
    out = np.empty(n, dtype=np.int64)
    out[0] = first
    x, y, z = (np.ascontiguousarray(points[:, k]) for k in range(3))
    d = (x - x[first]) ** 2 + (y - y[first]) ** 2 + (z - z[first]) ** 2
    t, u = np.empty_like(d), np.empty_like(d)
    for k in range(1, n):
        j = int(d.argmax())
        out[k] = j
        np.subtract(x, x[j], out=t)
        np.multiply(t, t, out=t)
        for c in (y, z):
            np.subtract(c, c[j], out=u)
            np.multiply(u, u, out=u)
            t += u
        np.minimum(d, t, out=d)
    return out


def _path_order(pool: SurfacePoints, pick: NDArray[np.int64]) -> NDArray[np.int64]:
    """``pick`` reordered by face, then greedily nearest-next within each face (ties: the earlier pick)."""
    out: list[int] = []
    # the faces in ascending order; not np.unique, which (numpy 2.4) imports numpy.ma, 4 ms of a command's start
    for f in sorted(set(pool.face[pick].tolist())):
        rest = pick[pool.face[pick] == f]
        p = pool.points[rest]
        d2 = ((p[:, None, :] - p[None, :, :]) ** 2).sum(axis=2)
        cur = int(np.lexsort((p[:, 2], p[:, 1], p[:, 0]))[0])  # the least (x, y, z), the earliest of ties
        d2[:, cur] = np.inf
        out.append(int(rest[cur]))
        for _ in range(len(rest) - 1):
            cur = int(d2[cur].argmin())
            d2[:, cur] = np.inf
            out.append(int(rest[cur]))
    return np.array(out, dtype=np.int64)
