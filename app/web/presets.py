"""The panel's preset menu and its undo / redo: switching scenarios without losing edits.

A preset switch that would discard edits asks first (they stay undoable);
undo and redo restore an entry of the session's ``History`` (``app.web.history``).
Mixed into ``app.web.actions.Actions``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from app.state.planner_state import PlannerState, preset_paths
from app.web.history import restore
from app.web.panel import Panel, put
from app.web.request import Request
from solver import ScenarioError

if TYPE_CHECKING:
    from app.web.session import ClientSession


class PresetsAndHistory:
    """Preset switches (asking before edits are discarded) and undo / redo of a session's edits."""

    session: ClientSession

    @property
    def state(self) -> PlannerState:
        return self.session.state

    @property
    def panel(self) -> Panel:
        return self.session.panel

    def _safe(self, action: Any, handle: Any = None) -> None:  # provided by Actions
        raise NotImplementedError

    def _choose_preset(self) -> Request | None:
        stem = self.panel.preset.value
        if stem not in preset_paths():
            if stem in self.panel.preset.options:
                return None  # the "uploaded: ..." entry
            raise ScenarioError("preset", f"no preset named {str(stem)[:60]!r}")
        if self.session.history.dirty:  # ask first: the switch would discard edits (they stay undoable)
            good = self.state.good
            label = self._label_of(good.name) if good is not None else stem
            put(self.panel.preset, label)
            self.panel.confirm(
                "Discard your edits?",
                f"Loading **{stem}** replaces the scenario you have edited (Undo brings it back).",
                f"Load {stem}",
                lambda: self._safe(lambda: self._load_preset(stem)),
            )
            return None
        return self._load_preset(stem)

    def _load_preset(self, stem: str) -> Request:
        self.session.selected = 0
        self.panel.custom_motion = False
        self.panel.forget_typing()
        self.state.load_preset(stem)
        return Request("load", camera=True, preset_label=stem)

    def _label_of(self, name: str) -> str:
        return name if name in preset_paths() else f"uploaded: {name}"

    def _undo(self, redo: bool = False) -> Request | None:
        history = self.session.history
        entry = history.redo() if redo else history.undo()
        if entry is None:
            self.session.notify("Nothing to redo" if redo else "Nothing to undo", "no further edits recorded", "blue")
            return None
        restore(self.state, entry)
        self.panel.forget_typing()
        n = len(entry.data.get("fingers", []))
        self.session.selected = min(self.session.selected, max(n - 1, 0))
        return Request("undo", preset_label=self._label_of(entry.name), camera=entry.load)
