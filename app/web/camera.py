"""The planner's reset view: a fixed camera from the front right, above, framing the object.

The camera frames the object in the part of the canvas the floating control
panel leaves free (the browser tests rely on reading the camera back).
"""

from __future__ import annotations

import math

import numpy as np
import viser

from app.state.solving import Solved

#: Width of the floating control panel ("large": 24 em of 16 px) and its margin [px].
PANEL_PX = 24 * 16 + 24
#: Sizes (x the object's extent) a reset view keeps in the free part of the canvas.
FRAMED = 2.0
#: Vertical field of view of the reset view [deg].
FOV_DEG = 45.0
#: Where the reset view looks from (world frame, towards the object).
VIEW_DIRECTION = (1.0, -1.45, 0.95)


def reset_view(cam: viser.CameraHandle, solved: Solved) -> None:
    """Point the browser's camera at the object of ``solved`` from the front right, above."""
    L = solved.scenario.body.extent
    height = float(np.max(solved.pose.to_world(solved.scenario.body.hull_vertices)[:, 2]))
    W = float(cam.image_width) if cam.image_width > 0 else 1400.0
    H = float(cam.image_height) if cam.image_height > 0 else 900.0
    fov = math.radians(FOV_DEG)
    tan_half = math.tan(0.5 * fov)
    free = max(W - PANEL_PX, 0.4 * W)  # canvas width left of the floating panel [px]
    # far enough that about 2 L (the object, its cones and labels) fits the free width and the height
    distance = max(3.1 * L, FRAMED * L * H / (2.0 * tan_half * 0.85 * free))
    target = np.array([0.0, 0.0, 0.4 * height])
    direction = np.array(VIEW_DIRECTION)
    direction /= np.linalg.norm(direction)
    # shift the view so the object sits in the middle of the free part (the panel covers the right)
    right = np.cross(-direction, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    metres_per_px = 2.0 * distance * tan_half / H
    target = target + 0.5 * (W - free) * metres_per_px * right
    cam.up_direction = (0.0, 0.0, 1.0)
    cam.fov = fov
    cam.position = target + distance * direction
    cam.look_at = target


__all__ = ["FRAMED", "PANEL_PX", "reset_view"]
