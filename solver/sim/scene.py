"""The scene of a scenario as MuJoCo will hold it: plain numbers, checked, picklable.

``scene_of(scenario)`` reads a checked ``Scenario`` into a ``Scene``: the
object's geometry (a box as MuJoCo's box; a pyramid or a mesh as a mesh,
which MuJoCo collides through its convex hull), its mass, centre of mass and
inertia as given, its pose over the floor, the floor and walls as planes with
the environment's mu, and the fingertips.  What MuJoCo cannot represent
exactly is refused here with a ``ScenarioError`` naming the key:

- a fingertip in a concave part of a mesh (inside the convex hull MuJoCo
  collides), or whose given normal is not the face's (MuJoCo's contact normal
  is the surface's);
- a fingertip sphere that would reach through the floor or a wall;
- an inertia that is not one of a rigid body (the triangle inequality of
  its principal moments, which MuJoCo checks);
- explicit environment contacts that are not the vertices where the object's
  hull rests on a plane (MuJoCo's plane touches every hull vertex on it), or
  planes whose contacts disagree on mu.

Frames: the scene is in the **world** frame with the object's frame placed by
``rotation`` and ``position`` (x_world = rotation @ x_object + position); the
object's points and normals stay in the object frame, as in the scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.scenario import Scenario
from solver.mechanics.contacts import ContactState, env_contacts
from solver.mechanics.model import scaling_half
from solver.sim.settings import DEFAULT_SIM, Scales, SimSettings, scales
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

#: A fingertip's given normal may differ from its face's by this angle [deg] (coordinates typed with few decimals).
NORMAL_ANGLE_DEG = 1.0
#: Principal moments must meet A + B >= C to this relative slack (MuJoCo's own check is exact).
TRIANGLE_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Plane:
    """A floor or wall: ``point`` (3,) and unit ``normal`` (3,) pointing to the free side, world frame; mu."""

    point: FloatArray
    normal: FloatArray
    mu: float
    name: str


@dataclass(frozen=True, eq=False)
class Support:
    """An environment contact of the scenario.

    Object-frame ``point`` and inward ``normal``, its ``plane`` (index into ``Scene.planes``) and the
    state the plan gives it under the desired motion.
    """

    point: FloatArray
    normal: FloatArray
    plane: int
    planned: ContactState


@dataclass(frozen=True, eq=False)
class Tip:
    """A fingertip: contact ``point`` and inward unit ``normal`` (object frame), mu and f_max [N]."""

    point: FloatArray
    normal: FloatArray
    mu: float
    f_max: float


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything the MuJoCo model is built from (see the module docstring for frames).

    Attributes
    ----------
    geometry : str
        ``box``, ``pyramid`` or ``mesh``; ``box_size`` (3,) for a box, else
        ``vertices`` (V, 3) and ``faces`` (F, 3) of the mesh MuJoCo makes convex.
    mass, com, inertia
        M [kg], centre of mass (3,) [m, object frame], J (3, 3) [kg m^2] about it.
    rotation, position
        The object's starting pose (world).
    hull : (H, 3) float
        Vertices of the object's convex hull [m, object frame].
    planes, supports, tips
        Floor and walls; the scenario's environment contacts; the fingertips.
    linear, angular, about
        The desired twist of the scenario (object frame), as a direction.
    gravity : float
        g [m/s^2].
    external_wrench : (6,) float
        The scenario's known wrench (object frame, moments about the centre of mass) [N, N m].
    R_half : (6, 6) float
        R^(1/2) of eq. (6): ||Q||_R = |R_half @ Q|.
    scales : Scales
    """

    name: str
    geometry: str
    box_size: FloatArray | None
    vertices: FloatArray
    faces: NDArray[np.int64]
    mass: float
    com: FloatArray
    inertia: FloatArray
    rotation: FloatArray
    position: FloatArray
    hull: FloatArray
    planes: tuple[Plane, ...]
    supports: tuple[Support, ...]
    tips: tuple[Tip, ...]
    linear: FloatArray
    angular: FloatArray
    about: FloatArray
    gravity: float
    external_wrench: FloatArray
    R_half: FloatArray
    scales: Scales

    @property
    def n(self) -> int:
        """Number of fingers."""
        return len(self.tips)

    @property
    def geometry_note(self) -> str:
        """How MuJoCo holds the object, in words (the result file says it)."""
        if self.geometry == "box":
            return "box (MuJoCo's box geom, exact)"
        return f"{self.geometry}: MuJoCo collides it through the convex hull of its {len(self.vertices)} vertices"


def _geometry(scenario: Scenario) -> tuple[str, FloatArray | None]:
    shape = scenario.data["object"]["shape"]
    if "box" in shape:
        return "box", np.asarray(shape["box"], dtype=float)
    return ("pyramid" if "pyramid" in shape else "mesh"), None


def _hull_planes(hull: FloatArray) -> FloatArray:
    """(K, 4) float: the convex hull's facets as [outward unit normal, offset], n . x + offset <= 0 inside."""
    from scipy.spatial import ConvexHull

    return np.asarray(ConvexHull(hull).equations, dtype=float)


def _check_tip_on_hull(facets: FloatArray, i: int, p: FloatArray, normal: FloatArray, length: float) -> None:
    """Finger ``i`` at ``p`` must be on the convex hull MuJoCo collides, with its face's normal."""
    signed = facets[:, :3] @ p + facets[:, 3]
    inside = -float(signed.max())
    if inside > DEFAULT.on_surface * length:
        raise ScenarioError(
            f"fingers[{i}].point",
            f"lies {inside:.3g} m inside the object's convex hull (a concave part of the mesh); MuJoCo collides "
            "a mesh through its convex hull, so a fingertip cannot touch this point",
        )
    on = facets[signed >= -DEFAULT.on_surface * length, :3]
    distinct = [on[0]]
    for nrm in on[1:]:
        if all(float(nrm @ u) < 1.0 - 1e-9 for u in distinct):
            distinct.append(nrm)
    if len(distinct) == 1:  # inside a face: MuJoCo's contact normal is the face's
        angle = math.degrees(math.acos(min(1.0, max(-1.0, float(-distinct[0] @ normal)))))
        if angle > NORMAL_ANGLE_DEG:
            raise ScenarioError(
                f"fingers[{i}].normal",
                f"is {angle:.3g} degrees from the normal of the face the point lies on; MuJoCo pushes along the "
                "surface's normal, so the simulation cannot follow a normal of its own",
            )


def _check_inertia(J: FloatArray) -> None:
    eig = np.linalg.eigvalsh(J)
    if eig[0] + eig[1] < eig[2] * (1.0 - TRIANGLE_SLACK):
        raise ScenarioError(
            "object.inertia",
            f"its principal moments {np.round(eig, 9).tolist()} break A + B >= C, which the inertia of every rigid "
            "body meets; MuJoCo refuses such a body",
        )


def _floor_scene(scenario: Scenario) -> tuple[FloatArray, list[Plane], list[int]]:
    """Place the object on the floor z = 0: its position and the floor plane (every floor contact is on it)."""
    R = scenario.rotation
    lowest = float((scenario.body.hull_vertices @ R.T)[:, 2].min())
    floor = Plane(np.zeros(3), np.array([0.0, 0.0, 1.0]), float(scenario.env[0].mu), "floor")
    return np.array([0.0, 0.0, -lowest]), [floor], [0] * len(scenario.env)


def _plane_key(n: FloatArray, p: FloatArray, length: float) -> tuple[float, ...]:
    return (*np.round(n, 6).tolist(), round(float(n @ p) / length, 6))


def _wall_scene(scenario: Scenario) -> tuple[FloatArray, list[Plane], list[int]]:
    """Explicit contacts grouped into planes; each plane's contacts must be where the hull rests on it."""
    R, hull, L = scenario.rotation, scenario.body.hull_vertices, scenario.body.extent
    near = DEFAULT.on_surface * L
    groups: dict[tuple[float, ...], list[int]] = {}
    for i, c in enumerate(scenario.env):
        groups.setdefault(_plane_key(c.normal, c.point, L), []).append(i)
    planes: list[Plane] = []
    which = [0] * len(scenario.env)
    for members in groups.values():
        first = scenario.env[members[0]]
        key = f"environment.contacts[{members[0]}]"
        for j in members[1:]:
            if scenario.env[j].mu != first.mu:
                raise ScenarioError(
                    f"environment.contacts[{j}].mu",
                    f"differs from contacts[{members[0]}] on the same plane; MuJoCo gives a plane one friction",
                )
        height = (hull - first.point) @ first.normal
        if float(height.min()) < -near:
            raise ScenarioError(
                key,
                f"the plane through it cuts the object's convex hull ({-float(height.min()):.3g} m deep); MuJoCo "
                "represents an environment contact as a plane the object rests against",
            )
        resting = hull[height <= near]
        listed = np.array([scenario.env[j].point for j in members])
        for v in resting:
            if float(np.min(np.linalg.norm(listed - v, axis=1))) > near:
                raise ScenarioError(
                    key,
                    f"the object's hull also rests on its plane at {np.round(v, 6).tolist()}, which is not among the "
                    "contacts; MuJoCo's plane touches every hull vertex on it: list them all",
                )
        for j in members:
            if float(np.min(np.linalg.norm(resting - scenario.env[j].point, axis=1))) > near:
                raise ScenarioError(
                    f"environment.contacts[{j}].point",
                    "is not a vertex where the object's convex hull rests on its plane (it lies inside a face or an "
                    "edge there); MuJoCo's plane would touch the hull at its vertices instead",
                )
            which[j] = len(planes)
        planes.append(Plane(R @ first.point, R @ first.normal, float(first.mu), f"wall{len(planes)}"))
    return np.zeros(3), planes, which


def _check_tip_clear(planes: list[Plane], tips: list[Tip], R: FloatArray, x0: FloatArray, radius: float) -> None:
    for i, t in enumerate(tips):
        centre = R @ (t.point - radius * t.normal) + x0
        for pl in planes:
            clearance = float((centre - pl.point) @ pl.normal)
            if clearance < radius * (1.0 - 1e-6):
                raise ScenarioError(
                    f"fingers[{i}].point",
                    f"the fingertip (a sphere of radius {radius:.3g} m) would reach {radius - clearance:.3g} m "
                    f"through the {pl.name}; move the finger away from it",
                )


def scene_of(scenario: Scenario, settings: SimSettings = DEFAULT_SIM, tol: Tolerances = DEFAULT) -> Scene:
    """Read ``scenario`` into a checked scene (``ScenarioError`` naming the key for what MuJoCo cannot hold)."""
    body = scenario.body
    _check_inertia(body.inertia)
    geometry, box_size = _geometry(scenario)
    L = float(body.extent)
    tips = [Tip(f.point.copy(), f.normal.copy(), float(f.mu), float(f.f_max)) for f in scenario.fingers]
    if geometry != "box":
        facets = _hull_planes(body.hull_vertices)
        for i, t in enumerate(tips):
            _check_tip_on_hull(facets, i, t.point, t.normal, L)
    if "floor" in scenario.data["environment"]:
        x0, planes, which = _floor_scene(scenario)
    else:
        x0, planes, which = _wall_scene(scenario)
    _check_tip_clear(planes, tips, scenario.rotation, x0, settings.tip_radius * L)
    planned = env_contacts(scenario, tol)
    supports = tuple(
        Support(c.point.copy(), c.normal.copy(), which[i], planned[i].state) for i, c in enumerate(scenario.env)
    )
    wrench = scenario.external_wrench
    force = max(
        body.mass * scenario.gravity,
        max((t.f_max for t in tips), default=0.0),
        float(np.max(np.abs(wrench[:3]))),
        float(np.max(np.abs(wrench[3:]))) / L,
    )
    if not force > 0.0:
        raise ScenarioError("gravity", "is 0 and there are no fingers nor an external wrench: no load to simulate")
    return Scene(
        name=scenario.name,
        geometry=geometry,
        box_size=box_size,
        vertices=np.asarray(body.vertices, dtype=float),
        faces=np.asarray(body.faces, dtype=np.int64),
        mass=float(body.mass),
        com=np.asarray(body.com, dtype=float),
        inertia=np.asarray(body.inertia, dtype=float),
        rotation=np.asarray(scenario.rotation, dtype=float),
        position=x0,
        hull=np.asarray(body.hull_vertices, dtype=float),
        planes=tuple(planes),
        supports=supports,
        tips=tuple(tips),
        linear=scenario.linear.copy(),
        angular=scenario.angular.copy(),
        about=scenario.about.copy(),
        gravity=float(scenario.gravity),
        external_wrench=np.asarray(wrench, dtype=float).copy(),
        R_half=np.array(scaling_half(scenario)),
        scales=scales(L, float(body.mass), force, settings),
    )
