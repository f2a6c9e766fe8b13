"""What the Task tab draws in the 3D view: the goal's ghost and the manipulation played back.

World frame, beside the planner's ``/object``:

- ``/task/goal`` (transform controls that move on the floor only: x, y, no rotation) and
  ``/task/goal/object`` (the object, translucent green, turned onto the goal's face and yaw);
- ``/task/object`` (the object at one sample of the manipulation), ``/task/object/mesh``,
  ``/task/object/edges``, ``/task/object/fingers/I`` (each touching finger coloured by its
  scheduled mode, as the planner colours them), ``/task/object/fingers/I/label``, and
  ``/task/object/lifted/I`` (where a regrasp puts a lifted finger down, grey).

Everything is read from frozen results (``solver.Manipulation``'s samples, the
resting faces of ``solver.task.floor``) and drawn through a ``Retained`` of its
own (one for the ghost, one for the played object), inside the caller's
``client.atomic()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from app.state.rotations import wxyz_of_matrix
from app.web import view as V
from app.web.retained import Retained
from solver import Mode
from solver.task.floor import height
from solver.task.manipulation import Sample

FloatArray = NDArray[np.float64]

GHOST_COLOR: V.Color = (44, 160, 44)
GHOST_OPACITY = 0.35
LIFTED_COLOR: V.Color = (150, 150, 150)


@dataclass(frozen=True)
class Frame:
    """One sample of a manipulation as the tab plays it: its step (index, kind), its index in the step."""

    step: int
    kind: str
    index: int
    count: int
    sample: Sample
    detail: dict[str, Any]
    switched: bool


def mode_color(mode: Mode) -> V.Color:
    """Return the planner's colour of a finger in ``mode``."""
    return V.FORCE_COLOR if mode is Mode.FORCE else V.POSITION_COLOR


def finger_text(sample: Sample, k: int) -> str:
    """Return the label of the ``k``-th touching finger of ``sample``: its mode and command."""
    j, mode, f = sample.fingers[k], sample.modes[k], sample.f_com[k]
    if mode is Mode.FORCE and f is not None:
        return f"F{j} force {f:.3g} N"
    return f"F{j} position"


class TaskScene:
    """The Task tab's scene nodes of one browser (see the module's docstring)."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        self.ghost_nodes = Retained(scene)
        self.played = Retained(scene)
        self.goal: Any = None
        self._edges: tuple[int, FloatArray] | None = None

    # ---- the goal

    def ghost(self, body: Any, R: FloatArray, position: tuple[float, float], on_move: Any) -> None:
        """Draw the goal's ghost: the object turned by R (3, 3), standing at ``position`` (x, y) [m]."""
        if self.goal is None:
            self.goal = self.scene.add_transform_controls(
                "/task/goal",
                scale=0.8 * body.extent,
                active_axes=(True, True, False),
                disable_rotations=True,
                depth_test=False,
                position=(position[0], position[1], 0.0),
            )
            self.goal.on_update(on_move)
        else:
            self.goal.position = (position[0], position[1], 0.0)
        self.ghost_nodes.begin()
        self.ghost_nodes.mesh(
            "/task/goal/object",
            np.asarray(body.vertices, float) @ R.T + np.array([0.0, 0.0, height(body, R)]),
            np.asarray(body.faces),
            GHOST_COLOR,
            opacity=GHOST_OPACITY,
            side="double",
        )
        self.ghost_nodes.sweep()

    def hide_goal(self) -> None:
        """Remove the ghost."""
        self.ghost_nodes.begin()
        self.ghost_nodes.sweep()
        if self.goal is not None:
            self.goal.remove()
            self.goal = None

    # ---- playing

    def play(self, body: Any, frame: Frame) -> None:
        """Draw the object at ``frame``'s sample, its fingers coloured by their scheduled modes."""
        R = self.played
        s = frame.sample
        R.begin()
        S = V.Sizes(body.extent)
        origin = np.array([s.position[0], s.position[1], height(body, s.rotation)])
        R.frame("/task/object", wxyz_of_matrix(s.rotation), origin)
        R.mesh(
            "/task/object/mesh", np.asarray(body.vertices, float), np.asarray(body.faces), V.OBJECT_COLOR, opacity=0.6
        )
        R.lines("/task/object/edges", self._feature_edges(body), V.EDGE_COLOR, thickness=2.0)
        up = s.rotation.T @ np.array([0.0, 0.0, 1.0])
        for k, j in enumerate(s.fingers):
            point = np.asarray(s.points[j], float)
            normal = np.asarray(s.scenario["fingers"][k].get("normal", -up), float)
            centre = point - S.finger_radius * normal
            R.sphere(f"/task/object/fingers/{j}", S.finger_radius, mode_color(s.modes[k]), centre)
            R.label(f"/task/object/fingers/{j}/label", finger_text(s, k), centre + 1.5 * S.finger_radius * up)
        if frame.kind == "regrasp":
            j = int(frame.detail["finger"])
            R.sphere(
                f"/task/object/lifted/{j}",
                S.finger_radius,
                LIFTED_COLOR,
                np.asarray(frame.detail["to"], float),
                opacity=0.5,
            )
        R.sweep()

    def stop_playing(self) -> None:
        """Remove the played object."""
        self.played.remove("/task/object")

    def _feature_edges(self, body: Any) -> FloatArray:
        if self._edges is None or self._edges[0] != id(body):
            self._edges = (id(body), V.feature_edges(np.asarray(body.vertices, float), np.asarray(body.faces)))
        return self._edges[1]


__all__ = ["GHOST_COLOR", "Frame", "TaskScene", "finger_text", "mode_color"]
