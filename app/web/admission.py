"""How many browsers the planner serves at once, and the memory a browser that leaves gives back.

Each browser costs its own scenario, plan, scene and panel (a few MiB), so
the planner serves at most ``Admission.max_sessions`` at a time
(``graspless serve --max-sessions``).  A browser beyond the cap gets no
session: it is told why in a notification, and its connection is closed with
websocket code 1013 ("try again later") and the same reason; the browsers
already connected are untouched.  When a browser leaves, ``release_memory``
collects its session's cycles and hands freed heap pages back to the system
(glibc's ``malloc_trim``), so the server's memory falls back instead of
staying at its highest.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import threading
from dataclasses import dataclass

#: Browsers served at once unless ``--max-sessions`` says otherwise.
MAX_SESSIONS = 32
#: The most ``--max-sessions`` may ask for.
MAX_SESSIONS_LIMIT = 1000
#: Websocket close code for a browser beyond the cap: "try again later" (RFC 6455 registry).
CLOSE_FULL = 1013
FULL_TITLE = "The planner is full"


@dataclass(frozen=True)
class Admission:
    """Who else may connect and how many: names a browser may use without a token, the cap on browsers.

    ``allowed_hosts``: host names a browser may reach the planner by without a
    token beyond loopback (``--no-auth``), besides IP addresses, loopback names
    and this machine's name.  ``token``: a fixed token instead of a fresh one
    (tests).  ``max_sessions``: browsers served at once, 1 to ``MAX_SESSIONS_LIMIT``.
    """

    allowed_hosts: tuple[str, ...] = ()
    token: str | None = None
    max_sessions: int = MAX_SESSIONS

    def __post_init__(self) -> None:
        """Refuse a cap outside 1 .. ``MAX_SESSIONS_LIMIT``."""
        n = self.max_sessions
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SESSIONS_LIMIT:
            raise ValueError(f"max_sessions: must be a whole number from 1 to {MAX_SESSIONS_LIMIT}, got {n!r}")


def full_message(cap: int) -> str:
    """Return what a browser beyond the cap is told."""
    return (
        f"It already serves {cap} browsers, its limit (graspless serve --max-sessions). "
        "Close another planner tab, or try again later."
    )


_libc_lock = threading.Lock()
_malloc_trim: list[object] = []


def _trim() -> None:
    """Hand freed heap pages back to the system, where the C library can (glibc); elsewhere nothing."""
    with _libc_lock:
        if not _malloc_trim:
            name = ctypes.util.find_library("c")
            libc = ctypes.CDLL(name) if name else None
            _malloc_trim.append(getattr(libc, "malloc_trim", None))
        trim = _malloc_trim[0]
    if callable(trim):
        trim(0)


def release_memory() -> None:
    """Collect the cycles a closed session left and return the freed memory to the system."""
    gc.collect()
    _trim()


__all__ = [
    "CLOSE_FULL",
    "FULL_TITLE",
    "MAX_SESSIONS",
    "MAX_SESSIONS_LIMIT",
    "Admission",
    "full_message",
    "release_memory",
]
