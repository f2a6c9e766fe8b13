"""The planner's "Map" layer: the selected finger's stability map painted on the faces.

Each map point is a small disc on its face, coloured by the best stability z
there (a colour bar with ticks in the panel), grey where no combination
is stable, pale where the best modes differ from the current ones.  The discs
are unlit images lying inside each face (``app.web.map_draw``: exactly the bar's colours),
and the object is drawn opaque while they show (the faces behind stay hidden).  The map
is computed on a thread of its own (``solver.stability_map``, newest request
only, a stale computation gives up at its next chunk), so dragging never
waits for it; it is recomputed when anything but the selected finger changes.
A click on a disc moves the selected finger there and shows the disc's z and
modes (viser 1.1 sends clicks, not hover, to the server).  The Map folder's
placements are ``app.web.placements``.

Scene paths: ``/object/map/faces/F-T`` (face F's tile T).  The layer only reads frozen results
(``Solved``, ``StabilityMap``) and draws inside ``client.atomic()``; the
session calls ``on_plan`` after each plan it draws.
"""

from __future__ import annotations

import json
import logging
import math
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import viser
from numpy.typing import NDArray

import solver
from app.state.solving import Solved
from app.web import view as V
from app.web.hosts import BrowserHost, CanRequest, HasUi, HasView
from app.web.in_flight import put
from app.web.map_draw import (
    Sheet,
    colorbar_html,
    colorbar_image,
    disc_colors,
    mode_letters,
    sheet_image,
    sheets,
)
from app.web.request import Request
from app.web.worker import LatestOnly
from solver.mechanics.faces import faces_of

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]

#: Map points per executor chunk: a stale map gives up after at most this many solves.
CHUNK = 16
DEFAULT_SAMPLES = 300
DEFAULT_BUDGET = 300


def pick(points: FloatArray, origin: FloatArray, direction: FloatArray, radius: float) -> int | None:
    """Return the map point (index into ``points`` (N, 3)) a ray hits, within ``radius``; None if none.

    Of the points near the ray, those on the first surface it meets (within ``2 radius`` of the
    nearest along it), and of these the one nearest the ray: a click on a disc's centre picks
    that disc, not a neighbour a little closer to the camera.
    """
    d = direction / max(float(np.linalg.norm(direction)), 1e-300)
    rel = points - origin[None, :]
    t = rel @ d
    off = np.linalg.norm(rel - t[:, None] * d[None, :], axis=1)
    near = np.flatnonzero((off <= radius) & (t > 0))
    if len(near) == 0:
        return None
    front = near[t[near] <= float(np.min(t[near])) + 2.0 * radius]
    return int(front[np.argmin(off[front])])


def map_key(solved: Solved, finger: int, samples: int) -> str:
    """Return what a map depends on: the scenario without the mapped finger's point, the finger, the samples."""
    data = json.loads(json.dumps(solved.data))
    if 0 <= finger < len(data.get("fingers", [])):
        data["fingers"][finger] = {k: v for k, v in data["fingers"][finger].items() if k not in ("point", "normal")}
    return json.dumps([data, finger, samples, str(solved.base_dir)], sort_keys=True)


class MapHost(BrowserHost, HasUi, HasView, CanRequest, Protocol):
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
        #: re-dims the discs for a new plan on the map's thread (painting faces costs a drag update too much)
        self.painter: LatestOnly[Solved] = LatestOnly(self._pool, self._draw)
        self._draw_lock = threading.Lock()  # a draw and "Show map" off, one at a time
        self.key: str | None = None  # of the newest map asked for
        self.map: solver.StabilityMap | None = None  # the map on screen
        self.map_solved: Solved | None = None
        #: the discs on screen: images lying inside the faces (``map_draw``), by (face, tile)
        self.discs: dict[tuple[int, int], Any] = {}
        self._sheets: list[Sheet] = []
        self._sheets_of: solver.StabilityMap | None = None  # the map ``_sheets`` were laid out for
        self._drawn: tuple[solver.StabilityMap, bytes] | None = None  # the map and colours on screen
        self.maps_drawn = 0
        self.radius = 0.0
        #: the faces the map may use ("Faces allowed", ``app.web.face_choice``; None: every face)
        self.faces: Callable[[], tuple[int, ...] | None] = lambda: None
        self.show = gui.add_checkbox(
            "Show map", initial_value=False, hint="paint the selected finger's best stability over the faces"
        )
        self.samples = gui.add_slider("Map points", min=50, max=1000, step=50, initial_value=DEFAULT_SAMPLES)
        self.bar = gui.add_html(colorbar_html(None))
        self.scale = gui.add_markdown("Map off.")
        #: what the last clicked disc holds (viser sends no hover events: a click tells)
        self.picked = gui.add_markdown("", visible=False)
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
        self.painter.close()
        self._pool.shutdown(wait=False, cancel_futures=True)

    def wait_idle(self, timeout: float = 60.0) -> bool:
        """Block until no map is being computed or painted (tests)."""
        return self.worker.wait_idle(timeout) and self.painter.wait_idle(timeout)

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
            self.painter.submit(solved)

    def _toggle(self) -> None:
        if not self.show.value:
            self.key = None
            with self._draw_lock, self.client.atomic():
                self._remove_discs()
                self.host.view.set_object_opacity(V.OBJECT_OPACITY)
                self.scale.content = "Map off."
                self.bar.content = colorbar_html(None)
                self.picked.visible = False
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

    def _remove_discs(self) -> None:
        for handle in self.discs.values():
            handle.remove()
        self.discs, self._drawn = {}, None

    def _draw(self, current: Solved) -> None:
        with self._draw_lock:
            if self.map is not None and self.show.value and not self.host.closed:
                self._draw_map(self.map, current)

    def _draw_map(self, m: solver.StabilityMap, current: Solved) -> None:
        z = m.stability
        ok = ~np.isnan(z)
        lo, hi = (float(np.min(z[ok])), float(np.max(z[ok]))) if ok.any() else (0.0, 1.0)
        cur = tuple(x.value for x in current.plan.best.modes) if current.plan.stable else None
        colors = disc_colors(z, [r.modes for r in m.results], cur, (lo, hi))
        if self._sheets_of is not m:
            body = m.scenario.body
            self.radius = 0.45 * math.sqrt(sum(f.area for f in faces_of(body)) / max(len(z), 1))
            lift = 0.004 * body.extent
            self._sheets = sheets(faces_of(body), m.surface.points, m.surface.face, self.radius, lift)
            self._sheets_of = m
        with self.client.atomic():
            if self._drawn is None or self._drawn[0] is not m or self._drawn[1] != colors.tobytes():
                self._paint(colors)  # only when the colours changed: a drag of the mapped finger sends nothing
                self._drawn = (m, colors.tobytes())
            self.host.view.set_object_opacity(None)  # opaque: the discs behind the object stay hidden
            self.scale.content = self._scale_text(m, lo, hi)
            self.bar.content = colorbar_html((lo, hi) if ok.any() else None)
        self.client.flush()
        self.maps_drawn += 1

    def _paint(self, colors: Any) -> None:
        """Send the faces' images of discs (the same nodes updated in place while their size stays)."""
        want = {(sh.face, t): (sh, tile) for sh in self._sheets for t, tile in enumerate(sh.tiles)}
        for key in [key for key in self.discs if key not in want]:
            self.discs.pop(key).remove()
        images = {sh.face: sheet_image(sh, colors) for sh in self._sheets}
        for (f, t), (sh, (i0, i1, j0, j1)) in want.items():
            img = np.ascontiguousarray(images[f][i0:i1, j0:j1])
            centre, width, height = sh.tile_place((i0, i1, j0, j1))
            handle = self.discs.get((f, t))
            if handle is not None and handle.image.shape == img.shape:
                handle.position, handle.wxyz = centre, sh.wxyz
                handle.image = img
                continue
            if handle is not None:
                handle.remove()
            handle = self.client.scene.add_image(
                f"/object/map/faces/{f}-{t}",
                img,
                width,
                height,
                format="png",
                cast_shadow=False,
                receive_shadow=False,
                wxyz=sh.wxyz,
                position=centre,
            )
            handle.on_click(self._on_click)
            self.discs[(f, t)] = handle

    def disc_text(self, k: int) -> str:
        """Return what map point ``k`` holds: where it is, its best z and modes."""
        m = self.map
        assert m is not None
        r = m.results[k]
        p = ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in m.surface.points[k])
        z = "no stable mode" if r.stability is None else f"z = {r.stability:.3g}"
        return f"Disc at ({p}) [m]: **{z}**, modes {mode_letters(r.modes)}."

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
        self.picked.content = self.disc_text(k)
        self.picked.visible = True
        self.host.state.move_finger(m.finger, m.surface.points[k], -m.surface.normal[k])
        self.host.request(Request("edit"))
        return k


__all__ = ["MapHost", "MapLayer", "colorbar_image", "disc_colors", "guarded", "map_key", "pick"]
