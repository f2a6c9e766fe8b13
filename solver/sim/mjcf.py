"""The MuJoCo model of a scene and a combination of modes, written as MJCF and compiled.

Bodies (world frame):

- ``object``: a free body at the scene's pose, its inertia given explicitly
  (``inertiafromgeom`` off: mass, centre of mass and full inertia as the
  scenario says, never from a density); one geom, a box or a mesh.
- ``floor`` / ``wallK``: planes (MuJoCo's planes are half-spaces).
- ``tipI``: fingertip I, a sphere on three slide joints (world x, y, z), its
  weight compensated (``gravcomp``), with a site at its centre; it starts
  ``standoff`` off the surface.
- ``targetI``: a mocap body, placed at the start of every control interval
  where the desired motion puts fingertip I's centre then, turned so that its
  frame is the finger's (t1, t2, n), n the inward normal of its face.

Actuators, three per finger, each measuring the fingertip's offset x from
its target along one axis of the target's frame (MuJoCo's ``site``
transmission with ``refsite``).  Each is an integrator (``dyntype``
integrator: its activation a moves at the rate its control sets, so a
control interval of many steps needs no step-by-step commands):

- tangent axes t1, t2, any mode: a stiff PD, force kp (a - x) - kv v, a the
  set point (the target's motion within the interval and the damping's
  feed-forward, ``controller``);
- normal axis n, position finger: the same PD;
- normal axis n, force finger: force a - kv v, a = f_com plus the damping's
  feed-forward: a commanded force, not a position;
- every normal actuator's force is limited at f_max (eq. (2)): a position
  finger pushing harder yields.

A weld (``hold``) holds the object in its starting pose while the fingers
approach and the force fingers' commands rise; the run releases it then (a
fixture for the start: an object on an edge would fall before the fingers
touch it, and fingers touching at the first step would share its weight by
friction).

Two more act on the object at its centre of mass, in its own frame (``site``
transmission on the site ``com``): ``load``, the scenario's known external
wrench (its gear), and ``disturbance``, an integrator whose gear is the
disturbance's direction and whose activation is its magnitude.

Contacts are explicit pairs only (object-plane, object-fingertip), condim 3,
pyramidal cones, friction mu of the plane or finger.  A fingertip pair has a
margin and a gap of ``SimSettings.gap`` L: MuJoCo reports the fingertip's
distance up to there (for the loss of contact) without any force before touch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.mechanics.contacts import tangent_basis
from solver.modes import Mode
from solver.sim.scene import Scene
from solver.sim.settings import DEFAULT_SIM, SimSettings

FloatArray = NDArray[np.float64]

#: A finger may pull back (away from the surface) with up to this multiple of the load scale.
PULL_BACK = 100.0


@dataclass(frozen=True)
class Physics:
    """The numbers of one MuJoCo model.

    timestep [s]; timeconst [s] (solref[0] of every contact); tip_mass [kg];
    tip_radius [m]; kp [N/m], kv [N s/m]: the fingertips' PD; gap [m];
    standoff [m]: how far off the surface the fingertips start.
    """

    timestep: float
    timeconst: float
    tip_mass: float
    tip_radius: float
    kp: float
    kv: float
    gap: float
    standoff: float


def physics_of(scene: Scene, settings: SimSettings = DEFAULT_SIM) -> Physics:
    """Choose the physics of ``scene``.

    ``settings.step_factor`` scales the time step, ``settings.stiffness_factor`` divides the contacts' time
    constant (the sensitivity table's variants); the fingertips' PD stays that of the base time step.
    """
    sc = scene.scales
    dt = sc.timestep
    m_tip = settings.tip_mass * sc.mass
    kp = m_tip * (settings.tip_frequency / dt) ** 2
    kv = 2.0 * settings.tip_damping * math.sqrt(kp * m_tip)
    return Physics(
        timestep=dt * settings.step_factor,
        timeconst=settings.softness * dt / settings.stiffness_factor,
        tip_mass=m_tip,
        tip_radius=settings.tip_radius * sc.length,
        kp=kp,
        kv=kv,
        gap=settings.gap * sc.length,
        standoff=settings.standoff * sc.length,
    )


def _f(x: float) -> str:
    return repr(float(x))


def _v(a: Sequence[float] | FloatArray) -> str:
    return " ".join(_f(x) for x in np.ravel(a))


def quat_of(R: FloatArray) -> FloatArray:
    """(4,) float: the unit quaternion (w, x, y, z) of rotation matrix ``R`` (3, 3)."""
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return q


def tip_frame(normal: FloatArray) -> FloatArray:
    """(3, 3) float: columns t1, t2, n of a finger's frame (object frame), n its inward normal."""
    t1, t2 = tangent_basis(np.asarray(normal, dtype=float))
    return np.column_stack([t1, t2, normal])


def _ints(a: NDArray[np.int64]) -> str:
    return " ".join(str(int(k)) for k in np.ravel(a))


def _object_xml(scene: Scene) -> tuple[str, str]:
    """(asset, body) MJCF of the object."""
    J = scene.inertia
    inertial = (
        f'<inertial pos="{_v(scene.com)}" mass="{_f(scene.mass)}" '
        f'fullinertia="{_v([J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]])}"/>'
    )
    if scene.geometry == "box" and scene.box_size is not None:
        asset = ""
        geom = f'<geom name="object" type="box" size="{_v(scene.box_size / 2.0)}" contype="0" conaffinity="0"/>'
    else:
        asset = f'<mesh name="object" vertex="{_v(scene.vertices)}" face="{_ints(scene.faces)}"/>'
        geom = '<geom name="object" type="mesh" mesh="object" contype="0" conaffinity="0"/>'
    body = (
        f'<body name="object" pos="{_v(scene.position)}" quat="{_v(quat_of(scene.rotation))}">'
        f'<freejoint/>{inertial}{geom}<site name="com" pos="{_v(scene.com)}"/></body>'
    )
    return asset, body


def _tip_xml(scene: Scene, i: int, ph: Physics, settings: SimSettings) -> str:
    """Fingertip ``i`` (three slide joints) and its mocap target."""
    tip = scene.tips[i]
    centre = scene.rotation @ (tip.point - (ph.tip_radius + ph.standoff) * tip.normal) + scene.position
    travel = settings.tip_travel * scene.scales.length
    inertia = 0.4 * ph.tip_mass * ph.tip_radius**2
    joints = "".join(
        f'<joint name="tip{i}_{a}" type="slide" axis="{axis}" limited="true" range="{_f(-travel)} {_f(travel)}"/>'
        for a, axis in zip("xyz", ("1 0 0", "0 1 0", "0 0 1"), strict=True)
    )
    quat = quat_of(scene.rotation @ tip_frame(tip.normal))
    return (
        f'<body name="tip{i}" pos="{_v(centre)}" gravcomp="1">{joints}'
        f'<inertial pos="0 0 0" mass="{_f(ph.tip_mass)}" diaginertia="{_v([inertia] * 3)}"/>'
        f'<geom name="tip{i}" type="sphere" size="{_f(ph.tip_radius)}" contype="0" conaffinity="0"/>'
        f'<site name="tip{i}"/></body>'
        f'<body name="target{i}" mocap="true" pos="{_v(centre)}" quat="{_v(quat)}"><site name="target{i}"/></body>'
    )


def _actuators_xml(scene: Scene, i: int, mode: Mode, ph: Physics) -> str:
    pull = PULL_BACK * scene.scales.force
    out = []
    for axis in range(3):
        gear = [0.0] * 6
        gear[axis] = 1.0
        where = f'site="tip{i}" refsite="target{i}" gear="{_v(gear)}" dyntype="integrator"'
        if axis == 2 and mode is Mode.FORCE:
            gains = f'gainprm="1" biastype="affine" biasprm="0 0 {_f(-ph.kv)}"'
        else:
            gains = f'gainprm="{_f(ph.kp)}" biastype="affine" biasprm="0 {_f(-ph.kp)} {_f(-ph.kv)}"'
        limit = f' forcelimited="true" forcerange="{_f(-pull)} {_f(scene.tips[i].f_max)}"' if axis == 2 else ""
        out.append(f'<general name="tip{i}_{"abn"[axis]}" {where} {gains}{limit}/>')
    return "".join(out)


def _object_actuators_xml(scene: Scene) -> str:
    """Write the actuators on the object: the known external wrench and the disturbance.

    The wrench is a constant force of 1 along its gear; the disturbance's activation is its share of the
    disturbance, its gear (the whole disturbance) is set before each run.
    """
    out = []
    if np.any(scene.external_wrench != 0.0):
        out.append(
            f'<general name="load" site="com" gear="{_v(scene.external_wrench)}" gainprm="0" '
            'biastype="affine" biasprm="1 0 0"/>'
        )
    out.append('<general name="disturbance" site="com" gear="1 0 0 0 0 0" dyntype="integrator" gainprm="1"/>')
    return "".join(out)


def _pairs_xml(scene: Scene, ph: Physics, settings: SimSettings) -> str:
    soft = f'solref="{_f(ph.timeconst)} {_f(settings.damping_ratio)}" solimp="{_v(settings.solimp)}"'
    out = [
        f'<pair geom1="object" geom2="{pl.name}" condim="3" friction="{_v([pl.mu, pl.mu, 0, 0, 0])}" {soft}/>'
        for pl in scene.planes
    ]
    out += [
        f'<pair geom1="object" geom2="tip{i}" condim="3" friction="{_v([t.mu, t.mu, 0, 0, 0])}" {soft} '
        f'margin="0" gap="{_f(ph.gap)}"/>'
        for i, t in enumerate(scene.tips)
    ]
    return "".join(out)


def _planes_xml(scene: Scene) -> str:
    size = 10.0 * scene.scales.length
    out = []
    for pl in scene.planes:
        z = pl.normal / np.linalg.norm(pl.normal)
        x, y = tangent_basis(z)
        q = quat_of(np.column_stack([x, y, z]))
        out.append(
            f'<geom name="{pl.name}" type="plane" pos="{_v(pl.point)}" quat="{_v(q)}" size="{_f(size)} {_f(size)} '
            f'{_f(size / 100)}" contype="0" conaffinity="0"/>'
        )
    return "".join(out)


def model_xml(
    scene: Scene, modes: Sequence[Mode], ph: Physics, settings: SimSettings = DEFAULT_SIM, cone: str = "pyramidal"
) -> str:
    """Write the MJCF text of ``scene`` with fingers in ``modes`` (one per finger).

    ``cone``: MuJoCo's friction cone, ``pyramidal`` or ``elliptic``.
    """
    if len(modes) != scene.n:
        raise ValueError(f"model_xml: {len(modes)} modes for {scene.n} fingers")
    asset, body = _object_xml(scene)
    tips = "".join(_tip_xml(scene, i, ph, settings) for i in range(scene.n))
    acts = "".join(_actuators_xml(scene, i, m, ph) for i, m in enumerate(modes)) + _object_actuators_xml(scene)
    return (
        '<mujoco model="graspless">'
        '<compiler angle="radian" inertiafromgeom="false"/>'
        f'<option timestep="{_f(ph.timestep)}" integrator="implicitfast" cone="{cone}" '
        f'impratio="{_f(settings.impratio)}" gravity="0 0 {_f(-scene.gravity)}"/>'
        f"<asset>{asset}</asset>"
        f"<worldbody>{_planes_xml(scene)}{body}{tips}</worldbody>"
        f"<actuator>{acts}</actuator>"
        '<equality><weld name="hold" body1="object"/></equality>'
        f"<contact>{_pairs_xml(scene, ph, settings)}</contact>"
        "</mujoco>"
    )


def compile_model(xml: str) -> Any:
    """``mujoco.MjModel`` of ``xml``; MuJoCo's refusal becomes a ``ScenarioError`` (key ``object``)."""
    import mujoco

    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise ScenarioError("object", f"MuJoCo cannot build this object: {str(exc).strip()[:300]}") from None
