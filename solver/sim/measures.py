"""What a run measures, and the rule that makes it a success.

Taken ``record_rate`` times per simulated second (``Recorder.take``):

- the object's pose error against the desired motion: the largest distance of
  a hull vertex from where the desired motion puts it (``displacement``, the
  rule's measure), the centre of mass's distance and the rotation angle;
- each finger: in contact or not (MuJoCo reports the fingertip within ``gap``
  L of the object), its normal force, its slip (the fingertip's centre moving
  over the object's surface, in the object frame);
- each environment contact of the scenario: static, sliding or separated,
  from the object's motion at that point (against the plan's state);
- the internal force: half of what the contact forces cancel among
  themselves, (sum |f_c| - |sum f_c|) / 2 over every contact (fingers,
  floor, walls) [N]: two fingers squeezing with 10 N give 10 N.

**Rule** (``RULE``): the run follows the plan while every hull vertex stays
within ``tolerance`` L of its desired place and no finger is out of contact
for ``lost_time`` s in a row; it fails at the first record that breaks
either.  A success is a run that follows the plan to its end, of a scenario
whose plan has a stable mode: in a scenario without one, no execution counts
as a success (``followed`` still says what the simulation did).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.sim.controller import Schedule
from solver.sim.mjcf import Physics
from solver.sim.motion import Screw, Timeline
from solver.sim.rollout import FrameBuffer, Rollout
from solver.sim.scene import Scene
from solver.sim.settings import SimSettings

FloatArray = NDArray[np.float64]

RULE = (
    "a run follows the plan while every vertex of the object's convex hull stays within {tol:.3g} m "
    "({tol_pct:.3g} % of the object's size) of where the desired motion puts it and no finger is out of "
    "contact (farther than {gap:.3g} m) for {lost:.3g} s in a row; a success is a run that follows the plan "
    "to its end, in a scenario whose plan has a stable mode"
)

#: The states of an environment contact as the simulation sees them.
STATES = ("static", "sliding", "separated")


def rule_text(scene: Scene, settings: SimSettings) -> str:
    """Write the success rule of runs of ``scene`` in words, with its numbers."""
    L = scene.scales.length
    return RULE.format(
        tol=settings.tolerance * L, tol_pct=100 * settings.tolerance, gap=settings.gap * L, lost=settings.lost_time
    )


@dataclass(frozen=True)
class Failure:
    """When and why a run stopped following the plan."""

    time: float
    reason: str


@dataclass(frozen=True)
class SupportStates:
    """One environment contact: the plan's state and the shares of the steady motion spent in each state."""

    planned: str
    static: float
    sliding: float
    separated: float

    @property
    def agreement(self) -> float:
        """The share of the steady motion in the planned state (dropped counts as separated)."""
        return self.separated if self.planned == "dropped" else float(getattr(self, self.planned))

    def to_dict(self) -> dict[str, Any]:
        """Write these states as the result file's ``environment`` entry."""
        return {
            "planned": self.planned,
            "observed": {"static": self.static, "sliding": self.sliding, "separated": self.separated},
            "agreement": self.agreement,
        }


@dataclass(frozen=True, eq=False)
class RunMeasures:
    """The measures of one run (until its failure, if it failed).

    followed : bool
        The run followed the plan to its end (the rule without the scenario's clause).
    failure : Failure or None
    displacement_max, position_max [m]; angle_max_deg [deg]
    peak_finger_force : (n,) float [N], the largest normal force of each finger
    peak_internal_force : float [N]
    slip_max : (n,) float [m]; lost_contact : (n,) bool
    supports : tuple of SupportStates
    ended_at : float [s], the time of the last record
    rollout : Rollout or None
    """

    followed: bool
    failure: Failure | None
    displacement_max: float
    position_max: float
    angle_max_deg: float
    peak_finger_force: tuple[float, ...]
    peak_internal_force: float
    slip_max: tuple[float, ...]
    lost_contact: tuple[bool, ...]
    supports: tuple[SupportStates, ...]
    ended_at: float
    rollout: Rollout | None


def _angle_deg(R: FloatArray) -> float:
    return math.degrees(math.acos(min(1.0, max(-1.0, (float(np.trace(R)) - 1.0) / 2.0))))


def _norms(a: FloatArray) -> FloatArray:
    """Row lengths of ``a`` (K, 3), without ``np.linalg.norm``'s overhead."""
    return np.sqrt(np.einsum("ij,ij->i", a, a))


def _cross(w: FloatArray, r: FloatArray) -> FloatArray:
    """W x r_i for a vector ``w`` (3,) and rows ``r`` (K, 3), without ``np.cross``'s overhead."""
    out = np.empty_like(r)
    out[:, 0] = w[1] * r[:, 2] - w[2] * r[:, 1]
    out[:, 1] = w[2] * r[:, 0] - w[0] * r[:, 2]
    out[:, 2] = w[0] * r[:, 1] - w[1] * r[:, 0]
    return out


class _Ids:
    """MuJoCo ids of the scene's bodies, geoms and sites, and each geom's finger (-1 for none)."""

    def __init__(self, model: Any, scene: Scene) -> None:
        self.body = model.body("object").id
        self.geom = model.geom("object").id
        self.tip_sites = np.array([model.site(f"tip{i}").id for i in range(scene.n)], dtype=int)
        self.finger_of = np.full(model.ngeom, -1, dtype=int)
        for i in range(scene.n):
            self.finger_of[model.geom(f"tip{i}").id] = i


class Recorder:
    """Takes the measures of a run from MuJoCo's data at each record (see the module docstring).

    ``lean``: only what the rule needs (the displacement and the fingers' contact), for the many runs of a
    threshold's bisection.
    """

    def __init__(
        self,
        model: Any,
        data: Any,
        scene: Scene,
        settings: SimSettings,
        physics: Physics,
        plan: tuple[Schedule, Timeline, Screw],
        rollout: bool = False,
        lean: bool = False,
    ) -> None:
        import mujoco

        self._mj = mujoco
        self.model, self.data, self.scene, self.settings, self.lean = model, data, scene, settings, lean
        self.sched, self.line, self.screw = plan
        self.ids = _Ids(model, scene)
        # views into MuJoCo's data, made once (each attribute access builds a new view)
        self.xpos, self.xmat = data.xpos[self.ids.body], data.xmat[self.ids.body]
        self.qvel, self.tips = data.qvel, data.site_xpos
        L = scene.scales.length
        self.tolerance, self.gap = settings.tolerance * L, settings.gap * L
        self.static_speed = settings.static_speed * (self.screw.speed or settings.speed * L)
        self.lost_records = max(1, round(settings.lost_time * settings.record_rate))
        self.steady_from = self.line.load_time + self.line.motion_ramp - 1e-9
        self.motion_from = self.line.load_time - 1e-9
        self.tip_start = np.array([t.point - physics.tip_radius * t.normal for t in scene.tips]).reshape(-1, 3)
        self.normals = np.array([t.normal for t in scene.tips]).reshape(-1, 3)
        sup = scene.supports
        self.sup_points = np.array([x.point for x in sup]).reshape(-1, 3)
        self.sup_plane_point = np.array([scene.planes[x.plane].point for x in sup]).reshape(-1, 3)
        self.sup_plane_normal = np.array([scene.planes[x.plane].normal for x in sup]).reshape(-1, 3)
        self.frames = FrameBuffer(scene.n, physics.tip_radius) if rollout else None
        self.display_every = max(1, round(settings.record_rate / settings.display_rate))
        self._force6 = np.zeros(6)
        n = scene.n
        self.failure: Failure | None = None
        self.records = 0
        self.disp = self.pos_err = self.angle = self.internal = self.last_t = 0.0
        self.peak, self.slip = np.zeros(n), np.zeros(n)
        self.out_run = np.zeros(n, dtype=int)
        self.lost = np.zeros(n, dtype=bool)
        self.counts = np.zeros((len(sup), 3))

    def _touching(self, geom: Any) -> FloatArray:
        """Tell which fingertips are within the gap of the object: (n,) bool.

        From the geom pairs ``geom`` (C, 2) of the contacts MuJoCo reports.
        """
        touching = np.zeros(self.scene.n, dtype=bool)
        if len(geom):
            which = self.ids.finger_of[geom].max(axis=1)
            touching[which[which >= 0]] = True
        return touching

    def _forces(self, con: Any) -> tuple[FloatArray, FloatArray]:
        """Read the contact forces: each finger's normal force (n,) [N] and arrows (C, 6).

        An arrow is a contact's point and its force on the object (world frame); only the contacts of
        ``con`` that push count (those in the gap only report a distance).
        """
        normal = np.zeros(self.scene.n)
        ncon = self.data.ncon
        active = np.flatnonzero(con.exclude[:ncon] == 0)
        geom, frame, pos = con.geom[active], con.frame[active].reshape(-1, 3, 3), con.pos[active]
        local = np.zeros((len(active), 3))
        for row, c in enumerate(active):
            self._mj.mj_contactForce(self.model, self.data, int(c), self._force6)
            local[row] = self._force6[:3]
        on_g2 = np.einsum("kji,kj->ki", frame, local)  # frame^T f: the force on geom2, world frame
        sign = np.where(geom[:, 1] == self.ids.geom, 1.0, -1.0)
        arrows = np.hstack([pos, sign[:, None] * on_g2])
        finger = self.ids.finger_of[geom].max(axis=1) if len(geom) else np.zeros(0, dtype=int)
        np.add.at(normal, finger[finger >= 0], local[finger >= 0, 0])
        return normal, arrows

    def _desired(self, j: int) -> tuple[FloatArray, FloatArray]:
        """Return the desired pose at boundary ``j`` of the control intervals."""
        return self.sched.object_rot[j], self.sched.object_pos[j]

    def _errors(self, k: int, o: FloatArray, R: FloatArray) -> None:
        Rd, od = self._desired(k)
        d = (R - Rd) @ self.scene.com + (o - od)
        self.pos_err = max(self.pos_err, float(np.sqrt(d @ d)))
        self.angle = max(self.angle, _angle_deg(Rd.T @ R))

    def _supports(self, o: FloatArray, R: FloatArray) -> None:
        """Count each environment contact's state (steady motion only)."""
        X = self.sup_points @ R.T + o
        w = R @ self.qvel[3:6]  # a free joint's angular velocity is in the body frame
        v = self.qvel[:3] + _cross(w, X - o)
        nrm = self.sup_plane_normal
        along = np.einsum("ij,ij->i", v, nrm)
        slide = _norms(v - along[:, None] * nrm)
        height = np.einsum("ij,ij->i", X - self.sup_plane_point, nrm)
        state = np.where(height > self.gap, 2, np.where(slide > self.static_speed, 1, 0))
        self.counts[np.arange(len(state)), state] += 1

    def _fingers(self, o: FloatArray, R: FloatArray) -> None:
        local = (self.tips[self.ids.tip_sites] - o) @ R  # R^T (c - o), each row
        moved = local - self.tip_start
        along = np.einsum("ij,ij->i", moved, self.normals)
        self.slip = np.maximum(self.slip, _norms(moved - along[:, None] * self.normals))

    def _lost(self, touching: FloatArray, t: float) -> None:
        self.out_run = np.where(touching, 0, self.out_run + 1)
        lost = self.out_run >= self.lost_records
        self.lost |= lost
        if self.failure is None and lost.any():
            self.failure = Failure(t, f"finger {int(np.flatnonzero(lost)[0])} lost contact")

    def take(self, k: int) -> bool:
        """Measure at the ``k``-th boundary of the control intervals; True once the run has failed."""
        t = float(self.data.time)
        o = self.xpos.copy()
        R = self.xmat.reshape(3, 3).copy()
        Rd, od = self._desired(k)
        disp = float(np.max(_norms(self.scene.hull @ (R - Rd).T + (o - od))))
        show = self.frames is not None and self.records % self.display_every == 0
        self.records += 1
        con = self.data.contact
        if self.failure is None:
            self.last_t = t
            self.disp = max(self.disp, disp)
            if disp > self.tolerance:
                self.failure = Failure(t, f"the object left the desired motion by {disp:.3g} m")
            self._lost(self._touching(con.geom[: self.data.ncon]), t)
            if not self.lean:
                self._full(con, k, t, o, R)
        if show:
            normal, arrows = self._forces(con)
            self._frame(k, t, (o, R, disp), normal, arrows)
        return self.failure is not None

    def _full(self, con: Any, k: int, t: float, o: FloatArray, R: FloatArray) -> None:
        """Everything beyond the rule: pose errors, forces over the motion, slip, the contacts' states."""
        self._errors(k, o, R)
        self._fingers(o, R)
        if t >= self.motion_from:
            normal, arrows = self._forces(con)
            self.peak = np.maximum(self.peak, normal)
            forces = arrows[:, 3:]
            total = float(_norms(forces).sum())
            net = forces.sum(axis=0)
            self.internal = max(self.internal, 0.5 * (total - float(np.sqrt(net @ net))))
        if t >= self.steady_from:
            self._supports(o, R)

    def _frame(self, k: int, t: float, pose: tuple[FloatArray, FloatArray, float], normal: Any, arrows: Any) -> None:
        from solver.sim.mjcf import quat_of

        assert self.frames is not None
        o, R, disp = pose
        Rd, od = self._desired(k)
        tips = self.tips[self.ids.tip_sites]
        self.frames.add(t, (o, quat_of(R), od, quat_of(Rd)), tips, normal, disp, arrows)

    def measures(self) -> RunMeasures:
        """Return what the run measured, until the failure if it failed."""
        steady = self.counts.sum(axis=1)
        shares = self.counts / np.where(steady > 0, steady, 1.0)[:, None]
        supports = tuple(
            SupportStates(s.planned.value, *(float(x) for x in shares[i])) for i, s in enumerate(self.scene.supports)
        )
        failed_at = self.failure.time if self.failure is not None else None
        return RunMeasures(
            followed=self.failure is None,
            failure=self.failure,
            displacement_max=self.disp,
            position_max=self.pos_err,
            angle_max_deg=self.angle,
            peak_finger_force=tuple(float(x) for x in self.peak),
            peak_internal_force=self.internal,
            slip_max=tuple(float(x) for x in self.slip),
            lost_contact=tuple(bool(x) for x in self.lost),
            supports=supports,
            ended_at=self.last_t,
            rollout=self.frames.rollout(failed_at) if self.frames is not None else None,
        )
