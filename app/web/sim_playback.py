"""A simulated run played back in the 3-D view: the object, the fingertips and the contact forces, frame by frame.

``RolloutFrames`` reads a run's frozen ``Rollout`` (world frame of the physics
check) and maps each frame into the planner's world (the planner stands the
object elsewhere on the floor than MuJoCo does: the map is the rigid motion
that takes the run's desired pose at its start onto the plan's pose).
``SimulationView`` draws one frame under ``/simulation`` through a
``Retained`` of its own, nodes updated in place:

- ``/simulation/object`` (the simulated object's frame) with ``.../mesh`` and ``.../edges``
- ``/simulation/desired`` (where the desired motion puts the object) with ``.../edges``
- ``/simulation/fingers/I`` (fingertip spheres, coloured by mode) and ``.../label``
- ``/simulation/forces`` (one arrow per contact: the force on the object)

While a run is shown the plan's own ``/object`` is hidden; ``clear`` removes
``/simulation`` and shows the plan again.  Nothing here is mechanics: every
number is the rollout's or the plan's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from app.state.rotations import wxyz_of_matrix
from app.state.solving import Solved
from app.web import scene_parts as P
from app.web import view as V
from app.web.retained import Retained
from app.web.scene import SceneView
from solver import Mode

if TYPE_CHECKING:  # the physics check's types only: the planner loads solver.sim when a simulation runs
    from solver.sim.rollout import Rollout

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Colour of the simulated object and of the desired pose's outline.
SIM_OBJECT_COLOR: V.Color = (120, 150, 190)
DESIRED_COLOR: V.Color = V.MOTION_COLOR


def matrix_of_wxyz(q: FloatArray) -> FloatArray:
    """Return the rotation matrix (3, 3) of a unit quaternion (w, x, y, z) (scipy's ``Rotation``)."""
    w, x, y, z = (float(v) for v in q)
    return np.asarray(Rotation.from_quat([x, y, z, w]).as_matrix(), dtype=float)


@dataclass(frozen=True)
class Frame:
    """One frame in the planner's world: the object's and the desired pose, the tips, the force arrows.

    ``rotation`` and ``desired_rotation``: (3, 3); ``position``, ``desired_position``: (3,) [m];
    ``tips``: (n, 3) [m]; ``arrows``: (C, 2, 3) from each contact point along its force [m];
    ``time`` [s], ``displacement`` [m], ``normal_force``: (n,) [N].
    """

    time: float
    rotation: FloatArray
    position: FloatArray
    desired_rotation: FloatArray
    desired_position: FloatArray
    tips: FloatArray
    arrows: FloatArray
    displacement: float
    normal_force: FloatArray


class RolloutFrames:
    """A rollout mapped into the planner's world; ``frame(k)``, ``index_at(t)``."""

    def __init__(self, rollout: Rollout, solved: Solved, per_newton: float) -> None:
        self.rollout = rollout
        self.per_newton = per_newton
        R0 = matrix_of_wxyz(rollout.desired_quat[0])
        #: the planner's world from the run's: x_planner = turn @ x_run + shift
        self.turn = solved.pose.rotation @ R0.T
        self.shift = solved.pose.position - self.turn @ rollout.desired_pos[0]
        #: arrows per frame: the most any frame has (fewer are padded with copies of one, none hides them)
        self.arrow_count = max((len(a) for a in rollout.arrows), default=0)

    @property
    def frames(self) -> int:
        """Number of frames."""
        return self.rollout.frames

    @property
    def times(self) -> FloatArray:
        """(F,) times of the frames [s]."""
        return self.rollout.times

    def index_at(self, t: float) -> int:
        """Return the frame nearest to time ``t`` [s] (clamped to the run)."""
        times = self.rollout.times
        if not np.isfinite(t):
            return 0
        return int(np.argmin(np.abs(times - float(t))))

    def _world(self, p: FloatArray) -> FloatArray:
        return np.asarray(p, float) @ self.turn.T + self.shift

    def frame(self, k: int) -> Frame:
        """Return frame ``k`` (clamped) in the planner's world."""
        ro = self.rollout
        k = max(0, min(int(k), ro.frames - 1))
        a = np.asarray(ro.arrows[k], float).reshape(-1, 6)
        start = self._world(a[:, :3])
        end = start + self.per_newton * (a[:, 3:] @ self.turn.T)
        return Frame(
            time=float(ro.times[k]),
            rotation=self.turn @ matrix_of_wxyz(ro.object_quat[k]),
            position=self._world(ro.object_pos[k]),
            desired_rotation=self.turn @ matrix_of_wxyz(ro.desired_quat[k]),
            desired_position=self._world(ro.desired_pos[k]),
            tips=self._world(ro.tips[k]),
            arrows=np.stack([start, end], axis=1) if len(a) else np.zeros((0, 2, 3)),
            displacement=float(ro.displacement[k]),
            normal_force=np.asarray(ro.normal_force[k], float),
        )


def padded(arrows: FloatArray, count: int) -> FloatArray:
    """Return ``arrows`` (C, 2, 3) padded to ``count`` rows with copies of its first (C > 0)."""
    if len(arrows) >= count or len(arrows) == 0:
        return arrows
    return np.concatenate([arrows, np.repeat(arrows[:1], count - len(arrows), axis=0)])


class SimulationView:
    """Draws a rollout's frames under ``/simulation`` in one browser's scene (see the module's docstring)."""

    def __init__(self, view: SceneView) -> None:
        self.view = view
        self.retained = Retained(view.retained.scene)
        self.shown = False
        self._edges: tuple[FloatArray, IntArray, FloatArray] | None = None

    def _edges_of(self, vertices: FloatArray, faces: IntArray) -> FloatArray:
        """Return the body's feature edges (kept while the body stays the same)."""
        c = self._edges
        if c is None or not (np.array_equal(c[0], vertices) and np.array_equal(c[1], faces)):
            c = self._edges = (np.array(vertices), np.array(faces), V.feature_edges(vertices, faces))
        return c[2]

    def _plan_visible(self, visible: bool) -> None:
        handle = self.view.retained.handle("/object")
        if handle is not None:
            handle.visible = visible

    def draw(self, frames: RolloutFrames, solved: Solved, modes: tuple[Mode, ...], k: int) -> Frame:
        """Draw frame ``k`` of ``frames`` (call inside ``client.atomic()``); the plan's object is hidden."""
        f = frames.frame(k)
        body = solved.scenario.body
        S = V.Sizes(body.extent)
        R = self.retained
        with self.view.lock:
            self._plan_visible(False)
            R.begin()
            edges = self._edges_of(body.vertices, body.faces)
            R.frame("/simulation", np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))
            R.frame("/simulation/object", wxyz_of_matrix(f.rotation), f.position)
            R.mesh("/simulation/object/mesh", body.vertices, body.faces, SIM_OBJECT_COLOR, opacity=0.85)
            R.lines("/simulation/object/edges", edges, V.EDGE_COLOR, thickness=2.0)
            R.frame("/simulation/desired", wxyz_of_matrix(f.desired_rotation), f.desired_position)
            R.lines("/simulation/desired/edges", edges, DESIRED_COLOR, thickness=1.0)
            up = np.array([0.0, 0.0, 1.0])
            radius = max(frames.rollout.tip_radius, 1e-6)
            for i, tip in enumerate(f.tips):
                color = V.FORCE_COLOR if modes[i] is Mode.FORCE else V.POSITION_COLOR
                R.sphere(f"/simulation/fingers/{i}", radius, color, tip)
                text = f"F{i} {f.normal_force[i]:.3g} N"
                R.label(f"/simulation/fingers/{i}/label", text, up * (radius + 0.04 * S.L), anchor="bottom-center")
            arrows = padded(f.arrows, frames.arrow_count)
            if len(arrows):
                R.arrows("/simulation/forces", arrows, V.NOMINAL_COLOR, **P.arrow_style(S, thin=True))
            R.sweep()
            self.shown = True
        return f

    def clear(self) -> None:
        """Remove ``/simulation`` and show the plan again (call inside ``client.atomic()``)."""
        with self.view.lock:
            self.retained.begin()
            self.retained.sweep()
            self._plan_visible(True)
            self.shown = False


__all__ = ["DESIRED_COLOR", "SIM_OBJECT_COLOR", "Frame", "RolloutFrames", "SimulationView", "matrix_of_wxyz", "padded"]
