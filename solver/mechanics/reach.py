"""Where a fingertip can go: not on a face the environment touches, nor nearer the environment than a margin.

A fingertip cannot get under the table.  A face of the object is *in contact
with the environment* when an environment contact lies in the face's plane
with its normal opposite the face's outward normal (the face lying on the
floor, or pressed flat against an explicit contact); no point of such a face
is reachable.  Nor is any point whose height above an environment contact's
plane (the floor, or an explicit contact's tangent plane) is below the
margin: a fingertip there would have to pass through the environment.  The
stability map and the placement search never offer such points, and a plan
names the fingers that sit on one (``unreachable_fingers``).

Everything is in the object frame, in metres; the thresholds come from the
tolerance object (``Tolerances.on_surface`` for "in the plane",
``Tolerances.against_face`` for "opposite normals", and for two contacts
sharing a plane).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from solver.io.scenario import Scenario
from solver.mechanics.faces import faces_of
from solver.mechanics.geometry import Body
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
#: The default margin from the edges and from the environment, relative to the object's largest extent
#: (spec: 2 %); the studies' default margin too.
DEFAULT_MARGIN = 0.02


@dataclass(frozen=True, eq=False)
class Reach:
    """Which faces and points of the object a fingertip can reach.

    Attributes
    ----------
    blocked : tuple of int
        Indices (as ``faces_of``) of the faces in contact with the environment, ascending.
    planes : (K, 3) float
        A point [m] of each distinct environment contact plane.
    normals : (K, 3) float
        Each plane's unit normal pointing from the environment into the object.
    margin : float
        Least height [m] above every plane a reachable point keeps.
    against : str
        Where a blocked face lies, in words: ``"on the floor"`` or ``"against the environment"``.
    """

    blocked: tuple[int, ...]
    planes: FloatArray
    normals: FloatArray
    margin: float
    against: str = "against the environment"

    def heights(self, points: FloatArray) -> FloatArray:
        """(N,) the least height [m] of each of ``points`` (N, 3) above the planes (inf with no planes)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(self.planes) == 0:
            return np.full(len(p), np.inf)
        h = (p[:, None, :] - self.planes[None, :, :]) * self.normals[None, :, :]
        return np.asarray(h.sum(axis=2).min(axis=1))

    def reachable(self, points: FloatArray, faces: NDArray[np.int64]) -> BoolArray:
        """(N,) bool: each point (N, 3) on face ``faces[k]`` is off the blocked faces and at least the margin high."""
        off = ~np.isin(np.asarray(faces, dtype=np.int64), np.array(self.blocked, dtype=np.int64))
        return np.asarray(off & (self.heights(points) >= self.margin))

    def why_not(self, point: FloatArray, faces: Sequence[int]) -> str | None:
        """Why a fingertip at ``point`` (3,) on ``faces`` (the faces it lies on) cannot be there; None if it can."""
        touched = [f for f in faces if f in self.blocked]
        if touched:
            return f"on face {touched[0]}, which lies {self.against}"
        h = float(self.heights(np.asarray(point, dtype=float))[0])
        if h < self.margin:
            return f"{max(h, 0.0):.3g} m above the environment, nearer than the margin {self.margin:.3g} m"
        return None


def _planes(scenario: Scenario, tol: Tolerances) -> tuple[FloatArray, FloatArray]:
    """Return the distinct planes (points (K, 3), unit normals (K, 3)) of the scenario's environment contacts."""
    pts: list[FloatArray] = []
    nrm: list[FloatArray] = []
    near = tol.on_surface * scenario.body.extent
    for c in scenario.env:
        n = np.asarray(c.normal, dtype=float)
        n = n / np.linalg.norm(n)
        same = any(
            1.0 - float(n @ m) <= tol.against_face and abs(float((c.point - q) @ m)) <= near for q, m in zip(pts, nrm)
        )
        if not same:
            pts.append(np.asarray(c.point, dtype=float))
            nrm.append(n)
    return np.array(pts, dtype=float).reshape(-1, 3), np.array(nrm, dtype=float).reshape(-1, 3)


@lru_cache(maxsize=32)
def _face_normals(body: Body) -> FloatArray:
    """(F, 3) the outward unit normals of ``faces_of(body)`` (cached per body, as the faces are)."""
    return np.array([f.normal for f in faces_of(body)], dtype=float).reshape(-1, 3)


def _touching(body: Body, planes: FloatArray, normals: FloatArray, near: float, tol: Tolerances) -> tuple[int, ...]:
    """Return the faces lying in one of the planes, each outward normal opposite its plane's (ascending).

    The normals are compared for every face at once; only the few facing a plane have their corners checked.
    """
    faces, out = faces_of(body), set()
    facing = 1.0 + _face_normals(body) @ normals.T <= tol.against_face  # (F, K)
    for f, k in zip(*np.nonzero(facing)):
        corners = faces[int(f)].triangles.reshape(-1, 3)
        if float(np.max(np.abs((corners - planes[k]) @ normals[k]))) <= near:
            out.add(int(f))
    return tuple(sorted(out))


def reach_of(scenario: Scenario, margin: float | None = None, tol: Tolerances = DEFAULT) -> Reach:
    """Return what a fingertip can reach on ``scenario``'s object: ``margin`` [m] (None: 2 % of the extent).

    A face is blocked when it lies in an environment contact's plane facing it (``_touching``); the heights
    are measured from every distinct contact plane.
    """
    m = DEFAULT_MARGIN * scenario.body.extent if margin is None else float(margin)
    planes, normals = _planes(scenario, tol)
    near = tol.on_surface * scenario.body.extent
    blocked = _touching(scenario.body, planes, normals, near, tol)
    against = "on the floor" if "floor" in scenario.data.get("environment", {}) else "against the environment"
    return Reach(blocked, planes, normals, m, against)


def reach_over(scenarios: Sequence[Scenario], margin: float | None = None, tol: Tolerances = DEFAULT) -> Reach:
    """Return what a fingertip reaches at every one of ``scenarios`` (one object in several poses: a sweep).

    The faces blocked at any of them, the heights measured from every one's contact planes.
    """
    each = [reach_of(sc, margin, tol) for sc in scenarios]
    blocked = tuple(sorted({f for r in each for f in r.blocked}))
    planes = np.concatenate([r.planes for r in each]).reshape(-1, 3)
    normals = np.concatenate([r.normals for r in each]).reshape(-1, 3)
    return Reach(blocked, planes, normals, each[0].margin, each[0].against)


def faces_at(
    scenario: Scenario, point: FloatArray, tol: Tolerances = DEFAULT, among: Sequence[int] | None = None
) -> tuple[int, ...]:
    """Return the faces (indices, ascending) whose polygon holds ``point`` (3,) [m] to within ``on_surface``.

    ``among``: only these faces are looked at (None: every face).
    """
    p = np.asarray(point, dtype=float)
    near = tol.on_surface * scenario.body.extent
    faces = faces_of(scenario.body)
    out = []
    for face in faces if among is None else [faces[int(f)] for f in among]:
        if abs(float((p - face.triangles[0, 0]) @ face.normal)) > near:
            continue
        if face.covers(p) or float(face.edge_distance(p[None, :])[0]) <= near:
            out.append(face.index)
    return tuple(sorted(out))


@dataclass(frozen=True)
class Unreachable:
    """A finger a fingertip cannot reach: its index, the faces it lies on and why (words)."""

    finger: int
    faces: tuple[int, ...]
    reason: str

    def to_dict(self) -> dict[str, object]:
        """Return the plan file's entry (``unreachable_fingers``)."""
        return {"finger": self.finger, "faces": list(self.faces), "reason": self.reason}


def unreachable_fingers(
    scenario: Scenario, margin: float | None = None, tol: Tolerances = DEFAULT
) -> tuple[Unreachable, ...]:
    """Return the fingers on a face against the environment or nearer it than ``margin`` (None: 2 %).

    A point of a blocked face is 0 high, so with a positive margin a finger at least the margin high is
    reachable without a look at the faces (a plan of a large mesh pays next to nothing); else only the
    blocked faces are searched for it, and every face only for a finger found unreachable (to name them).
    """
    if not scenario.fingers:
        return ()
    m = DEFAULT_MARGIN * scenario.body.extent if margin is None else float(margin)
    points = np.array([f.point for f in scenario.fingers])
    low = Reach((), *_planes(scenario, tol), m).heights(points) < m
    if m > 0.0 and not np.any(low):
        return ()
    reach = reach_of(scenario, margin, tol)
    out = []
    for i, f in enumerate(scenario.fingers):
        if low[i] or faces_at(scenario, f.point, tol, among=reach.blocked):
            on = faces_at(scenario, f.point, tol)
            why = reach.why_not(f.point, on)
            if why is not None:
                out.append(Unreachable(i, on, why))
    return tuple(out)
