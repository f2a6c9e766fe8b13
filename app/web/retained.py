"""Scene nodes drawn again and again: ``Retained`` creates a node the first time, then updates it in place.

``Retained`` keeps every node it created by path and, on the next draw,
updates the nodes in place (positions, colours, vertex arrays) instead of
re-creating them; nodes not drawn again are removed (``begin`` ... ``sweep``).
A node whose kind or fixed properties (``key``) change is created anew.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import viser
from numpy.typing import NDArray

from app.web.view import Color

FloatArray = NDArray[np.float64]
#: Which faces of a mesh are drawn.
Side = Literal["front", "back", "double"]
#: Where a label's text sits relative to its position.
Anchor = Literal[
    "top-left",
    "top-center",
    "top-right",
    "center-left",
    "center-center",
    "center-right",
    "bottom-left",
    "bottom-center",
    "bottom-right",
]


@dataclass
class Node:
    """A drawn scene node: its kind, the properties it was created with, its handle, the values last set."""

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
        self.nodes: dict[str, Node] = {}
        self._touched: set[str] = set()
        #: nodes to create anew, under the same name, at their next draw (``renew``)
        self._renew: set[str] = set()
        #: nodes created and properties sent since this object was made
        self.created = 0
        self.updated = 0

    def begin(self) -> None:
        """Start a draw: nodes not drawn again before ``sweep`` will be removed."""
        self._touched = set()

    def sweep(self) -> None:
        """End a draw: remove the nodes not drawn since ``begin``."""
        for path in sorted(set(self.nodes) - self._touched, key=len, reverse=True):
            self.remove(path)

    def remove(self, path: str) -> None:
        """Remove the node at ``path`` and forget it and its descendants."""
        node = self.nodes.pop(path, None)
        if node is not None:
            try:
                node.handle.remove()
            except Exception:
                pass
            # viser removes the node's descendants with it: forget them (they are re-created when drawn)
            for child in [p for p in self.nodes if p.startswith(path + "/")]:
                del self.nodes[child]

    def renew(self) -> None:
        """Create every node anew at its next draw, under its name (viser replaces it in place, children kept).

        A scene recording started now then holds the creation of every node drawn.
        """
        self._renew = set(self.nodes)

    def _get(self, path: str, kind: str, key: tuple[Any, ...], create: Callable[[], Any]) -> tuple[Node, bool]:
        self._touched.add(path)
        node = self.nodes.get(path)
        renewed = path in self._renew
        self._renew.discard(path)
        if node is not None and node.kind == kind and node.key == key and not renewed:
            return node, False
        if node is not None and not renewed:
            self.remove(path)
            self._touched.add(path)
        node = Node(kind, key, create())
        self.nodes[path] = node
        self.created += 1
        return node, True

    def _set(self, node: Node, **values: Any) -> None:
        for name, value in values.items():
            if name in node.values and _same(node.values[name], value):
                continue
            setattr(node.handle, name, value)
            node.values[name] = value
            self.updated += 1

    def handle(self, path: str) -> Any:
        """Return the viser handle of the node at ``path`` (None if it is not drawn)."""
        node = self.nodes.get(path)
        return None if node is None else node.handle

    def move(self, path: str, position: FloatArray) -> bool:
        """Move the drawn node at ``path`` (without a draw); False if there is none."""
        node = self.nodes.get(path)
        if node is None:
            return False
        self._set(node, position=np.asarray(position, dtype=float))
        return True

    # ---- node kinds

    def frame(self, path: str, wxyz: FloatArray, position: FloatArray) -> None:
        """Draw a frame without axes (its children are drawn in it): orientation (w, x, y, z), position."""
        node, new = self._get(
            path, "frame", (), lambda: self.scene.add_frame(path, show_axes=False, wxyz=wxyz, position=position)
        )
        vals = dict(wxyz=np.asarray(wxyz, float), position=np.asarray(position, float))
        if new:
            node.values.update(vals)
        self._set(node, **vals)

    def mesh(
        self,
        path: str,
        vertices: FloatArray,
        faces: NDArray[np.int64],
        color: Color,
        *,
        opacity: float | None = None,
        side: Side = "front",
        flat_shading: bool = True,
        cast_shadow: bool = False,
    ) -> None:
        """Draw a mesh of one colour; its vertices and colour update in place, new faces make a new node."""
        faces = np.asarray(faces, dtype=np.int64)
        verts = np.asarray(vertices, dtype=np.float32)
        key = (faces.shape, faces.tobytes(), opacity, side, flat_shading, cast_shadow)
        node, new = self._get(
            path,
            "mesh",
            key,
            lambda: self.scene.add_mesh_simple(
                path,
                verts,
                faces,
                color=color,
                opacity=opacity,
                side=side,
                flat_shading=flat_shading,
                cast_shadow=cast_shadow,
                receive_shadow=False,
            ),
        )
        if new:
            node.values.update(vertices=verts, color=tuple(color))
        self._set(node, vertices=verts, color=tuple(color))

    def sphere(
        self,
        path: str,
        radius: float,
        color: Color,
        position: FloatArray,
        *,
        opacity: float | None = None,
        on_create: Callable[[Any], None] | None = None,
        move: bool = True,
    ) -> None:
        """Draw a sphere; ``on_create(handle)`` runs when it is created; ``move=False`` leaves its position as it is."""
        pos = np.asarray(position, dtype=float)

        def create() -> Any:
            h = self.scene.add_icosphere(
                path,
                radius=radius,
                color=color,
                subdivisions=3,
                opacity=opacity,
                position=pos,
                cast_shadow=False,
                receive_shadow=False,
            )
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

    def arrows(
        self, path: str, points: FloatArray, color: Color, *, shaft: float, head_radius: float, head_length: float
    ) -> None:
        """Draw arrows (N, 2, 3) from ``points[:, 0]`` to ``points[:, 1]``, one colour (none drawn for N = 0)."""
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 2, 3)
        if len(pts) == 0:
            return
        colors = np.tile(np.array(color, dtype=np.uint8), (len(pts), 1))
        key = (len(pts), round(shaft, 9), round(head_radius, 9), round(head_length, 9))
        node, new = self._get(
            path,
            "arrows",
            key,
            lambda: self.scene.add_arrows(
                path, pts, colors, shaft_radius=shaft, head_radius=head_radius, head_length=head_length
            ),
        )
        if new:
            node.values.update(points=pts, colors=colors)
        self._set(node, points=pts, colors=colors)

    def lines(self, path: str, points: FloatArray, color: Color, *, thickness: float = 2.0) -> None:
        """Draw line segments (N, 2, 3), one colour, ``thickness`` in screen pixels (none drawn for N = 0)."""
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 2, 3)
        if len(pts) == 0:
            return
        colors = np.tile(np.array(color, dtype=np.uint8), (len(pts), 2, 1))
        key = (len(pts), thickness)
        node, new = self._get(
            path,
            "lines",
            key,
            lambda: self.scene.add_line_segments(path, pts, colors, thickness=thickness, thickness_units="screen"),
        )
        if new:
            node.values.update(points=pts, colors=colors)
        self._set(node, points=pts, colors=colors)

    def label(self, path: str, text: str, position: FloatArray, *, anchor: Anchor = "bottom-center") -> None:
        """Draw a text label at ``position``."""
        pos = np.asarray(position, dtype=float)
        node, new = self._get(
            path,
            "label",
            (anchor,),
            lambda: self.scene.add_label(path, text, position=pos, anchor=anchor, font_screen_scale=0.85),
        )
        if new:
            node.values.update(text=text, position=pos)
        self._set(node, text=text, position=pos)

    def axes(self, path: str, length: float, position: FloatArray) -> None:
        """Draw a frame showing its x (red), y (green), z (blue) axes, ``length`` long."""
        pos = np.asarray(position, dtype=float)
        node, new = self._get(
            path,
            "axes",
            (round(length, 9),),
            lambda: self.scene.add_frame(
                path,
                show_axes=True,
                axes_length=length,
                axes_radius=0.04 * length,
                origin_radius=0.07 * length,
                position=pos,
            ),
        )
        if new:
            node.values.update(position=pos)
        self._set(node, position=pos)

    def grid(self, path: str, size: float, cell: float) -> None:
        """Draw the floor grid: ``size`` wide, cells of ``cell`` [m] (created once per size)."""
        self._get(
            path,
            "grid",
            (round(size, 9), round(cell, 9)),
            lambda: self.scene.add_grid(
                path,
                width=size,
                height=size,
                plane="xy",
                cell_size=cell,
                section_size=5 * cell,
                cell_color=(205, 210, 218),
                section_color=(160, 168, 180),
                plane_color=(236, 239, 244),
                plane_opacity=0.55,
                shadow_opacity=0.0,
                fade_distance=6 * size,
            ),
        )


__all__ = ["Anchor", "Node", "Retained", "Side"]
