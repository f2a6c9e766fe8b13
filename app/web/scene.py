"""The 3-D scene of one browser, drawn from a ``Solved`` (scenario + frozen plan).

``Retained`` keeps every node it created by path and, on the next draw,
updates the nodes in place (positions, colours, vertex arrays) instead of
re-creating them; nodes not drawn again are removed.  ``SceneView.draw`` lays
out the whole picture in the object frame under ``/object``:

- ``/object/mesh``, ``/object/edges``, ``/object/com``, ``/object/gravity``
- ``/object/contacts/K/point``, ``.../cone`` (static), ``.../edge`` (sliding c'), ``.../force``
- ``/object/fingers/I/sphere``, ``.../cone``, ``.../command``, ``.../f_max``, ``.../force``, ``.../label``
- ``/object/motion/linear`` or ``/object/motion/axis`` + ``/object/motion/arc``
- ``/object/axes``: the object frame (points are typed in it); ``/object/drag_point``: the point under
  the pointer while a fingertip is dragged
- ``/floor`` and ``/world/axes`` with ``/world/axes/{x,y,z}`` labels and ``/world/scale`` (the grid's
  cell size), in the world frame

While a fingertip is dragged the friction cones are drawn as outlines only
(no translucent fills): fewer vertices to send and blend per update.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Coroutine
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from app.state.planner_state import Solved
from app.web import view as V
from solver import Mode
from solver.mechanics.contacts import ContactState

FloatArray = NDArray[np.float64]
DragCallback = Callable[[viser.SceneNodeDragEvent[Any]], Coroutine[Any, Any, None]]


@dataclass
class _Node:
    kind: str
    key: tuple[Any, ...]
    handle: Any
    values: dict[str, Any] = field(default_factory=dict)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.array_equal(a, b))
    return bool(a == b)


class Retained:
    """Create-or-update scene nodes by path; ``sweep`` removes those not drawn since ``begin``."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        self.nodes: dict[str, _Node] = {}
        self._touched: set[str] = set()
        self.created = 0
        self.updated = 0

    def begin(self) -> None:
        self._touched = set()

    def sweep(self) -> None:
        for path in sorted(set(self.nodes) - self._touched, key=len, reverse=True):
            self.remove(path)

    def remove(self, path: str) -> None:
        node = self.nodes.pop(path, None)
        if node is not None:
            try:
                node.handle.remove()
            except Exception:
                pass
            # viser removes the node's descendants with it: forget them (they are re-created when drawn)
            for child in [p for p in self.nodes if p.startswith(path + "/")]:
                del self.nodes[child]

    def _get(self, path: str, kind: str, key: tuple[Any, ...], create: Callable[[], Any]) -> tuple[_Node, bool]:
        self._touched.add(path)
        node = self.nodes.get(path)
        if node is not None and node.kind == kind and node.key == key:
            return node, False
        if node is not None:
            self.remove(path)
            self._touched.add(path)
        node = _Node(kind, key, create())
        self.nodes[path] = node
        self.created += 1
        return node, True

    def _set(self, node: _Node, **values: Any) -> None:
        for name, value in values.items():
            if name in node.values and _same(node.values[name], value):
                continue
            setattr(node.handle, name, value)
            node.values[name] = value
            self.updated += 1

    def handle(self, path: str) -> Any:
        node = self.nodes.get(path)
        return None if node is None else node.handle

    # ---- node kinds

    def frame(self, path: str, wxyz: FloatArray, position: FloatArray) -> None:
        node, new = self._get(path, "frame", (), lambda: self.scene.add_frame(
            path, show_axes=False, wxyz=wxyz, position=position))
        vals = dict(wxyz=np.asarray(wxyz, float), position=np.asarray(position, float))
        if new:
            node.values.update(vals)
        self._set(node, **vals)

    def mesh(self, path: str, vertices: FloatArray, faces: NDArray[np.int64], color: V.Color, *,
             opacity: float | None = None, side: str = "front", flat_shading: bool = True,
             cast_shadow: bool = False) -> None:
        faces = np.asarray(faces, dtype=np.int64)
        verts = np.asarray(vertices, dtype=np.float32)
        key = (faces.shape, faces.tobytes(), opacity, side, flat_shading, cast_shadow)
        node, new = self._get(path, "mesh", key, lambda: self.scene.add_mesh_simple(
            path, verts, faces, color=color, opacity=opacity, side=side,  # type: ignore[arg-type]
            flat_shading=flat_shading, cast_shadow=cast_shadow, receive_shadow=False))
        if new:
            node.values.update(vertices=verts, color=tuple(color))
        self._set(node, vertices=verts, color=tuple(color))

    def sphere(self, path: str, radius: float, color: V.Color, position: FloatArray, *,
               opacity: float | None = None, on_create: Callable[[Any], None] | None = None,
               move: bool = True) -> None:
        pos = np.asarray(position, dtype=float)

        def create() -> Any:
            h = self.scene.add_icosphere(path, radius=radius, color=color, subdivisions=3, opacity=opacity,
                                         position=pos, cast_shadow=False, receive_shadow=False)
            if on_create is not None:
                on_create(h)
            return h

        node, new = self._get(path, "sphere", (opacity,), create)
        if new:
            node.values.update(radius=radius, color=tuple(color), position=pos)
        vals: dict[str, Any] = dict(radius=float(radius), color=tuple(color))
        if move:
            vals["position"] = pos
        self._set(node, **vals)

    def arrows(self, path: str, points: FloatArray, color: V.Color, *, shaft: float, head_radius: float,
               head_length: float) -> None:
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 2, 3)
        if len(pts) == 0:
            return
        colors = np.tile(np.array(color, dtype=np.uint8), (len(pts), 1))
        key = (len(pts), round(shaft, 9), round(head_radius, 9), round(head_length, 9))
        node, new = self._get(path, "arrows", key, lambda: self.scene.add_arrows(
            path, pts, colors, shaft_radius=shaft, head_radius=head_radius, head_length=head_length))
        if new:
            node.values.update(points=pts, colors=colors)
        self._set(node, points=pts, colors=colors)

    def lines(self, path: str, points: FloatArray, color: V.Color, *, thickness: float = 2.0) -> None:
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 2, 3)
        if len(pts) == 0:
            return
        colors = np.tile(np.array(color, dtype=np.uint8), (len(pts), 2, 1))
        key = (len(pts), thickness)
        node, new = self._get(path, "lines", key, lambda: self.scene.add_line_segments(
            path, pts, colors, thickness=thickness, thickness_units="screen"))
        if new:
            node.values.update(points=pts, colors=colors)
        self._set(node, points=pts, colors=colors)

    def label(self, path: str, text: str, position: FloatArray, *, anchor: str = "bottom-center") -> None:
        pos = np.asarray(position, dtype=float)
        node, new = self._get(path, "label", (anchor,), lambda: self.scene.add_label(
            path, text, position=pos, anchor=anchor, font_screen_scale=0.85))  # type: ignore[arg-type]
        if new:
            node.values.update(text=text, position=pos)
        self._set(node, text=text, position=pos)

    def axes(self, path: str, length: float, position: FloatArray) -> None:
        """A frame showing its x (red), y (green), z (blue) axes, ``length`` long."""
        pos = np.asarray(position, dtype=float)
        node, new = self._get(path, "axes", (round(length, 9),), lambda: self.scene.add_frame(
            path, show_axes=True, axes_length=length, axes_radius=0.04 * length, origin_radius=0.07 * length,
            position=pos))
        if new:
            node.values.update(position=pos)
        self._set(node, position=pos)

    def grid(self, path: str, size: float, cell: float) -> None:
        self._get(path, "grid", (round(size, 9), round(cell, 9)), lambda: self.scene.add_grid(
            path, width=size, height=size, plane="xy", cell_size=cell, section_size=5 * cell,
            cell_color=(205, 210, 218), section_color=(160, 168, 180), plane_color=(236, 239, 244),
            plane_opacity=0.55, shadow_opacity=0.0, fade_distance=6 * size))


def _nice(x: float) -> float:
    """The 1-2-5 number at or below ``x``."""
    e = 10.0 ** math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * e <= x:
            return m * e
    return e


#: Width of the floating control panel ("large": 24 em of 16 px) and its margin [px].
PANEL_PX = 24 * 16 + 24
#: Sizes (x the object's extent) a reset view keeps in the free part of the canvas.
FRAMED = 2.0


@dataclass(frozen=True)
class Sizes:
    """Display sizes, all relative to the object's extent L."""

    L: float

    @property
    def finger_radius(self) -> float:
        return 0.055 * self.L

    @property
    def contact_radius(self) -> float:
        return 0.028 * self.L

    @property
    def cone(self) -> float:
        return 0.32 * self.L

    @property
    def command(self) -> float:
        return 0.6 * self.L

    @property
    def shaft(self) -> float:
        return 0.012 * self.L

    @property
    def head_radius(self) -> float:
        return 0.032 * self.L

    @property
    def head_length(self) -> float:
        return 0.07 * self.L


def finger_color(solved: Solved, i: int) -> V.Color:
    if not solved.plan.stable:
        return V.UNSTABLE_COLOR
    return V.FORCE_COLOR if solved.plan.best.modes[i] is Mode.FORCE else V.POSITION_COLOR


def finger_label(solved: Solved, i: int) -> str:
    if not solved.plan.stable:
        return f"F{i}"
    f = solved.plan.best.f_com[i]
    if solved.plan.best.modes[i] is Mode.FORCE and f is not None:
        return f"F{i} force {f:.3g} N"
    return f"F{i} position"


class SceneView:
    """The drawing of one browser's scene.  Thread-safe: every call takes ``lock``."""

    def __init__(self, client: viser.ClientHandle, drag_callback: Callable[[int], DragCallback]) -> None:
        self.client = client
        self.retained = Retained(client.scene)
        self.lock = threading.RLock()
        self._drag_callback = drag_callback
        self._sizes: Sizes | None = None
        self._mesh_cache: tuple[FloatArray, NDArray[np.int64], FloatArray, list[Any]] | None = None

    def _mesh_parts(self, vertices: FloatArray, faces: NDArray[np.int64]) -> tuple[FloatArray, list[Any]]:
        c = self._mesh_cache
        if c is None or not (_same(c[0], vertices) and _same(c[1], faces)):
            edges = V.feature_edges(vertices, faces)
            facets = [V.submesh(vertices, faces, g) for g in V.facet_groups(vertices, faces)]
            c = self._mesh_cache = (np.array(vertices), np.array(faces), edges, facets)
        return c[2], c[3]

    def _feature_edges(self, vertices: FloatArray, faces: NDArray[np.int64]) -> FloatArray:
        return self._mesh_parts(vertices, faces)[0]

    def _facets(self, vertices: FloatArray, faces: NDArray[np.int64]) -> list[Any]:
        return self._mesh_parts(vertices, faces)[1]

    def _register_drag(self, i: int) -> Callable[[Any], None]:
        def attach(handle: Any) -> None:
            handle.on_drag(self._drag_callback(i))
        return attach

    def finger_sphere_center(self, point: FloatArray, normal: FloatArray) -> FloatArray:
        """The sphere sits on the surface, outside: centre = point - r n (n inward)."""
        r = self._sizes.finger_radius if self._sizes else 0.0
        return np.asarray(point, float) - r * np.asarray(normal, float)

    def pointer_label(self, point: FloatArray, normal: FloatArray) -> None:
        """The point under the pointer (object frame), next to the dragged sphere (call holding ``lock``)."""
        S = self._sizes
        if S is None:
            return
        p = np.asarray(point, float)
        text = "(" + ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in p) + ")"
        self.retained.label("/object/drag_point", text, p - 3.2 * S.finger_radius * np.asarray(normal, float),
                            anchor="center-left")

    def move_finger(self, i: int, point: FloatArray, normal: FloatArray, *, blocking: bool = True) -> bool:
        """Put fingertip ``i``'s sphere at ``point`` at once (while the plan is being re-solved).

        ``blocking=False`` (the drag handler, on the event loop): if a draw holds
        the lock, do nothing and return False -- the re-solved draw moves it.
        """
        if not self.lock.acquire(blocking=blocking):
            return False
        try:
            node = self.retained.nodes.get(f"/object/fingers/{i}/sphere")
            if node is None:
                return False
            pos = self.finger_sphere_center(point, normal)
            self.retained._set(node, position=pos)
            self.pointer_label(point, normal)
            return True
        finally:
            self.lock.release()

    def draw(self, solved: Solved, dragging: int | None = None) -> None:
        """Draw the whole scene for ``solved`` (call inside ``client.atomic()``)."""
        with self.lock:
            R = self.retained
            R.begin()
            self._draw(solved, dragging)
            R.sweep()

    def _draw(self, solved: Solved, dragging: int | None) -> None:
        R = self.retained
        sc, plan, pose = solved.scenario, solved.plan, solved.pose
        body = sc.body
        S = Sizes(body.extent)
        self._sizes = S
        up = pose.up_in_object()
        arrow = dict(shaft=S.shaft, head_radius=S.head_radius, head_length=S.head_length)
        thin = dict(shaft=0.6 * S.shaft, head_radius=0.7 * S.head_radius, head_length=0.8 * S.head_length)

        floor, cell = max(8.0 * S.L, 2.0), _nice(S.L / 4.0)
        R.grid("/floor", size=floor, cell=cell)
        self._world_axes(floor, cell, S)
        R.frame("/object", pose.wxyz, pose.position)
        R.axes("/object/axes", 0.35 * S.L, np.zeros(3))
        R.lines("/object/edges", self._feature_edges(body.vertices, body.faces), V.EDGE_COLOR, thickness=2.0)

        # centre of mass and gravity (world -z)
        R.sphere("/object/com", 0.035 * S.L, (25, 25, 25), body.com)
        if sc.gravity > 0:
            g_end = body.com - 0.45 * S.L * up
            R.arrows("/object/gravity", np.array([[body.com, g_end]]), V.GRAVITY_COLOR, **thin)
            R.label("/object/gravity/label", f"Mg = {body.mass * sc.gravity:.3g} N", g_end, anchor="top-center")

        # force scale: the weight is drawn 0.6 L long -- but no force arrow longer than 4 x 0.6 L (a 1e-300 kg
        # object pinched with 10 N would otherwise draw arrows beyond float32, i.e. infinitely long)
        weight = body.mass * sc.gravity
        forces = [] if plan.nominal is None else [*plan.nominal.env, *plan.nominal.fingers]
        largest = max([float(np.linalg.norm(f)) for f in forces] + [0.0])
        ref = max(weight, largest / 4.0)
        if not (math.isfinite(ref) and ref > 0.0):
            ref = 1.0
        per_newton = 0.6 * S.L / ref

        self._draw_contacts(plan, S, thin, per_newton, dragging)
        self._draw_fingers(solved, S, thin, per_newton, up, dragging)
        self._draw_motion(sc, S, up, arrow)
        # The translucent object, one node per facet (see view.facet_groups).
        for k, (fv, ff) in enumerate(self._facets(body.vertices, body.faces)):
            R.mesh(f"/object/mesh/{k}", fv, ff, V.OBJECT_COLOR, opacity=0.4, side="front")

    def _draw_contacts(self, plan: Any, S: Sizes, thin: dict[str, float], per_newton: float,
                       dragging: int | None) -> None:
        R = self.retained
        # environment contacts
        for k, c in enumerate(plan.model.env):
            base = f"/object/contacts/{k}"
            if c.state is ContactState.STATIC:
                R.sphere(f"{base}/point", S.contact_radius, V.STATIC_COLOR, c.point)
                if dragging is None:  # while dragging: outlines only (lighter updates)
                    verts, faces = V.cone_mesh(c.point, c.edges, S.cone)
                    R.mesh(f"{base}/cone", verts, faces, V.STATIC_COLOR, opacity=0.3, side="double")
                R.lines(f"{base}/cone_edges", V.cone_outline(c.point, c.edges, S.cone), V.STATIC_COLOR,
                        thickness=1.5)
            elif c.state is ContactState.SLIDING:
                R.sphere(f"{base}/point", S.contact_radius, V.SLIDING_COLOR, c.point)
                e = c.edges[:, 0]
                R.arrows(f"{base}/edge", np.array([[c.point, c.point + S.cone * e]]), V.SLIDING_COLOR,
                         shaft=0.45 * S.shaft, head_radius=0.6 * S.head_radius, head_length=0.7 * S.head_length)
            else:
                R.sphere(f"{base}/point", 0.7 * S.contact_radius, V.DROPPED_COLOR, c.point, opacity=0.5)
            if plan.nominal is not None:
                f = plan.nominal.env[k]
                if np.linalg.norm(f) * per_newton > 0.02 * S.L:
                    R.arrows(f"{base}/force", np.array([[c.point, c.point + per_newton * f]]), V.NOMINAL_COLOR,
                             **thin)

    def _draw_fingers(self, solved: Solved, S: Sizes, thin: dict[str, float], per_newton: float,
                      up: FloatArray, dragging: int | None) -> None:
        R = self.retained
        plan = solved.plan
        # fingertips
        for i, fc in enumerate(plan.model.fingers):
            base = f"/object/fingers/{i}"
            color = finger_color(solved, i)
            n = fc.normal
            centre = fc.point - S.finger_radius * n
            R.sphere(f"{base}/sphere", S.finger_radius, color, centre, on_create=self._register_drag(i),
                     move=dragging != i)
            if dragging is None:
                verts, faces = V.cone_mesh(fc.point, fc.edges, S.cone)
                R.mesh(f"{base}/cone", verts, faces, color, opacity=0.28, side="double")
            elif dragging == i:
                self.pointer_label(fc.point, n)
            R.lines(f"{base}/cone_edges", V.cone_outline(fc.point, fc.edges, S.cone), color, thickness=1.5)
            outer = fc.point - n * (2 * S.finger_radius + S.command)
            inner = fc.point - n * (2 * S.finger_radius)
            f_com = plan.best.f_com[i] if plan.stable else None
            if plan.stable and plan.best.modes[i] is Mode.FORCE and f_com is not None and fc.f_max > 0:
                ratio = min(max(f_com / fc.f_max, 0.0), 1.0)
                R.lines(f"{base}/f_max", np.array([[outer, inner]]), V.FMAX_COLOR, thickness=1.5)
                if ratio > 1e-3:
                    start = inner - n * (S.command * ratio)
                    R.arrows(f"{base}/command", np.array([[start, inner]]), V.FORCE_COLOR,
                             shaft=1.6 * S.shaft, head_radius=1.3 * S.head_radius, head_length=S.head_length)
            R.label(f"{base}/label", finger_label(solved, i), centre + 1.5 * S.finger_radius * up)
            if plan.nominal is not None:
                f = plan.nominal.fingers[i]
                if np.linalg.norm(f) * per_newton > 0.02 * S.L:
                    R.arrows(f"{base}/force", np.array([[fc.point, fc.point + per_newton * f]]), V.NOMINAL_COLOR,
                             **thin)

    def _draw_motion(self, sc: Any, S: Sizes, up: FloatArray, arrow: dict[str, float]) -> None:
        R = self.retained
        body = sc.body
        # desired motion
        lin, ang = np.asarray(sc.linear, float), np.asarray(sc.angular, float)
        top = float(np.max((body.hull_vertices - body.com) @ up))
        if np.linalg.norm(lin) > 0 and np.linalg.norm(ang) == 0:
            start = body.com + (top + 0.3 * S.L) * up
            d = lin / np.linalg.norm(lin)
            R.arrows("/object/motion/linear", np.array([[start, start + 0.7 * S.L * d]]), V.MOTION_COLOR,
                     shaft=1.3 * S.shaft, head_radius=1.2 * S.head_radius, head_length=1.2 * S.head_length)
            R.label("/object/motion/label", "motion", start + 0.35 * S.L * d, anchor="bottom-center")
        elif np.linalg.norm(ang) > 0:
            w = ang / np.linalg.norm(ang)
            about = np.asarray(sc.about, float)
            # the axis through `about`, long enough to cross the object
            half = 0.9 * S.L
            R.lines("/object/motion/axis", np.array([[about - half * w, about + half * w]]), V.MOTION_COLOR,
                    thickness=2.5)
            tip = about + half * w
            R.arrows("/object/motion/direction", np.array([[tip - 0.25 * S.L * w, tip + 0.05 * S.L * w]]),
                     V.MOTION_COLOR, **arrow)
            arc = V.rotation_arc(tip - 0.12 * S.L * w, w, 0.13 * S.L, 270.0)
            R.lines("/object/motion/arc", np.stack([arc[:-1], arc[1:]], axis=1), V.MOTION_COLOR, thickness=2.5)
            tangent = arc[-1] - arc[-2]
            tangent /= np.linalg.norm(tangent)
            R.arrows("/object/motion/arc_head", np.array([[arc[-1] - 0.02 * S.L * tangent,
                                                          arc[-1] + 0.05 * S.L * tangent]]),
                     V.MOTION_COLOR, shaft=0.5 * S.shaft, head_radius=0.9 * S.head_radius,
                     head_length=0.8 * S.head_length)
            if np.linalg.norm(lin) > 0:
                start = body.com + (top + 0.3 * S.L) * up
                d = lin / np.linalg.norm(lin)
                R.arrows("/object/motion/linear", np.array([[start, start + 0.7 * S.L * d]]), V.MOTION_COLOR,
                         **arrow)
            R.label("/object/motion/label", "rotation axis", tip, anchor="bottom-center")

    def _world_axes(self, floor: float, cell: float, S: Sizes) -> None:
        """World x, y, z arrows on the floor in front of the object (left), labelled, and the grid's cell size."""
        R = self.retained
        corner = np.array([-0.55 * S.L, -0.8 * S.L, 0.0])
        length = min(cell, 0.3 * S.L)
        R.axes("/world/axes", length, corner)
        for k, name in enumerate("xyz"):
            tip = np.zeros(3)
            tip[k] = 1.12 * length
            R.label(f"/world/axes/{name}", name, tip, anchor="center-center")
        R.label("/world/scale", f"world · grid {cell:g} m", corner + np.array([0.0, -0.3 * length, 0.0]),
                anchor="top-center")

    def set_camera(self, solved: Solved) -> None:
        """A fixed, known view from the front right, above, framing the object in the part of the
        canvas the panel leaves free (the browser tests rely on reading the camera back)."""
        cam = self.client.camera
        L = solved.scenario.body.extent
        height = float(np.max(solved.pose.to_world(solved.scenario.body.hull_vertices)[:, 2]))
        W = float(cam.image_width) if cam.image_width > 0 else 1400.0
        H = float(cam.image_height) if cam.image_height > 0 else 900.0
        fov = math.radians(45.0)
        tan_half = math.tan(0.5 * fov)
        free = max(W - PANEL_PX, 0.4 * W)  # canvas width left of the floating panel [px]
        # far enough that about 2 L (the object, its cones and labels) fits the free width and the height
        distance = max(3.1 * L, FRAMED * L * H / (2.0 * tan_half * 0.85 * free))
        target = np.array([0.0, 0.0, 0.4 * height])
        direction = np.array([1.0, -1.45, 0.95])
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
