"""The 3-D scene of one browser, drawn from a ``Solved`` (scenario + frozen plan).

``SceneView.draw`` lays out the whole picture in the object frame under
``/object`` through a ``Retained`` (nodes updated in place, those not drawn
again removed):

- ``/object/mesh/K`` (one translucent node per facet; opaque while the map shows:
  ``set_object_opacity``), ``/object/edges``, ``/object/com``, ``/object/gravity`` and
  ``/object/gravity/label``, ``/object/axes`` (the object frame: points are typed in it)
- the contacts, fingers and motion of ``app.web.scene_parts`` (``/object/contacts/...``,
  ``/object/fingers/...``, ``/object/motion/...``, ``/object/drag_point``)
- ``/floor`` and ``/world/...`` in the world frame

Thread-safe: every call takes ``lock``; the session draws inside ``client.atomic()``.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Coroutine
from typing import Any, Protocol

import numpy as np
import viser
from numpy.typing import NDArray

from app.state.solving import Solved
from app.web import scene_parts as P
from app.web import view as V
from app.web.retained import Retained

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
DragCallback = Callable[[viser.SceneNodeDragEvent[Any]], Coroutine[Any, Any, None]]


class HasScene(Protocol):
    """What the view draws into: a browser (``viser.ClientHandle``) or a server, by its ``scene``."""

    @property
    def scene(self) -> viser.SceneApi:
        """The scene API nodes are added to."""
        ...


class SceneView:
    """The drawing of one browser's scene; ``drag_callback(i)`` is finger ``i``'s drag handler."""

    def __init__(self, client: HasScene, drag_callback: Callable[[int], DragCallback]) -> None:
        self.retained = Retained(client.scene)
        self.lock = threading.RLock()
        self._drag_callback = drag_callback
        self._sizes: V.Sizes | None = None
        self._mesh_cache: tuple[FloatArray, IntArray, FloatArray, list[Any]] | None = None
        #: the object's opacity (None: opaque), ``set_object_opacity``
        self.object_opacity: float | None = V.OBJECT_OPACITY

    def _mesh_parts(self, vertices: FloatArray, faces: IntArray) -> tuple[FloatArray, list[Any]]:
        """Return the mesh's feature edges and facet meshes (kept while the mesh stays the same)."""
        c = self._mesh_cache
        if c is None or not (np.array_equal(c[0], vertices) and np.array_equal(c[1], faces)):
            edges = V.feature_edges(vertices, faces)
            facets = [V.submesh(vertices, faces, g) for g in V.facet_groups(vertices, faces)]
            c = self._mesh_cache = (np.array(vertices), np.array(faces), edges, facets)
        return c[2], c[3]

    def _register_drag(self, i: int) -> Callable[[Any], None]:
        def attach(handle: Any) -> None:
            handle.on_drag(self._drag_callback(i))

        return attach

    def finger_sphere_center(self, point: FloatArray, normal: FloatArray) -> FloatArray:
        """Return where a fingertip's sphere sits: on the surface, outside (centre = point - r n, n inward)."""
        r = self._sizes.finger_radius if self._sizes else 0.0
        return np.asarray(point, float) - r * np.asarray(normal, float)

    def move_finger(self, i: int, point: FloatArray, normal: FloatArray, *, blocking: bool = True) -> bool:
        """Put fingertip ``i``'s sphere at ``point`` at once (while the plan is being re-solved).

        ``blocking=False`` (the drag handler, on the event loop): if a draw holds
        the lock, do nothing and return False -- the re-solved draw moves it.
        """
        if not self.lock.acquire(blocking=blocking):
            return False
        try:
            S = self._sizes
            if S is None or not self.retained.move(
                f"/object/fingers/{i}/sphere", self.finger_sphere_center(point, normal)
            ):
                return False
            P.pointer_label(self.retained, S, point, normal)
            return True
        finally:
            self.lock.release()

    def set_object_opacity(self, opacity: float | None) -> None:
        """Draw the object with ``opacity`` (None: opaque) from now on, at once (call inside ``client.atomic()``)."""
        with self.lock:
            self.object_opacity = opacity
            if self._mesh_cache is not None and self.retained.handle("/object/mesh/0") is not None:
                self._draw_object(self._mesh_cache[3])

    def _draw_object(self, facets: list[Any]) -> None:
        """Draw the object, one node per facet (``view.facet_groups``)."""
        for k, (fv, ff) in enumerate(facets):
            self.retained.mesh(f"/object/mesh/{k}", fv, ff, V.OBJECT_COLOR, opacity=self.object_opacity, side="front")

    def draw(self, solved: Solved, dragging: int | None = None) -> None:
        """Draw the whole scene for ``solved`` (call inside ``client.atomic()``)."""
        with self.lock:
            self.retained.begin()
            self._draw(solved, dragging)
            self.retained.sweep()

    def _draw(self, solved: Solved, dragging: int | None) -> None:
        R = self.retained
        sc, pose = solved.scenario, solved.pose
        body = sc.body
        S = self._sizes = V.Sizes(body.extent)
        up = pose.up_in_object()
        floor, cell = max(8.0 * S.L, 2.0), V.nice_step(S.L / 4.0)
        R.grid("/floor", size=floor, cell=cell)
        P.draw_world_axes(R, cell, S)
        R.frame("/object", pose.wxyz, pose.position)
        R.axes("/object/axes", 0.35 * S.L, np.zeros(3))
        edges, facets = self._mesh_parts(body.vertices, body.faces)
        R.lines("/object/edges", edges, V.EDGE_COLOR, thickness=2.0)
        R.sphere("/object/com", 0.035 * S.L, (25, 25, 25), body.com)  # gravity acts at world -z
        if sc.gravity > 0:
            g_end = body.com - 0.45 * S.L * up
            R.arrows("/object/gravity", np.array([[body.com, g_end]]), V.GRAVITY_COLOR, **P.arrow_style(S, thin=True))
            R.label("/object/gravity/label", f"Mg = {body.mass * sc.gravity:.3g} N", g_end, anchor="top-center")
        per_newton = P.metres_per_newton(solved, S)
        P.draw_contacts(R, solved.plan, S, per_newton, dragging)
        P.draw_fingers(R, solved, S, per_newton, dragging, self._register_drag)
        P.draw_motion(R, solved, S)
        self._draw_object(facets)


__all__ = ["DragCallback", "HasScene", "SceneView"]
