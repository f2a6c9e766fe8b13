"""The motion menu's helpers: the floor edges an object may tumble about, and how a motion is shown."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from app.web.view import Pose
from solver import Scenario

FloatArray = NDArray[np.float64]
#: How the panel shows a motion: a slide, a tumble about a floor edge, none, or any other twist.
MotionKind = Literal["slide", "tumble", "still", "custom"]


@dataclass(frozen=True, eq=False)
class FloorEdge:
    """An edge of the environment contact set the object may tumble about (object frame)."""

    a: FloatArray
    b: FloatArray

    @property
    def label(self) -> str:
        def fmt(p: FloatArray) -> str:
            return "(" + ", ".join(f"{round(float(v), 4) + 0.0:g}" for v in p) + ")"

        return f"{fmt(self.a)} – {fmt(self.b)}"

    @property
    def axis(self) -> FloatArray:
        d = self.b - self.a
        return d / np.linalg.norm(d)

    @property
    def midpoint(self) -> FloatArray:
        return 0.5 * (self.a + self.b)


def floor_edges(scenario: Scenario, pose: Pose) -> list[FloorEdge]:
    """Edges of the convex hull of the environment contacts, seen from above."""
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
    """How the panel shows a scenario's motion."""

    kind: MotionKind
    slide_world: tuple[float, float, float]
    edge: int  # index into floor_edges, -1 when not a tumble
    sense: int  # +1 / -1 along the edge's a -> b
    linear: tuple[float, float, float]
    angular: tuple[float, float, float]
    about: tuple[float, float, float]


MOTION_KINDS: tuple[MotionKind, ...] = ("slide", "tumble", "still", "custom")


def classify_motion(scenario: Scenario, pose: Pose, edges: list[FloorEdge]) -> MotionView:
    lin, ang, about = (np.asarray(v, dtype=float) for v in (scenario.linear, scenario.angular, scenario.about))
    L = scenario.body.extent

    def t3(v: FloatArray) -> tuple[float, float, float]:
        return (round(float(v[0]), 6) + 0.0, round(float(v[1]), 6) + 0.0, round(float(v[2]), 6) + 0.0)

    slide = t3(pose.rotation @ lin) if np.linalg.norm(lin) > 0 else (-1.0, 0.0, 0.0)
    base = dict(slide_world=slide, linear=t3(lin), angular=t3(ang), about=t3(about))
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
