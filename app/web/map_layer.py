"""The planner's "Map" layer: the selected finger's stability map painted on the faces, and placements.

Each map point is a small disc on its face, coloured by the best stability z
there (a colour bar with the scale in the panel), grey where no combination
is stable, pale where the best modes differ from the current ones.  The map
is computed on a thread of its own (``solver.stability_map``, newest request
only, a stale computation gives up at its next chunk), so dragging never
waits for it; it is recomputed when anything but the selected finger changes.
A click on a disc moves the selected finger there.  "Place" runs
``solver.place`` with a progress bar and lists the top placements to preview
(ghost fingertips) and apply.

Scene paths: ``/object/map/discs``, ``/object/map/preview/I``.  The layer
attaches to a ``ClientSession`` with ``attach_map_layer(session)``; it only
reads frozen results (``Solved``, ``StabilityMap``, ``Placement``) and draws
inside ``client.atomic()``.
"""

from __future__ import annotations

import json
import logging
import math
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.state.planner_state import Solved
from app.web.worker import LatestOnly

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
    """The colour bar (height, width, 3)."""
    row = colormap(np.linspace(0.0, 1.0, width))
    return np.repeat(row[None, :, :], height, axis=0)


def pick(points: FloatArray, origin: FloatArray, direction: FloatArray, radius: float) -> int | None:
    """The map point (index into ``points`` (N, 3)) a ray hits first, within ``radius`` of the ray; None if none."""
    d = direction / max(float(np.linalg.norm(direction)), 1e-300)
    rel = points - origin[None, :]
    t = rel @ d
    off = np.linalg.norm(rel - t[:, None] * d[None, :], axis=1)
    near = np.flatnonzero((off <= radius) & (t > 0))
    if len(near) == 0:
        return None
    return int(near[np.argmin(t[near])])


def quaternion_to(normal: FloatArray) -> FloatArray:
    """wxyz of the rotation taking +z to unit ``normal``."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ normal)
    if c < -1 + 1e-12:
        return np.array([0.0, 1.0, 0.0, 0.0])
    axis = np.cross(z, normal)
    q = np.array([1.0 + c, *axis])
    return q / np.linalg.norm(q)


def disc_mesh(sides: int = 8) -> tuple[FloatArray, NDArray[np.int64]]:
    """A unit disc in the xy plane facing +z: (sides + 1, 3) vertices and (sides, 3) faces."""
    t = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    v = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.cos(t), np.sin(t), np.zeros(sides)], axis=1)])
    f = np.array([[0, 1 + k, 1 + (k + 1) % sides] for k in range(sides)], dtype=np.int64)
    return v, f


def map_key(solved: Solved, finger: int, samples: int) -> str:
    """What a map depends on: the scenario without the mapped finger's point, the finger, the samples."""
    data = json.loads(json.dumps(solved.data))
    if 0 <= finger < len(data.get("fingers", [])):
        data["fingers"][finger] = {k: v for k, v in data["fingers"][finger].items() if k not in ("point", "normal")}
    return json.dumps([data, finger, samples, str(solved.base_dir)], sort_keys=True)


class _Stale(Exception):
    """A newer map was asked for: this one stops."""


@dataclass(frozen=True)
class _Job:
    solved: Solved
    finger: int
    samples: int
    key: str


class MapLayer:
    """The Map folder of one browser's panel and the map's scene nodes."""

    def __init__(self, session: Any) -> None:
        self.session = session
        self.client = session.client
        gui = self.client.gui
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-map")
        self._place_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-place")
        self.worker: LatestOnly[_Job] = LatestOnly(self._pool, self._compute)
        self.lock = threading.Lock()
        self.key: str | None = None  # of the newest map asked for
        self.map: Any = None  # the StabilityMap on screen
        self.map_solved: Solved | None = None
        self.placement: Any = None
        self.discs: Any = None
        self.ghosts: list[Any] = []
        self.maps_drawn = 0
        self.radius = 0.0
        with gui.add_folder("Map", expand_by_default=False):
            self.show = gui.add_checkbox(
                "Show map", initial_value=False, hint="paint the selected finger's best stability over the faces"
            )
            self.samples = gui.add_slider("Map points", min=50, max=1000, step=50, initial_value=DEFAULT_SAMPLES)
            self.bar = gui.add_image(colorbar_image(), label="z")
            self.scale = gui.add_markdown("Map off.")
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.budget = gui.add_number("Place: budget", initial_value=DEFAULT_BUDGET, min=10, max=20000, step=10)
            self.place = gui.add_button("Place")
            self.choices = gui.add_dropdown("Top placements", options=["(none yet)"])
            self.preview = gui.add_button("Preview")
            self.apply = gui.add_button("Apply")
        self.show.on_update(lambda e: self._safe(self._toggle, e))
        self.samples.on_update(lambda e: self._safe(self._refresh, e))
        finger_menu = getattr(session.panel, "finger", None)
        if finger_menu is not None:  # another finger selected in the panel: its map
            finger_menu.on_update(lambda e: self._safe(lambda: self._refresh(str(finger_menu.value)), e))
        self.place.on_click(lambda e: self._safe(self._start_place, e))
        self.preview.on_click(lambda e: self._safe(self._preview, e))
        self.apply.on_click(lambda e: self._safe(self._apply, e))

    # ---- plumbing

    def _safe(self, action: Any, event: Any) -> None:
        if getattr(event, "client", None) is None or self.session.closed:
            return
        try:
            action()
        except Exception as exc:  # a bad click must never stop the planner
            log.exception("map action failed")
            self.session.notify("Map", f"{type(exc).__name__}: {exc}", "red")

    def close(self) -> None:
        self.key = None
        self.worker.close()
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._place_pool.shutdown(wait=False, cancel_futures=True)

    def wait_idle(self, timeout: float = 60.0) -> bool:
        return self.worker.wait_idle(timeout)

    # ---- the map

    def on_plan(self, solved: Solved, finger: int | None = None) -> None:
        """After each drawn plan: a new map when anything else than the mapped finger changed; else re-dim."""
        if not self.show.value:
            return
        finger = min(int(self.session.selected) if finger is None else finger, solved.scenario.n - 1)
        if finger < 0:
            return
        key = map_key(solved, finger, int(self.samples.value))
        if key != self.key:
            self.key = key
            self.worker.submit(_Job(solved, finger, int(self.samples.value), key))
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
        good = self.session.state.good
        if good is not None and self.show.value:
            finger = int(menu) if menu is not None and menu.isdecimal() and len(menu) <= 3 else None
            self.key = None
            self.on_plan(good, finger)

    def _compute(self, job: _Job) -> None:
        import solver

        if job.key != self.key or self.session.closed:
            return

        def progress(done: int, total: int) -> None:
            if job.key != self.key or self.session.closed:
                raise _Stale
            self.progress.value = 100.0 * done / max(total, 1)

        self.progress.visible = True
        self.progress.value = 0.0
        self.scale.content = f"Computing the map of finger {job.finger} ({job.samples} points)..."
        try:
            m = solver.stability_map(job.solved.scenario, job.finger, job.samples, chunk=CHUNK, progress=progress)
        except _Stale:
            return
        except solver.GrasplessError as exc:
            self.scale.content = f"No map: {exc}"
            return
        finally:
            self.progress.visible = False
        if job.key != self.key or self.session.closed:
            return
        self.map, self.map_solved = m, job.solved
        good = self.session.state.good
        self._draw(good if good is not None else job.solved)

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
        self.radius = 0.45 * math.sqrt(sum(f.area for f in _faces(body)) / max(len(z), 1))
        pos = m.surface.points + 0.004 * body.extent * m.surface.normal
        wxyz = np.array([quaternion_to(n) for n in m.surface.normal])
        v, f = disc_mesh()
        with self.client.atomic():
            if self.discs is None or len(self.discs.batched_positions) != len(pos):
                if self.discs is not None:
                    self.discs.remove()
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
                self.discs.on_click(lambda e: self._safe_click(e))
            else:
                self.discs.batched_wxyzs, self.discs.batched_positions = wxyz, pos
                self.discs.batched_colors = colors
            stable = int(ok.sum())
            self.scale.content = (
                f"Finger {m.finger}: z from **{lo:.3g}** (dark) to **{hi:.3g}** (yellow); {stable} of {len(z)} "
                f"points stable, grey: no stable mode, pale: other modes than now. Click a disc to move "
                f"finger {m.finger} there."
                if stable
                else f"Finger {m.finger}: no stable mode at any of the {len(z)} points (all grey)."
            )
        self.client.flush()
        self.maps_drawn += 1

    def _safe_click(self, event: Any) -> None:
        try:
            self.click(np.asarray(event.ray_origin, float), np.asarray(event.ray_direction, float))
        except Exception as exc:
            log.exception("map click failed")
            self.session.notify("Map", f"{type(exc).__name__}: {exc}", "red")

    def click(self, origin_world: FloatArray, direction_world: FloatArray) -> int | None:
        """A click ray (world frame): move the mapped finger to the disc it hits; the disc's index."""
        m, solved = self.map, self.map_solved
        if m is None or solved is None:
            return None
        origin = solved.pose.to_object(origin_world)
        direction = direction_world @ solved.pose.rotation
        k = pick(m.surface.points, origin, direction, 1.5 * self.radius)
        if k is None:
            return None
        from app.web.server import Request

        self.session.state.move_finger(m.finger, m.surface.points[k], -m.surface.normal[k])
        self.session.request(Request("edit"))
        return k

    # ---- placement

    def _start_place(self) -> None:
        good = self.session.state.good
        if good is None:
            return
        self.place.disabled = True
        self._place_pool.submit(self._run_place, good, int(self.budget.value))

    def _run_place(self, solved: Solved, budget: int) -> None:
        import solver

        def progress(done: int, total: int) -> None:
            self.progress.value = 100.0 * done / max(total, 1)

        try:
            self.progress.visible, self.progress.value = True, 0.0
            res = solver.place(solved.scenario, budget=budget, progress=progress)
        except Exception as exc:
            log.exception("placement failed")
            self.session.notify("Placement", f"{type(exc).__name__}: {exc}", "red")
            return
        finally:
            self.progress.visible = False
            self.place.disabled = False
        self.placement = res
        labels = [
            f"{k + 1}: z = {p.result.stability:.4g}, faces {list(p.faces)}"
            for k, p in enumerate(res.placements)
            if p.result.stability is not None
        ]
        with self.client.atomic():
            self.choices.options = labels or ["(nothing stable found)"]
            if labels:
                self.choices.value = labels[0]
        self.session.notify(
            "Placement",
            f"{len(labels)} placements from {res.solves} solves; preview or apply them from the Map folder.",
            "green",
        )

    def chosen(self) -> Any:
        res = self.placement
        if res is None:
            return None
        labels = list(self.choices.options)
        k = labels.index(self.choices.value) if self.choices.value in labels else 0
        return res.placements[k] if k < len(res.placements) else None

    def _preview(self) -> None:
        p = self.chosen()
        if p is None:
            return
        r = 0.05 * self.session.state.good.scenario.body.extent if self.session.state.good else 0.05
        with self.client.atomic():
            self._clear_ghosts()
            for j, (pt, n) in enumerate(zip(p.points, p.normals)):
                self.ghosts.append(
                    self.client.scene.add_icosphere(
                        f"/object/map/preview/{j}",
                        radius=r,
                        color=(255, 140, 0),
                        opacity=0.6,
                        position=np.array(pt) - r * np.array(n),
                    )
                )
        self.session.notify(
            "Preview",
            f"z = {p.result.stability:.4g} with modes "
            f"{', '.join(p.result.modes or ())} (orange: where the fingers would go)",
            "blue",
        )

    def _clear_ghosts(self) -> None:
        for g in self.ghosts:
            g.remove()
        self.ghosts = []

    def _apply(self) -> None:
        from app.web.server import Request

        p = self.chosen()
        if p is None:
            return
        for i, pt, n in zip(self.placement.fingers, p.points, p.normals):
            self.session.state.move_finger(i, np.array(pt), np.array(n))
        with self.client.atomic():
            self._clear_ghosts()
        self.session.request(Request("edit"))


def _faces(body: Any) -> Any:
    from solver.mechanics.faces import faces_of

    return faces_of(body)


def attach_map_layer(session: Any) -> MapLayer:
    """Give a ``ClientSession`` its Map layer: called after each drawn plan, closed with the session."""
    layer = MapLayer(session)
    draw, begin_close = session._draw, session.begin_close

    def _draw(solved: Solved, req: Any, **kw: Any) -> None:
        draw(solved, req, **kw)
        if kw.get("current", True):
            layer.on_plan(solved)

    def _begin_close() -> None:
        layer.close()
        begin_close()

    session._draw, session.begin_close = _draw, _begin_close
    return layer
