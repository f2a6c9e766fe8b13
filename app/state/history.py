"""Undo / redo of one browser's edits: the scenarios it has had on screen, in order.

An ``Entry`` is what ``PlannerState`` needs to put a scenario back (its dict,
the folder its mesh is read from, its name, the fingertip normal hints and the
uploaded mesh in use).  The session records an entry after every accepted
solve of an edit, a finished drag or a load (not the solves in the middle of a
drag), so one undo takes back one edit, one whole drag or one load.  Recording
the scenario that is already current only refreshes it: the solve of an undo
does not add an entry.

``dirty`` tells whether there are edits since the last load (a preset switch
then asks first).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.state.planner_state import PlannerState
from app.state.solving import copy_data

#: Entries kept (the oldest are dropped beyond this).
MAX_HISTORY = 100


@dataclass(frozen=True, eq=False)
class Entry:
    """A scenario the browser had on screen, as ``PlannerState.put_back`` takes it back."""

    data: dict[str, Any]
    base_dir: Path | None
    name: str
    hints: dict[int, list[float]]
    uploaded_mesh: tuple[str, int] | None
    load: bool  # a preset or an upload: the start of a new scenario


def entry_of(state: PlannerState, *, load: bool = False) -> Entry:
    """Return the scenario ``state`` has on screen (its last good solve) as an entry."""
    with state.lock:
        good = state.good
        data = copy_data(good.data if good is not None else state.data)
        return Entry(data, state.base_dir, state.name, dict(state.hints), state.uploaded_mesh, load)


def restore(state: PlannerState, entry: Entry) -> int:
    """Make ``entry`` the scenario being edited (solve it next); the new version."""
    return state.put_back(entry.data, entry.base_dir, entry.name, entry.hints, entry.uploaded_mesh)


class History:
    """A list of entries and the position of the one on screen (thread-safe)."""

    def __init__(self) -> None:
        self.entries: list[Entry] = []
        self.index = -1
        self._lock = threading.Lock()

    def record(self, entry: Entry) -> bool:
        """Add ``entry`` after the current one (dropping the redo entries); False if it is the current one."""
        with self._lock:
            if self.index >= 0 and self._same(self.entries[self.index], entry):
                return False
            del self.entries[self.index + 1 :]
            self.entries.append(entry)
            if len(self.entries) > MAX_HISTORY:
                del self.entries[: len(self.entries) - MAX_HISTORY]
            self.index = len(self.entries) - 1
            return True

    @staticmethod
    def _same(a: Entry, b: Entry) -> bool:
        return a.name == b.name and a.base_dir == b.base_dir and a.data == b.data

    def undo(self) -> Entry | None:
        """Step back: the entry before the current one (None at the first)."""
        with self._lock:
            if self.index <= 0:
                return None
            self.index -= 1
            return self.entries[self.index]

    def redo(self) -> Entry | None:
        """Step forward again: the entry after the current one (None at the last)."""
        with self._lock:
            if self.index + 1 >= len(self.entries):
                return None
            self.index += 1
            return self.entries[self.index]

    @property
    def can_undo(self) -> bool:
        """Whether there is an entry before the current one."""
        return self.index > 0

    @property
    def can_redo(self) -> bool:
        """Whether there is an entry after the current one."""
        return self.index + 1 < len(self.entries)

    @property
    def dirty(self) -> bool:
        """Whether the scenario on screen has edits since it was loaded (a new load would discard them)."""
        with self._lock:
            return self.index >= 0 and not self.entries[self.index].load


__all__ = ["MAX_HISTORY", "Entry", "History", "entry_of", "restore"]
