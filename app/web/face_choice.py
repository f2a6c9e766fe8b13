"""The Map folder's faces: which faces the map and the placements may use, and the faces named in the scene.

"Faces allowed" takes ``all`` or face indices (``0, 3, 5``), as the CLI's
``--allow-faces``; what is typed is applied once the typing stops (the
session's debouncer) or refused in words naming the field ("Faces allowed:
face 9 does not exist: the object has faces 0 to 5"), the field then showing
the faces in use again.  Faces lying against the environment are never
offered whatever is typed (``solver.mechanics.reach``).

"Name faces" draws ``face K`` at each face's centre, slightly outside it
(``/object/faces/K/label``), "on the floor" (or "against the environment")
added where no fingertip can go; off by default, so that the labels do not
clutter the scene.  The labels are drawn again when the object, its pose or
its environment changes.  The handles live here; the map and the placements
read ``allowed`` (a frozen tuple, or None for every face).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from app.state.solving import Solved
from app.web.debounce import Debouncer
from app.web.in_flight import put
from app.web.map_layer import MapHost, guarded
from solver import ScenarioError
from solver.mechanics.faces import faces_of
from solver.mechanics.geometry import Body
from solver.mechanics.reach import reach_of

FloatArray = NDArray[np.float64]
#: The field's label (its errors name it).
LABEL = "Faces allowed"
#: What the field shows for every face.
ALL = "all"
#: The longest text the field takes (a long list of faces is typed in far fewer characters).
MAX_TEXT = 2000


class FaceHost(MapHost, Protocol):
    """What the faces' handles use of their browser's session: the Map folder's, and its debouncer."""

    inputs: Debouncer


def parse_faces(text: str, count: int) -> tuple[int, ...] | None:
    """Return the faces typed (ascending, each once), None for every face (``all`` or nothing typed).

    ``count``: the object's faces (indices 0 .. count - 1).  Raises ``ScenarioError`` naming ``LABEL``.
    """
    words = str(text).strip()
    if len(words) > MAX_TEXT:
        raise ScenarioError(LABEL, f"at most {MAX_TEXT} characters (typed {len(words)})")
    if words.lower() in ("", ALL):
        return None
    tokens = [t for t in re.split(r"[\s,;]+", words) if t]
    bad = [t for t in tokens if not (t.isascii() and t.isdecimal() and len(t) <= 6)]
    if bad:
        raise ScenarioError(
            LABEL, f"{ALL!r} or face numbers separated by commas, such as 0, 3, 5 (typed {bad[0][:20]!r})"
        )
    faces = sorted({int(t) for t in tokens})
    missing = [f for f in faces if f >= count]
    if missing:
        raise ScenarioError(LABEL, f"face {missing[0]} does not exist: the object has faces 0 to {count - 1}")
    return tuple(faces)


def face_centres(body: Body) -> tuple[FloatArray, FloatArray]:
    """Return each face's centre (F, 3) [m] (its area-weighted centroid) and outward unit normal (F, 3)."""
    centres, normals = [], []
    for face in faces_of(body):
        tri = face.triangles
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        mid = tri.mean(axis=1)
        centres.append((mid * area[:, None]).sum(axis=0) / max(float(area.sum()), 1e-300))
        normals.append(face.normal)
    return np.array(centres).reshape(-1, 3), np.array(normals).reshape(-1, 3)


def face_labels(solved: Solved) -> list[str]:
    """Return each face's label: ``face K``, and where no fingertip goes, why ("on the floor")."""
    reach = reach_of(solved.scenario)
    return [
        f"face {f.index}" + (f" ({reach.against})" if f.index in reach.blocked else "")
        for f in faces_of(solved.scenario.body)
    ]


class FaceChoice:
    """The faces' handles of one browser's Map folder (created inside it) and the face labels."""

    def __init__(self, host: FaceHost, on_change: Callable[[], None]) -> None:
        self.host = host
        self.client = host.client
        self._on_change = on_change
        #: the faces the map and the placements may use (None: every face)
        self.allowed: tuple[int, ...] | None = None
        self.labels: list[Any] = []
        self._drawn: tuple[Any, ...] | None = None  # what the labels were drawn for
        gui = self.client.gui
        self.text = gui.add_text(
            LABEL,
            initial_value=ALL,
            hint="the faces the map and Place may use: 'all' or numbers such as 0, 3, 5 (see Name faces); "
            "faces lying on the floor are never offered",
        )
        self.names = gui.add_checkbox("Name faces", initial_value=False, hint="write each face's number on it")
        self.text.on_update(guarded(host, "Map", self._typed))
        self.names.on_update(guarded(host, "Map", self._toggle))

    def shown_text(self) -> str:
        """Return what the field shows for the faces in use."""
        return ALL if self.allowed is None else ", ".join(str(f) for f in self.allowed)

    def _typed(self) -> None:
        typed = str(self.text.value)
        self.host.inputs.touch(("map", "faces"), lambda: self._apply(typed))

    def _apply(self, typed: str) -> None:
        good = self.host.state.good
        count = len(faces_of(good.scenario.body)) if good is not None else 0
        try:
            faces = parse_faces(typed, count)
        except ScenarioError as exc:
            self.host.notify(LABEL, str(exc), "red")
            put(self.text, self.shown_text())
            return
        if faces != self.allowed:
            self.allowed = faces
            self._on_change()

    # ---- the labels

    def _toggle(self) -> None:
        good = self.host.state.good
        if self.names.value and good is not None:
            self.on_plan(good)
        else:
            with self.client.atomic():
                self._clear()

    def on_plan(self, solved: Solved) -> None:
        """After each drawn plan: the face labels drawn again if the object, its pose or environment changed."""
        if not self.names.value:
            return
        sc = solved.scenario
        key = (sc.body, sc.rotation.tobytes(), tuple(c.point.tobytes() for c in sc.env))
        if key == self._drawn:
            return
        centres, normals = face_centres(sc.body)
        pos = centres + 0.03 * sc.body.extent * normals
        texts = face_labels(solved)
        with self.client.atomic():
            self._clear()
            for k, (p, text) in enumerate(zip(pos, texts, strict=True)):
                self.labels.append(
                    self.client.scene.add_label(
                        f"/object/faces/{k}/label", text, position=p, anchor="center-center", font_screen_scale=0.8
                    )
                )
        self._drawn = key

    def _clear(self) -> None:
        for h in self.labels:
            h.remove()
        self.labels = []
        self._drawn = None


__all__ = ["ALL", "LABEL", "FaceChoice", "face_centres", "face_labels", "parse_faces"]
