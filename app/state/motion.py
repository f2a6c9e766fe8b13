"""The motion menu's helpers: the floor edges an object may tumble about, and how a motion is shown."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from app.state.pose import Pose, object_pose
from solver import Scenario

FloatArray = NDArray[np.float64]
#: How the panel shows a motion: a slide, a tumble about a floor edge, none, or any other twist.
MotionKind = Literal["slide", "tumble", "still", "custom"]
MOTION_KINDS: tuple[MotionKind, ...] = ("slide", "tumble", "still", "custom")


@dataclass(frozen=True, eq=False)
class FloorEdge:
    """An edge of the environment contact set the object may tumble about (object frame).

    Attributes
    ----------
    a, b : (3,) float
        Its ends [m], object frame.
    """

    a: FloatArray
    b: FloatArray

    @property
    def label(self) -> str:
        """The edge as the panel's menu names it: ``(a) - (b)`` with 4 digits."""

        def fmt(p: FloatArray) -> str:
            return "(" + ", ".join(f"{round(float(v), 4) + 0.0:g}" for v in p) + ")"

        return f"{fmt(self.a)} \N{EN DASH} {fmt(self.b)}"

    @property
    def axis(self) -> FloatArray:
        """Unit vector from ``a`` to ``b``."""
        d = self.b - self.a
        return d / np.linalg.norm(d)

    @property
    def midpoint(self) -> FloatArray:
        """The edge's middle [m]."""
        return 0.5 * (self.a + self.b)


def floor_edges(scenario: Scenario, pose: Pose) -> list[FloorEdge]:
    """Return the edges of the convex hull of the environment contacts, seen from above."""
    pts: list[FloatArray] = []
    for c in scenario.env:
        if all(np.linalg.norm(c.point - q) > 1e-9 * scenario.body.extent for q in pts):
            pts.append(np.asarray(c.point, dtype=float))
    if len(pts) < 2:
        return []
    P = np.array(pts)
    if len(P) == 2:
        return [FloorEdge(P[0], P[1])]
    xy = pose.to_world(P)[:, :2]
    try:
        from scipy.spatial import ConvexHull

        hull = ConvexHull(xy)
        order = list(hull.vertices)  # counter-clockwise
        return [FloorEdge(P[order[i]], P[order[(i + 1) % len(order)]]) for i in range(len(order))]
    except Exception:  # collinear contacts: the two farthest apart
        d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
        i, j = np.unravel_index(int(np.argmax(d)), d.shape)
        return [FloorEdge(P[i], P[j])]


@dataclass(frozen=True)
class MotionView:
    """How the panel shows a scenario's motion.

    Attributes
    ----------
    kind : MotionKind
    slide_world : tuple of 3 float
        The linear velocity in the world frame (a default direction when there is none).
    edge : int
        Index into ``floor_edges``, -1 when not a tumble.
    sense : int
        +1 / -1 along the edge's a -> b.
    linear, angular, about : tuple of 3 float
        The twist as the scenario gives it (object frame), rounded to 6 digits.
    """

    kind: MotionKind
    slide_world: tuple[float, float, float]
    edge: int
    sense: int
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]
    about: tuple[float, float, float]


def _t3(v: FloatArray) -> tuple[float, float, float]:
    return (round(float(v[0]), 6) + 0.0, round(float(v[1]), 6) + 0.0, round(float(v[2]), 6) + 0.0)


def classify_motion(scenario: Scenario, pose: Pose, edges: list[FloorEdge]) -> MotionView:
    """Say how the panel shows ``scenario``'s motion: a slide, a tumble about one of ``edges``, still, custom."""
    lin, ang, about = (np.asarray(v, dtype=float) for v in (scenario.linear, scenario.angular, scenario.about))
    L = scenario.body.extent
    slide = _t3(pose.rotation @ lin) if np.linalg.norm(lin) > 0 else (-1.0, 0.0, 0.0)
    base = dict(slide_world=slide, linear=_t3(lin), angular=_t3(ang), about=_t3(about))
    nl, na = float(np.linalg.norm(lin)), float(np.linalg.norm(ang))
    if nl == 0.0 and na == 0.0:
        return MotionView("still", edge=-1, sense=1, **base)
    if na == 0.0:
        return MotionView("slide", edge=-1, sense=1, **base)
    if nl == 0.0:
        w = ang / na
        for i, e in enumerate(edges):
            ax = e.axis
            off = about - e.a
            on_line = np.linalg.norm(off - (off @ ax) * ax) <= 1e-6 * L
            if on_line and abs(abs(float(w @ ax)) - 1.0) <= 1e-9:
                return MotionView("tumble", edge=i, sense=1 if w @ ax > 0 else -1, **base)
    return MotionView("custom", edge=-1, sense=1, **base)


def tumble_after_reshape(old: Scenario, old_pose: Pose, new: Scenario) -> tuple[FloorEdge | None, int] | None:
    """Carry a tumble over to a new shape: its floor edge nearest to the old pivot, and the sense.

    Returns None when the old motion was no tumble about a floor edge, and
    ``(None, 0)`` when the new shape has no floor edge (the object then stays still).
    """
    if classify_motion(old, old_pose, floor_edges(old, old_pose)).kind != "tumble":
        return None
    edges = floor_edges(new, object_pose(new))
    if not edges:
        return None, 0
    about = np.asarray(old.about, dtype=float)
    edge = min(edges, key=lambda e: float(np.linalg.norm(e.midpoint - about)))
    return edge, 1 if float(np.asarray(old.angular) @ edge.axis) >= 0 else -1


__all__ = [
    "MOTION_KINDS",
    "FloorEdge",
    "MotionKind",
    "MotionView",
    "classify_motion",
    "floor_edges",
    "tumble_after_reshape",
]
