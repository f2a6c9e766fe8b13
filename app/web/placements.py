"""The Map folder's placements: "Place" runs ``solver.place`` and lists the top placements to preview and apply.

The search runs on a thread of its own with the folder's progress bar; a
preview draws ghost fingertips (``/object/map/preview/I``), "Apply" moves the
fingers there.  Everything drawn comes from the frozen ``solver.Placement``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Protocol

import numpy as np

import solver
from app.state.solving import Solved
from app.web import view as V
from app.web.in_flight import put
from app.web.map_layer import DEFAULT_BUDGET, MapHost, guarded
from app.web.request import Request
from solver.studies.placement import Placed

log = logging.getLogger(__name__)

#: Colour and opacity of a previewed fingertip (not a mode's colour: a ghost is no finger's mode).
GHOST_COLOR = V.PREVIEW_COLOR
GHOST_OPACITY = 0.6


class ProgressBar(Protocol):
    """The Map folder's progress bar (a viser progress bar handle; its value is set with ``put``)."""

    @property
    def value(self) -> float:
        """Percent done."""
        ...

    visible: bool


class Placements:
    """The placement part of one browser's Map folder: its handles (created inside the folder) and runs."""

    def __init__(self, host: MapHost, progress: ProgressBar) -> None:
        self.host = host
        self.client = host.client
        self.progress = progress
        gui = self.client.gui
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-place")
        self.placement: solver.Placement | None = None
        self.ghosts: list[Any] = []
        #: the faces the fingers may go on ("Faces allowed", ``app.web.face_choice``; None: every face)
        self.faces: Callable[[], tuple[int, ...] | None] = lambda: None
        self.budget = gui.add_number("Place: budget", initial_value=DEFAULT_BUDGET, min=10, max=20000, step=10)
        self.place = gui.add_button("Place")
        self.choices = gui.add_dropdown("Top placements", options=["(none yet)"])
        self.preview = gui.add_button("Preview")
        self.apply = gui.add_button("Apply")
        self.place.on_click(guarded(host, "Map", self._start))
        self.preview.on_click(guarded(host, "Map", self._preview))
        self.apply.on_click(guarded(host, "Map", self._apply))

    def close(self) -> None:
        """Stop (a running search finishes on its thread)."""
        self._pool.shutdown(wait=False, cancel_futures=True)

    def _start(self) -> None:
        good = self.host.state.good
        if good is None:
            return
        self.place.disabled = True
        self._pool.submit(self._run, good, int(self.budget.value), self.faces())

    def _run(self, solved: Solved, budget: int, faces: tuple[int, ...] | None = None) -> None:
        def progress(done: int, total: int) -> None:
            put(self.progress, 100.0 * done / max(total, 1))

        try:
            self.progress.visible = True
            put(self.progress, 0.0)
            res = solver.place(solved.scenario, budget=budget, allow_faces=faces, progress=progress)
        except solver.GrasplessError as exc:  # no room on the faces allowed: said in words
            self.host.notify("Placement", str(exc), "red")
            return
        except Exception as exc:
            log.exception("placement failed")
            self.host.notify("Placement", f"{type(exc).__name__}: {exc}", "red")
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
                put(self.choices, labels[0])
        self.host.notify(
            "Placement",
            f"{len(labels)} placements from {res.solves} solves; preview or apply them from the Map folder.",
            "green",
        )

    def chosen(self) -> Placed | None:
        """Return the placement the menu names (None before a search)."""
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
        good = self.host.state.good
        r = 0.05 * good.scenario.body.extent if good is not None else 0.05
        with self.client.atomic():
            self._clear_ghosts()
            for j, (pt, n) in enumerate(zip(p.points, p.normals, strict=True)):
                self.ghosts.append(
                    self.client.scene.add_icosphere(
                        f"/object/map/preview/{j}",
                        radius=r,
                        color=GHOST_COLOR,
                        opacity=GHOST_OPACITY,
                        position=np.array(pt) - r * np.array(n),
                    )
                )
        self.host.notify(
            "Preview",
            f"z = {p.result.stability:.4g} with modes "
            f"{', '.join(p.result.modes or ())} (cyan: where the fingers would go)",
            "blue",
        )

    def _clear_ghosts(self) -> None:
        for g in self.ghosts:
            g.remove()
        self.ghosts = []

    def _apply(self) -> None:
        p, res = self.chosen(), self.placement
        if p is None or res is None:
            return
        for i, pt, n in zip(res.fingers, p.points, p.normals, strict=True):
            self.host.state.move_finger(i, np.array(pt), np.array(n))
        with self.client.atomic():
            self._clear_ghosts()
        self.host.request(Request("edit"))


__all__ = ["Placements"]
