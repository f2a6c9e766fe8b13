"""The planner's "Map" layer: the selected finger's stability map painted on the faces.

Each map point is a small disc on its face, coloured by the best stability z
there (a colour bar with the scale in the panel), grey where no combination
is stable, pale where the best modes differ from the current ones.  The map
is computed on a thread of its own (``solver.stability_map``, newest request
only, a stale computation gives up at its next chunk), so dragging never
waits for it; it is recomputed when anything but the selected finger changes.
A click on a disc moves the selected finger there.  The Map folder's
placements are ``app.web.placements``.

Scene path: ``/object/map/discs``.  The layer only reads frozen results
(``Solved``, ``StabilityMap``) and draws inside ``client.atomic()``; the
session calls ``on_plan`` after each plan it draws.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import viser
from numpy.typing import NDArray

import solver
from app.state.rotations import wxyz_turning_z_to
from app.state.solving import Solved
from app.web.hosts import BrowserHost, CanRequest, HasUi
from app.web.in_flight import put
from app.web.request import Request
from app.web.worker import LatestOnly
from solver.mechanics.faces import faces_of

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]

#: Colour of discs where no combination is stable.
GREY = (150, 150, 150)
#: Viridis at 0, 0.25, 0.5, 0.75, 1.
STOPS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float)
#: How much of a disc's colour turns to white where its modes differ from the current ones.
PALE = 0.45
#: Map points per executor chunk: a stale map gives up after at most this many solves.
CHUNK = 16
DEFAULT_SAMPLES = 300
DEFAULT_BUDGET = 300


def colormap(t: FloatArray) -> NDArray[np.uint8]:
    """(N,) values in [0, 1] -> (N, 3) viridis colours."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, 1.0) * (len(STOPS) - 1)
    k = np.minimum(t.astype(int), len(STOPS) - 2)
    f = (t - k)[:, None]
    return np.asarray(np.round(STOPS[k] * (1 - f) + STOPS[k + 1] * f), dtype=np.uint8)


def disc_colors(
    z: FloatArray, modes: list[tuple[str, ...] | None], current: tuple[str, ...] | None, z_range: tuple[float, float]
) -> NDArray[np.uint8]:
    """(N, 3) colours: by z over ``z_range``, grey where z is NaN, pale where modes differ from ``current``."""
    lo, hi = z_range
    c = colormap((np.nan_to_num(z, nan=lo) - lo) / max(hi - lo, 1e-12)).astype(float)
    differs = np.array([m is not None and current is not None and m != current for m in modes], dtype=bool)
    c[differs] = c[differs] * (1 - PALE) + 255.0 * PALE
    c[np.isnan(z)] = GREY
    return np.asarray(np.round(c), dtype=np.uint8)


def colorbar_image(width: int = 256, height: int = 14) -> NDArray[np.uint8]:
    """Return the colour bar image (height, width, 3)."""
    row = colormap(np.linspace(0.0, 1.0, width))
    return np.repeat(row[None, :, :], height, axis=0)


def pick(points: FloatArray, origin: FloatArray, direction: FloatArray, radius: float) -> int | None:
    """Return the map point (index into ``points`` (N, 3)) a ray hits first, within ``radius``; None if none."""
    d = direction / max(float(np.linalg.norm(direction)), 1e-300)
    rel = points - origin[None, :]
    t = rel @ d
    off = np.linalg.norm(rel - t[:, None] * d[None, :], axis=1)
    near = np.flatnonzero((off <= radius) & (t > 0))
    if len(near) == 0:
        return None
    return int(near[np.argmin(t[near])])


def disc_mesh(sides: int = 8) -> tuple[FloatArray, NDArray[np.int64]]:
    """Return a unit disc in the xy plane facing +z: (sides + 1, 3) vertices and (sides, 3) faces."""
    t = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    v = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.cos(t), np.sin(t), np.zeros(sides)], axis=1)])
    f = np.array([[0, 1 + k, 1 + (k + 1) % sides] for k in range(sides)], dtype=np.int64)
    return v, f


def map_key(solved: Solved, finger: int, samples: int) -> str:
    """Return what a map depends on: the scenario without the mapped finger's point, the finger, the samples."""
    data = json.loads(json.dumps(solved.data))
    if 0 <= finger < len(data.get("fingers", [])):
        data["fingers"][finger] = {k: v for k, v in data["fingers"][finger].items() if k not in ("point", "normal")}
    return json.dumps([data, finger, samples, str(solved.base_dir)], sort_keys=True)


class MapHost(BrowserHost, HasUi, CanRequest, Protocol):
    """What the Map folder (map and placements) uses of its browser's session."""


def guarded(host: MapHost, title: str, action: Callable[[], None]) -> Callable[[Any], None]:
    """Return a callback running ``action`` on the browser's own events; a failure is notified as ``title``."""

    def cb(event: Any) -> None:
        if getattr(event, "client", None) is None or host.closed:
            return
        try:
            action()
        except Exception as exc:  # a bad click must never stop the planner
            log.exception("%s action failed", title)
            host.notify(title, f"{type(exc).__name__}: {exc}", "red")

    return cb


class _Stale(Exception):
    """A newer map was asked for: this one stops."""


@dataclass(frozen=True)
class _Job:
    solved: Solved
    finger: int
    samples: int
    key: str
    faces: tuple[int, ...] | None = None  # the faces allowed (None: all)


class MapLayer:
    """The map part of one browser's Map folder: its handles (created inside the folder) and the discs."""

    def __init__(self, host: MapHost, finger_menu: viser.GuiDropdownHandle[str]) -> None:
        self.host = host
        self.client = host.client
        gui = self.client.gui
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-map")
        self.worker: LatestOnly[_Job] = LatestOnly(self._pool, self._compute)
        self.key: str | None = None  # of the newest map asked for
        self.map: solver.StabilityMap | None = None  # the map on screen
        self.map_solved: Solved | None = None
        self.discs: Any = None
        self.maps_drawn = 0
        self.radius = 0.0
        #: the faces the map may use ("Faces allowed", ``app.web.face_choice``; None: every face)
        self.faces: Callable[[], tuple[int, ...] | None] = lambda: None
        self.show = gui.add_checkbox(
            "Show map", initial_value=False, hint="paint the selected finger's best stability over the faces"
        )
        self.samples = gui.add_slider("Map points", min=50, max=1000, step=50, initial_value=DEFAULT_SAMPLES)
        self.bar = gui.add_image(colorbar_image(), label="z")
        self.scale = gui.add_markdown("Map off.")
        #: the folder's progress bar (the placements' too)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.show.on_update(guarded(host, "Map", self._toggle))
        self.samples.on_update(guarded(host, "Map", self._refresh))
        # another finger selected in the panel: its map
        finger_menu.on_update(guarded(host, "Map", lambda: self._refresh(str(finger_menu.value))))

    def close(self) -> None:
        """Stop computing (a running chunk gives up)."""
        self.key = None
        self.worker.close()
        self._pool.shutdown(wait=False, cancel_futures=True)

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Block until no map is being computed (tests)."""
        return self.worker.wait_idle(timeout)

    # ---- the map

    def on_plan(self, solved: Solved, finger: int | None = None) -> None:
        """After each drawn plan: a new map when anything else than the mapped finger changed; else re-dim."""
        if not self.show.value:
            return
        finger = min(int(self.host.ui.selected) if finger is None else finger, solved.scenario.n - 1)
        if finger < 0:
            return
        faces = self.faces()
        key = map_key(solved, finger, int(self.samples.value)) + f"|faces={faces}"
        if key != self.key:
            self.key = key
            self.worker.submit(_Job(solved, finger, int(self.samples.value), key, faces))
        elif self.map is not None:
            self._draw(solved)

    def _toggle(self) -> None:
        if not self.show.value:
            self.key = None
            with self.client.atomic():
                if self.discs is not None:
                    self.discs.remove()
                    self.discs = None
                self.scale.content = "Map off."
            return
        self._refresh()

    def _refresh(self, menu: str | None = None) -> None:
        good = self.host.state.good
        if good is not None and self.show.value:
            finger = int(menu) if menu is not None and menu.isdecimal() and len(menu) <= 3 else None
            self.key = None
            self.on_plan(good, finger)

    def _compute(self, job: _Job) -> None:
        if job.key != self.key or self.host.closed:
            return

        def progress(done: int, total: int) -> None:
            if job.key != self.key or self.host.closed:
                raise _Stale
            put(self.progress, 100.0 * done / max(total, 1))

        self.progress.visible = True
        put(self.progress, 0.0)
        self.scale.content = f"Computing the map of finger {job.finger} ({job.samples} points)..."
        try:
            m = solver.stability_map(
                job.solved.scenario, job.finger, job.samples, allow_faces=job.faces, chunk=CHUNK, progress=progress
            )
        except _Stale:
            return
        except solver.GrasplessError as exc:
            self.scale.content = f"No map: {exc}"
            return
        finally:
            self.progress.visible = False
        if job.key != self.key or self.host.closed:
            return
        self.map, self.map_solved = m, job.solved
        good = self.host.state.good
        self._draw(good if good is not None else job.solved)

    def _scale_text(self, m: solver.StabilityMap, lo: float, hi: float) -> str:
        z = m.stability
        stable = int((~np.isnan(z)).sum())
        if not stable:
            return f"Finger {m.finger}: no stable mode at any of the {len(z)} points (all grey)."
        return (
            f"Finger {m.finger}: z from **{lo:.3g}** (dark) to **{hi:.3g}** (yellow); {stable} of {len(z)} "
            f"points stable, grey: no stable mode, pale: other modes than now. Click a disc to move "
            f"finger {m.finger} there."
        )

    def _draw(self, current: Solved) -> None:
        m = self.map
        if m is None:
            return
        z = m.stability
        ok = ~np.isnan(z)
        lo, hi = (float(np.min(z[ok])), float(np.max(z[ok]))) if ok.any() else (0.0, 1.0)
        cur = tuple(x.value for x in current.plan.best.modes) if current.plan.stable else None
        colors = disc_colors(z, [r.modes for r in m.results], cur, (lo, hi))
        body = m.scenario.body
        self.radius = 0.45 * math.sqrt(sum(f.area for f in faces_of(body)) / max(len(z), 1))
        pos = m.surface.points + 0.004 * body.extent * m.surface.normal
        wxyz = wxyz_turning_z_to(m.surface.normal)
        with self.client.atomic():
            if self.discs is None or len(self.discs.batched_positions) != len(pos):
                if self.discs is not None:
                    self.discs.remove()
                v, f = disc_mesh()
                self.discs = self.client.scene.add_batched_meshes_simple(
                    "/object/map/discs",
                    v * self.radius,
                    f,
                    wxyz,
                    pos,
                    batched_colors=colors,
                    lod="off",
                    cast_shadow=False,
                    receive_shadow=False,
                    side="double",
                )
                self.discs.on_click(self._on_click)
            else:
                self.discs.batched_wxyzs, self.discs.batched_positions = wxyz, pos
                self.discs.batched_colors = colors
            self.scale.content = self._scale_text(m, lo, hi)
        self.client.flush()
        self.maps_drawn += 1

    def _on_click(self, event: Any) -> None:
        try:
            self.click(np.asarray(event.ray_origin, float), np.asarray(event.ray_direction, float))
        except Exception as exc:
            log.exception("map click failed")
            self.host.notify("Map", f"{type(exc).__name__}: {exc}", "red")

    def click(self, origin_world: FloatArray, direction_world: FloatArray) -> int | None:
        """Move the mapped finger to the disc a click ray (world frame) hits; the disc's index (None: none)."""
        m, solved = self.map, self.map_solved
        if m is None or solved is None:
            return None
        origin = solved.pose.to_object(origin_world)
        direction = direction_world @ solved.pose.rotation
        k = pick(m.surface.points, origin, direction, 1.5 * self.radius)
        if k is None:
            return None
        self.host.state.move_finger(m.finger, m.surface.points[k], -m.surface.normal[k])
        self.host.request(Request("edit"))
        return k


__all__ = ["MapHost", "MapLayer", "colorbar_image", "disc_colors", "disc_mesh", "guarded", "map_key", "pick"]
