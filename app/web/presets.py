"""The panel's preset menu and its undo / redo: switching scenarios without losing edits.

A preset switch that would discard edits asks first (they stay undoable);
undo and redo restore an entry of the browser's ``History`` (``app.state.history``).
"""

from __future__ import annotations

from typing import Protocol

from app.state.history import History, restore
from app.state.planner_state import PlannerState
from app.state.uploads import preset_paths
from app.web.dialogs import Dialogs
from app.web.in_flight import InputsInFlight, put
from app.web.notifier import NoteColor
from app.web.panel import Panel
from app.web.request import Request
from app.web.ui_state import UiState
from app.web.wiring import Wiring
from solver import ScenarioError


class PresetsHost(Protocol):
    """What the preset menu and undo / redo use of their browser's session."""

    @property
    def state(self) -> PlannerState:
        """The browser's scenario being edited."""
        ...

    @property
    def history(self) -> History:
        """The scenarios the browser has had on screen."""
        ...

    @property
    def ui(self) -> UiState:
        """The browser's selected finger and motion menu."""
        ...

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        """Show a notification."""
        ...


def label_of(name: str) -> str:
    """Return the preset menu's entry for a scenario name (``uploaded: NAME`` unless it is a preset)."""
    return name if name in preset_paths() else f"uploaded: {name}"


class Presets:
    """Preset switches (asking before edits are discarded) and undo / redo of one browser's edits."""

    def __init__(
        self, host: PresetsHost, panel: Panel, dialogs: Dialogs, wiring: Wiring, in_flight: InputsInFlight
    ) -> None:
        self.host = host
        self.panel = panel
        self.dialogs = dialogs
        self.wiring = wiring
        self.in_flight = in_flight

    def choose(self) -> Request | None:
        """Load the preset chosen in the menu, asking first when edits would be lost."""
        stem = self.panel.preset.value
        if stem not in preset_paths():
            if stem in self.panel.preset.options:
                return None  # the "uploaded: ..." entry
            raise ScenarioError("preset", f"no preset named {str(stem)[:60]!r}")
        if self.host.history.dirty:  # ask first: the switch would discard edits (they stay undoable)
            good = self.host.state.good
            put(self.panel.preset, label_of(good.name) if good is not None else stem)
            self.dialogs.confirm(
                "Discard your edits?",
                f"Loading **{stem}** replaces the scenario you have edited (Undo brings it back).",
                f"Load {stem}",
                lambda: self.wiring.safe(lambda: self.load(stem)),
            )
            return None
        return self.load(stem)

    def load(self, stem: str) -> Request:
        """Open preset ``stem`` (the selection and the typing guards start afresh)."""
        self.host.ui.selected = 0
        self.host.ui.custom_motion = False
        self.in_flight.forget_typing()
        self.host.state.load_preset(stem)
        return Request("load", camera=True, preset_label=stem)

    def undo(self, *, redo: bool = False) -> Request | None:
        """Go back (or, ``redo``, forward again) one entry of the history.

        Values typed but not applied yet are taken back first, and that is all
        an undo does then (Ctrl+Z in a field undoes the typing, never applies
        part of it).
        """
        if not redo and self.wiring.drop_typing():
            return None
        history = self.host.history
        entry = history.redo() if redo else history.undo()
        if entry is None:
            self.host.notify("Nothing to redo" if redo else "Nothing to undo", "no further edits recorded", "blue")
            return None
        restore(self.host.state, entry)
        self.in_flight.forget_typing()
        n = len(entry.data.get("fingers", []))
        self.host.ui.selected = min(self.host.ui.selected, max(n - 1, 0))
        return Request("undo", preset_label=label_of(entry.name), camera=entry.load)


__all__ = ["Presets", "PresetsHost", "label_of"]
