"""One browser's notifications: shown once, kept in the panel's message log, counted.

A repeat of the same message within ``REPEAT_SECONDS`` is dropped; a body
beyond ``MAX_NOTE_CHARS`` is cut.  Errors (red) stay on screen until the user
dismisses them (``app.web.messages``).
"""

from __future__ import annotations

import logging
import time
from typing import Literal

import viser

from app.web.messages import MessageLog
from app.web.metrics import keep

log = logging.getLogger(__name__)

NoteColor = Literal["red", "yellow", "blue", "green"]
#: Longest notification text (the solver's messages are shorter; a guard against huge reprs).
MAX_NOTE_CHARS = 600
#: The same message again within this many seconds is not shown again.
REPEAT_SECONDS = 4.0


class Notifier:
    """The notifications of one browser: ``notify`` shows one; ``sent`` lists every one shown."""

    def __init__(self, client: viser.ClientHandle, log_handle: viser.GuiHtmlHandle) -> None:
        self.client = client
        self.log_handle = log_handle
        self.messages = MessageLog()
        #: (title, body) of every notification, oldest first (at most ``metrics.MAX_SAMPLES``)
        self.sent: list[tuple[str, str]] = []
        self._last: tuple[str, str, float] = ("", "", 0.0)
        self.closed = False

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        """Show a notification and log it (unless it repeats the last one within ``REPEAT_SECONDS``)."""
        if len(body) > MAX_NOTE_CHARS:
            body = body[: MAX_NOTE_CHARS - 3] + "..."
        now = time.monotonic()
        if (title, body) == self._last[:2] and now - self._last[2] < REPEAT_SECONDS:
            return
        self._last = (title, body, now)
        keep(self.sent, (title, body))
        if self.closed:
            return
        try:
            self.messages.add(title, body, color)
            self.log_handle.content = self.messages.html()
            self.messages.show(self.client, title, body, color)
        except Exception:
            log.exception("notification failed")

    def forget_last(self) -> None:
        """Show the next notification even if it repeats the last one."""
        self._last = ("", "", 0.0)

    def withdraw(self, *titles: str) -> int:
        """Remove the notifications of these titles from the screen (they stay in the log); how many."""
        return self.messages.withdraw(*titles)


__all__ = ["MAX_NOTE_CHARS", "REPEAT_SECONDS", "NoteColor", "Notifier"]
