"""What a run leaves to look at: the object and fingertips over time, and the contact forces as arrows.

Frames are taken at ``SimSettings.display_rate`` (50 per simulated second),
everything in the world frame: a planner plays them back (object pose,
fingertip spheres, one arrow per contact), a plot reads the series.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Rollout:
    """A run at display rate (F frames, n fingers).

    times : (F,) float [s]
    object_pos : (F, 3) float; object_quat : (F, 4) float (w, x, y, z)
        The object frame's pose (world).
    desired_pos : (F, 3) float; desired_quat : (F, 4) float
        Where the desired motion puts it.
    tips : (F, n, 3) float
        The fingertips' centres [m].
    normal_force : (F, n) float
        Each finger's normal force on the object [N] (0 out of contact).
    displacement : (F,) float
        The hull's largest distance from its desired place [m].
    arrows : tuple of (C_f, 6) float
        Per frame, one row per contact: its point [m] and the force on the object [N].
    tip_radius : float [m]
    failed_at : float or None
        When the run failed [s] (the frames may go on to show what followed).
    """

    times: FloatArray
    object_pos: FloatArray
    object_quat: FloatArray
    desired_pos: FloatArray
    desired_quat: FloatArray
    tips: FloatArray
    normal_force: FloatArray
    displacement: FloatArray
    arrows: tuple[FloatArray, ...]
    tip_radius: float
    failed_at: float | None

    @property
    def frames(self) -> int:
        """Number of frames."""
        return len(self.times)

    def to_dict(self) -> dict[str, Any]:
        """Write the rollout as JSON data (the result file's ``rollout`` key)."""

        def rows(a: FloatArray, digits: int = 6) -> Any:
            return np.round(a, digits).tolist()

        return {
            "frame": "world",
            "times": rows(self.times, 4),
            "object_pos": rows(self.object_pos),
            "object_quat": rows(self.object_quat),
            "desired_pos": rows(self.desired_pos),
            "desired_quat": rows(self.desired_quat),
            "tips": rows(self.tips),
            "tip_radius": self.tip_radius,
            "normal_force": rows(self.normal_force, 4),
            "displacement": rows(self.displacement, 7),
            "arrows": [rows(a, 5) for a in self.arrows],
            "failed_at": self.failed_at,
        }


class FrameBuffer:
    """Collects the frames of a rollout while a run goes."""

    def __init__(self, n: int, tip_radius: float) -> None:
        self.n = n
        self.tip_radius = tip_radius
        self.rows: list[tuple[float, ...]] = []
        self.tips: list[FloatArray] = []
        self.forces: list[FloatArray] = []
        self.arrows: list[FloatArray] = []

    def add(
        self,
        t: float,
        pose: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
        tips: FloatArray,
        normal_force: FloatArray,
        displacement: float,
        arrows: FloatArray,
    ) -> None:
        """One frame: ``pose`` is (position, quat, desired position, desired quat)."""
        pos, quat, dpos, dquat = pose
        self.rows.append((t, *pos, *quat, *dpos, *dquat, displacement))
        self.tips.append(np.array(tips, dtype=float).reshape(self.n, 3))
        self.forces.append(np.array(normal_force, dtype=float).reshape(self.n))
        self.arrows.append(np.array(arrows, dtype=float).reshape(-1, 6))

    def rollout(self, failed_at: float | None) -> Rollout:
        """Freeze the frames collected into a ``Rollout``."""
        a = np.array(self.rows, dtype=float).reshape(-1, 16)
        frames = len(a)
        return Rollout(
            times=a[:, 0],
            object_pos=a[:, 1:4],
            object_quat=a[:, 4:8],
            desired_pos=a[:, 8:11],
            desired_quat=a[:, 11:15],
            tips=np.array(self.tips, dtype=float).reshape(frames, self.n, 3),
            normal_force=np.array(self.forces, dtype=float).reshape(frames, self.n),
            displacement=a[:, 15],
            arrows=tuple(self.arrows),
            tip_radius=self.tip_radius,
            failed_at=failed_at,
        )
