"""The message log of one browser, and the notifications that stay until they no longer apply.

Every notification the planner shows is also kept here (newest first, at
most ``MAX_LOG`` of them) and drawn as the panel's "Messages" folder, so an
error that was dismissed, or scrolled away, can still be read.  Errors (red)
stay on screen until the user dismisses them; other notes close after
``NOTE_SECONDS``.  A note about the plan ("No stable mode", "Time limit") is
*standing*: it is withdrawn as soon as a plan without that problem is drawn.
"""

from __future__ import annotations

import html
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

#: Messages kept in the log.
MAX_LOG = 100
#: Seconds a note that is not an error stays on screen.
NOTE_SECONDS = 8.0
#: Notes about the plan on screen, withdrawn when a plan without the problem is drawn.
STANDING = ("No stable mode", "Time limit")
#: Notifications kept on screen at once (the oldest is removed beyond this; all stay in the log).
MAX_ON_SCREEN = 5

_COLORS = {"red": "#c8102e", "yellow": "#b07800", "blue": "#1f77b4", "green": "#2ca02c"}


@dataclass(frozen=True)
class Message:
    """One logged message: wall-clock time (HH:MM:SS), title, body, colour name."""

    clock: str
    title: str
    body: str
    color: str


class MessageLog:
    """The log and the notification handles still on screen (thread-safe)."""

    def __init__(self) -> None:
        self.entries: deque[Message] = deque(maxlen=MAX_LOG)
        self._shown: list[tuple[str, str, Any]] = []  # (title, body, NotificationHandle) on screen, oldest first
        self._lock = threading.Lock()

    def add(self, title: str, body: str, color: str) -> Message:
        """Log a message (it stays in the log, newest first)."""
        m = Message(time.strftime("%H:%M:%S"), title, body, color)
        with self._lock:
            self.entries.appendleft(m)
        return m

    def show(self, client: Any, title: str, body: str, color: str) -> Any:
        """Show a notification.

        The same message still on screen, or a standing note of the same title,
        is replaced; beyond ``MAX_ON_SCREEN`` the oldest goes (every message stays in the log).
        """
        with self._lock:
            old = [e for e in self._shown if e[0] == title and (title in STANDING or e[1] == body)]
            self._shown = [e for e in self._shown if e not in old]
        self._remove([h for _, _, h in old])
        handle = client.add_notification(
            title,
            body,
            auto_close_seconds=None if color == "red" else NOTE_SECONDS,
            color=color,
            with_close_button=True,
        )
        with self._lock:
            self._shown.append((title, body, handle))
            extra, self._shown = self._shown[:-MAX_ON_SCREEN], self._shown[-MAX_ON_SCREEN:]
        self._remove([h for _, _, h in extra])
        return handle

    def withdraw(self, *titles: str) -> int:
        """Remove the notifications of these titles from the screen; how many were removed."""
        with self._lock:
            gone = [e for e in self._shown if e[0] in titles]
            self._shown = [e for e in self._shown if e[0] not in titles]
        self._remove([h for _, _, h in gone])
        return len(gone)

    @staticmethod
    def _remove(handles: list[Any]) -> None:
        for h in handles:
            try:
                h.remove()
            except Exception:
                pass

    def on_screen(self) -> list[str]:
        """Titles of the notifications on screen, oldest first."""
        with self._lock:
            return [t for t, _, _ in self._shown]

    def html(self) -> str:
        """Return the log as the panel's Messages folder shows it (``log_html``)."""
        with self._lock:
            entries = list(self.entries)
        return log_html(entries)


def log_html(entries: list[Message]) -> str:
    """Return the HTML of logged messages, newest first ("no messages" for none)."""
    if not entries:
        return '<div style="font-size:0.8em;color:#667" data-testid="messages">no messages</div>'
    rows = "".join(
        f'<div style="margin:2px 0;border-left:3px solid {_COLORS.get(m.color, "#667")};padding-left:4px">'
        f'<span style="color:#889">{m.clock}</span> <b>{html.escape(m.title)}</b><br>'
        f"{html.escape(m.body)}</div>"
        for m in entries
    )
    return (
        f'<div style="font-size:0.78em;line-height:1.3;max-height:220px;overflow-y:auto" '
        f'data-testid="messages">{rows}</div>'
    )


__all__ = ["MAX_LOG", "MAX_ON_SCREEN", "NOTE_SECONDS", "STANDING", "Message", "MessageLog", "log_html"]
