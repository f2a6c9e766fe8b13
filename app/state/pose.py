"""Where the object stands in the world: ``Pose`` (x_world = rotation @ x_object + position).

The planner puts the object with its lowest hull vertex on the floor z = 0 and
its centre of mass above the world origin (``object_pose``).  Everything the
planner draws lives in the object frame under that pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.state.rotations import wxyz_of_matrix
from solver import Scenario

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Pose:
    """Placement of the object frame in the world: x_world = rotation @ x_object + position.

    Attributes
    ----------
    rotation : (3, 3) float
        The object's orientation (the scenario's ``pose.rotation``).
    position : (3,) float
        The object frame's origin in the world [m].
    """

    rotation: FloatArray
    position: FloatArray

    @property
    def wxyz(self) -> FloatArray:
        """The rotation as a unit quaternion (w, x, y, z), w >= 0 (what a viser frame takes)."""
        return wxyz_of_matrix(self.rotation)

    def to_world(self, p: FloatArray) -> FloatArray:
        """Map points (..., 3) of the object frame to the world [m]."""
        return np.asarray(p, dtype=float) @ self.rotation.T + self.position

    def to_object(self, p: FloatArray) -> FloatArray:
        """Map points (..., 3) of the world to the object frame [m]."""
        return (np.asarray(p, dtype=float) - self.position) @ self.rotation

    def up_in_object(self) -> FloatArray:
        """Return world +z in object coordinates."""
        return self.rotation.T @ np.array([0.0, 0.0, 1.0])


def object_pose(scenario: Scenario) -> Pose:
    """Return the pose that rests ``scenario``'s object on the floor, its centre of mass above the origin."""
    R = np.asarray(scenario.rotation, dtype=float)
    hull_w = scenario.body.hull_vertices @ R.T
    com_w = R @ scenario.body.com
    position = np.array([-com_w[0], -com_w[1], -float(hull_w[:, 2].min())])
    return Pose(R, position)


__all__ = ["Pose", "object_pose"]
