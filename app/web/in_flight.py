"""The panel's inputs a browser is changing: the program keeps off them until the user is done.

Two guards, per input (by handle):

- *held*: the browser has just sent a new value whose callback has not run
  yet; a re-solve finishing meanwhile would otherwise write the old value back
  into the input before the callback reads the new one;
- *typed*: the user typed into it less than ``TYPING_GRACE`` s ago; a refused
  intermediate value must not be replaced under the cursor ("1" -> "6" + "2").

``InputsInFlight.put`` writes a value from the program unless a guard is on.
"""

from __future__ import annotations

import threading
import time
from typing import Any

#: Seconds after its last keystroke during which the program does not write into a field.
TYPING_GRACE = 2.0


def put(handle: Any, value: Any) -> None:
    """Set a GUI input's value from the program (its callbacks see ``event.client is None``)."""
    handle.value = value


class InputsInFlight:
    """The held and typed-in inputs of one browser's panel (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        #: inputs the browser has just changed, whose callbacks have not run yet (id -> count)
        self.held: dict[int, int] = {}
        #: id -> time.monotonic() of the input's last keystroke
        self.typed_at: dict[int, float] = {}

    def hold(self, handle: Any) -> None:
        """Keep off ``handle`` until ``release``: the browser sent a new value of it."""
        with self._lock:
            self.held[id(handle)] = self.held.get(id(handle), 0) + 1

    def release(self, handle: Any) -> None:
        """Let go of ``handle``: the callback of its new value has read it."""
        with self._lock:
            n = self.held.get(id(handle), 0) - 1
            if n > 0:
                self.held[id(handle)] = n
            else:
                self.held.pop(id(handle), None)

    def release_id(self, key: int) -> None:
        """Let go of the input ``key`` (its ``id``) altogether: its pending value was dropped."""
        with self._lock:
            self.held.pop(key, None)

    def is_held(self, handle: Any) -> bool:
        """Whether a new value of ``handle`` still waits for its callback."""
        with self._lock:
            return id(handle) in self.held

    def typing(self, handle: Any) -> None:
        """Note a keystroke in ``handle`` (the browser changed it just now)."""
        with self._lock:
            self.typed_at[id(handle)] = time.monotonic()

    def forget_typing(self) -> None:
        """Take every field over for the program (undo, redo, a load; an Enter in the test harness)."""
        with self._lock:
            self.typed_at.clear()

    def put(self, handle: Any, value: Any) -> None:
        """Set ``handle`` from the program unless the browser is changing it.

        Left alone: an input whose new value still waits for its callback, or
        one the user typed into less than ``TYPING_GRACE`` s ago.
        """
        with self._lock:
            t = self.typed_at.get(id(handle))
            busy = id(handle) in self.held or (t is not None and time.monotonic() - t < TYPING_GRACE)
        if not busy:
            put(handle, value)


__all__ = ["TYPING_GRACE", "InputsInFlight", "put"]
