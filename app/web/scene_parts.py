"""The parts of the planner's scene, each drawn from frozen results into a ``Retained`` (object frame).

- ``draw_contacts``: ``/object/contacts/K/point``, ``.../cone`` (static), ``.../cone_edges``,
  ``.../edge`` (sliding c'), ``.../force``
- ``draw_fingers``: ``/object/fingers/I/sphere``, ``.../cone``, ``.../cone_edges``, ``.../command``,
  ``.../f_max``, ``.../force``, ``.../label``, ``.../unreachable`` (a cross on a fingertip no hand can reach:
  on a face lying against the environment, or nearer it than the margin)
- ``draw_motion``: ``/object/motion/linear`` or ``/object/motion/axis``, ``.../direction``, ``.../arc``,
  ``.../arc_head``, and ``.../label``
- ``draw_world_axes``: ``/world/axes`` with ``/world/axes/{x,y,z}`` and ``/world/scale`` (world frame)
- ``pointer_label``: ``/object/drag_point``, the point under the pointer while a fingertip is dragged

While a fingertip is dragged the friction cones are drawn as outlines only
(no translucent fills): fewer vertices to send and blend per update.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.state.solving import Solved
from app.web import view as V
from app.web.retained import Retained
from solver import Mode, Plan, Scenario
from solver.mechanics.contacts import ContactState, tangent_basis

FloatArray = NDArray[np.float64]
#: A fingertip sphere's creation hook, by finger (the drag handler is attached there).
OnCreate = Callable[[int], Callable[[Any], None]]
#: The longest force arrow, in weights drawn 0.6 L long: a 1e-300 kg object pinched with 10 N would
#: otherwise draw arrows beyond float32, i.e. infinitely long.
MAX_FORCE_ARROWS = 4.0


def finger_color(solved: Solved, i: int) -> V.Color:
    """Return finger ``i``'s colour: by its mode, or red when no combination is stable."""
    if not solved.plan.stable:
        return V.UNSTABLE_COLOR
    return V.FORCE_COLOR if solved.plan.best.modes[i] is Mode.FORCE else V.POSITION_COLOR


def finger_label(solved: Solved, i: int) -> str:
    """Return finger ``i``'s label: its mode and, for a force finger, its command; "unreachable" if so."""
    text = _mode_label(solved, i)
    if any(u.finger == i for u in solved.plan.unreachable):
        return f"{text} \N{MULTIPLICATION SIGN} unreachable"
    return text


def _mode_label(solved: Solved, i: int) -> str:
    if not solved.plan.stable:
        return f"F{i}"
    f = solved.plan.best.f_com[i]
    if solved.plan.best.modes[i] is Mode.FORCE and f is not None:
        return f"F{i} force {f:.3g} N"
    return f"F{i} position"


def arrow_style(S: V.Sizes, *, thin: bool = False) -> dict[str, float]:
    """Return an arrow's shaft and head sizes; ``thin`` ones for forces."""
    if thin:
        return dict(shaft=0.6 * S.shaft, head_radius=0.7 * S.head_radius, head_length=0.8 * S.head_length)
    return dict(shaft=S.shaft, head_radius=S.head_radius, head_length=S.head_length)


def metres_per_newton(solved: Solved, S: V.Sizes) -> float:
    """Return the force scale: the weight is drawn 0.6 L long, no force longer than ``MAX_FORCE_ARROWS`` x that."""
    sc, plan = solved.scenario, solved.plan
    weight = sc.body.mass * sc.gravity
    forces = [] if plan.nominal is None else [*plan.nominal.env, *plan.nominal.fingers]
    largest = max([float(np.linalg.norm(f)) for f in forces] + [0.0])
    ref = max(weight, largest / MAX_FORCE_ARROWS)
    if not (math.isfinite(ref) and ref > 0.0):
        ref = 1.0
    return 0.6 * S.L / ref


def pointer_label(R: Retained, S: V.Sizes, point: FloatArray, normal: FloatArray) -> None:
    """Draw the point under the pointer (object frame) next to the dragged sphere."""
    p = np.asarray(point, float)
    text = "(" + ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in p) + ") m"
    R.label("/object/drag_point", text, p - 3.2 * S.finger_radius * np.asarray(normal, float), anchor="center-left")


def draw_contacts(R: Retained, plan: Plan, S: V.Sizes, per_newton: float, dragging: int | None) -> None:
    """Draw the environment contacts: static cones, sliding edges, dropped dots, nominal forces."""
    thin = arrow_style(S, thin=True)
    for k, c in enumerate(plan.model.env):
        base = f"/object/contacts/{k}"
        if c.state is ContactState.STATIC:
            R.sphere(f"{base}/point", S.contact_radius, V.STATIC_COLOR, c.point)
            if dragging is None:  # while dragging: outlines only (lighter updates)
                verts, faces = V.cone_mesh(c.point, c.edges, S.cone)
                R.mesh(f"{base}/cone", verts, faces, V.STATIC_COLOR, opacity=0.3, side="double")
            outline = V.cone_outline(c.point, c.edges, S.cone)
            R.lines(f"{base}/cone_edges", outline, V.STATIC_COLOR, thickness=1.5)
        elif c.state is ContactState.SLIDING:
            R.sphere(f"{base}/point", S.contact_radius, V.SLIDING_COLOR, c.point)
            e = c.edges[:, 0]
            R.arrows(
                f"{base}/edge",
                np.array([[c.point, c.point + S.cone * e]]),
                V.SLIDING_COLOR,
                shaft=0.45 * S.shaft,
                head_radius=0.6 * S.head_radius,
                head_length=0.7 * S.head_length,
            )
        else:
            R.sphere(f"{base}/point", 0.7 * S.contact_radius, V.DROPPED_COLOR, c.point, opacity=0.5)
        if plan.nominal is not None:
            f = plan.nominal.env[k]
            if np.linalg.norm(f) * per_newton > 0.02 * S.L:
                R.arrows(f"{base}/force", np.array([[c.point, c.point + per_newton * f]]), V.NOMINAL_COLOR, **thin)


def _draw_command(R: Retained, base: str, plan: Plan, i: int, S: V.Sizes) -> None:
    """Draw a force finger's command: the f_max bar and, on it, the arrow of f_com."""
    fc = plan.model.fingers[i]
    f_com = plan.best.f_com[i] if plan.stable else None
    if not (plan.stable and plan.best.modes[i] is Mode.FORCE and f_com is not None and fc.f_max > 0):
        return
    n = fc.normal
    outer = fc.point - n * (2 * S.finger_radius + S.command)
    inner = fc.point - n * (2 * S.finger_radius)
    ratio = min(max(f_com / fc.f_max, 0.0), 1.0)
    R.lines(f"{base}/f_max", np.array([[outer, inner]]), V.FMAX_COLOR, thickness=1.5)
    if ratio > 1e-3:
        start = inner - n * (S.command * ratio)
        R.arrows(
            f"{base}/command",
            np.array([[start, inner]]),
            V.FORCE_COLOR,
            shaft=1.6 * S.shaft,
            head_radius=1.3 * S.head_radius,
            head_length=S.head_length,
        )


def draw_fingers(
    R: Retained, solved: Solved, S: V.Sizes, per_newton: float, dragging: int | None, on_create: OnCreate
) -> None:
    """Draw the fingertips: spheres (the dragged one is not moved), cones, commands, labels, nominal forces."""
    plan = solved.plan
    up = solved.pose.up_in_object()
    thin = arrow_style(S, thin=True)
    for i, fc in enumerate(plan.model.fingers):
        base = f"/object/fingers/{i}"
        color = finger_color(solved, i)
        n = fc.normal
        centre = fc.point - S.finger_radius * n
        R.sphere(f"{base}/sphere", S.finger_radius, color, centre, on_create=on_create(i), move=dragging != i)
        if dragging is None:
            verts, faces = V.cone_mesh(fc.point, fc.edges, S.cone)
            R.mesh(f"{base}/cone", verts, faces, color, opacity=0.28, side="double")
        elif dragging == i:
            pointer_label(R, S, fc.point, n)
        R.lines(f"{base}/cone_edges", V.cone_outline(fc.point, fc.edges, S.cone), color, thickness=1.5)
        _draw_command(R, base, plan, i, S)
        R.label(f"{base}/label", finger_label(solved, i), centre + 1.5 * S.finger_radius * up)
        if any(u.finger == i for u in plan.unreachable):
            cross = unreachable_cross(centre, n, 1.6 * S.finger_radius)
            R.lines(f"{base}/unreachable", cross, V.UNREACHABLE_COLOR, thickness=4.0)
        if plan.nominal is not None:
            f = plan.nominal.fingers[i]
            if np.linalg.norm(f) * per_newton > 0.02 * S.L:
                R.arrows(f"{base}/force", np.array([[fc.point, fc.point + per_newton * f]]), V.NOMINAL_COLOR, **thin)


def unreachable_cross(centre: FloatArray, normal: FloatArray, half: float) -> FloatArray:
    """Return the two segments (2, 2, 3) of a cross ``half`` [m] each way across ``centre``, facing ``normal``."""
    t1, t2 = tangent_basis(np.asarray(normal, float))
    c = np.asarray(centre, float)
    a, b = half * (t1 + t2) / math.sqrt(2.0), half * (t1 - t2) / math.sqrt(2.0)
    return np.array([[c - a, c + a], [c - b, c + b]])


def _draw_rotation(R: Retained, sc: Scenario, S: V.Sizes) -> FloatArray:
    """Draw the rotation axis through ``about``, its arrow and an arc turning about it; the axis' tip."""
    w = np.asarray(sc.angular, float) / np.linalg.norm(sc.angular)
    about = np.asarray(sc.about, float)
    half = 0.9 * S.L  # the axis through `about`, long enough to cross the object
    R.lines("/object/motion/axis", np.array([[about - half * w, about + half * w]]), V.MOTION_COLOR, thickness=2.5)
    tip = about + half * w
    R.arrows(
        "/object/motion/direction",
        np.array([[tip - 0.25 * S.L * w, tip + 0.05 * S.L * w]]),
        V.MOTION_COLOR,
        **arrow_style(S),
    )
    arc = V.rotation_arc(tip - 0.12 * S.L * w, w, 0.13 * S.L, 270.0)
    R.lines("/object/motion/arc", np.stack([arc[:-1], arc[1:]], axis=1), V.MOTION_COLOR, thickness=2.5)
    tangent = arc[-1] - arc[-2]
    tangent /= np.linalg.norm(tangent)
    R.arrows(
        "/object/motion/arc_head",
        np.array([[arc[-1] - 0.02 * S.L * tangent, arc[-1] + 0.05 * S.L * tangent]]),
        V.MOTION_COLOR,
        shaft=0.5 * S.shaft,
        head_radius=0.9 * S.head_radius,
        head_length=0.8 * S.head_length,
    )
    return tip


def draw_motion(R: Retained, solved: Solved, S: V.Sizes) -> None:
    """Draw the desired motion: an arrow above the object for a translation, the axis and an arc for a rotation."""
    sc = solved.scenario
    body = sc.body
    up = solved.pose.up_in_object()
    lin, ang = np.asarray(sc.linear, float), np.asarray(sc.angular, float)
    top = float(np.max((body.hull_vertices - body.com) @ up))
    start = body.com + (top + 0.3 * S.L) * up
    d = lin / np.linalg.norm(lin) if np.linalg.norm(lin) > 0 else lin
    if np.linalg.norm(lin) > 0 and np.linalg.norm(ang) == 0:
        R.arrows(
            "/object/motion/linear",
            np.array([[start, start + 0.7 * S.L * d]]),
            V.MOTION_COLOR,
            shaft=1.3 * S.shaft,
            head_radius=1.2 * S.head_radius,
            head_length=1.2 * S.head_length,
        )
        R.label("/object/motion/label", "motion", start + 0.35 * S.L * d, anchor="bottom-center")
    elif np.linalg.norm(ang) > 0:
        tip = _draw_rotation(R, sc, S)
        if np.linalg.norm(lin) > 0:
            R.arrows(
                "/object/motion/linear", np.array([[start, start + 0.7 * S.L * d]]), V.MOTION_COLOR, **arrow_style(S)
            )
        R.label("/object/motion/label", "rotation axis", tip, anchor="bottom-center")


def draw_world_axes(R: Retained, cell: float, S: V.Sizes) -> None:
    """Draw world x, y, z arrows on the floor in front of the object (left), labelled, and the grid's cell size."""
    corner = np.array([-0.55 * S.L, -0.8 * S.L, 0.0])
    length = min(cell, 0.3 * S.L)
    R.axes("/world/axes", length, corner)
    for k, name in enumerate("xyz"):
        tip = np.zeros(3)
        tip[k] = 1.12 * length
        R.label(f"/world/axes/{name}", name, tip, anchor="center-center")
    # from the frame's origin to the right, towards the object: centred on the origin, the label's left half
    # lay beyond the left edge of a narrow window (1024 px)
    R.label("/world/scale", f"world · grid {cell:g} m", corner + np.array([0.0, -0.3 * length, 0.0]), anchor="top-left")


__all__ = [
    "arrow_style",
    "draw_contacts",
    "draw_fingers",
    "draw_motion",
    "draw_world_axes",
    "finger_color",
    "finger_label",
    "metres_per_newton",
    "pointer_label",
    "unreachable_cross",
]
