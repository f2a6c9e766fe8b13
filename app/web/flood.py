"""A browser that floods the planner with messages is throttled, then disconnected, before its messages cost work.

Every message a browser sends passes ``FloodGuard`` as it comes off the
websocket, before viser decodes and dispatches it (each dispatched message
costs two tasks on the event loop that serves every browser): at most
``MAX_MESSAGE_RATE`` per second after a burst of ``MESSAGE_BURST`` pass; the
rest are dropped there (throttled).  A browser that goes on sending over its
rate, more than ``MAX_DROPPED`` dropped messages beyond what
``DROPPED_REFILL`` per second forgives, is disconnected: websocket close code
1008 ("policy violation") with the reason in words, and one warning in the
log.  A real browser sends a few dozen messages per second (camera, drags,
typing); a drag's own limit (``app.web.drag.MAX_DRAG_RATE``) still applies
to what passes.  The clock is ``CLOCK`` (tests replace it).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

from websockets.asyncio.server import ServerConnection

log = logging.getLogger(__name__)

#: Messages per second and browser that pass.
MAX_MESSAGE_RATE = 300.0
#: Messages a browser may send at once before the rate applies.
MESSAGE_BURST = 600.0
#: Dropped messages a browser may accumulate before it is disconnected ...
MAX_DROPPED = 1000.0
#: ... forgiven at this many per second.
DROPPED_REFILL = 100.0
#: Websocket close code of a flooding browser: policy violation (RFC 6455).
CLOSE_FLOOD = 1008
FLOOD_REASON = f"too many messages: more than {MAX_MESSAGE_RATE:g} per second for too long"
#: The clock of every guard [s] (``time.monotonic``; tests replace it).
CLOCK: Callable[[], float] = time.monotonic


class FloodGuard:
    """Two token buckets: messages that pass, and dropped messages forgiven before a disconnect."""

    def __init__(self, clock: Callable[[], float] | None = None) -> None:
        self.clock = clock or (lambda: CLOCK())
        self._t = self.clock()
        self._tokens = MESSAGE_BURST
        self._allowance = MAX_DROPPED
        #: messages dropped so far
        self.dropped = 0

    def verdict(self) -> str:
        """Return ``pass``, ``drop`` (throttled) or ``close`` (over its rate for too long) for one message."""
        now = self.clock()
        dt = max(0.0, now - self._t)
        self._t = now
        self._tokens = min(MESSAGE_BURST, self._tokens + dt * MAX_MESSAGE_RATE)
        self._allowance = min(MAX_DROPPED, self._allowance + dt * DROPPED_REFILL)
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            return "pass"
        self.dropped += 1
        self._allowance -= 1.0
        return "drop" if self._allowance >= 0.0 else "close"


class ThrottledConnection(ServerConnection):
    """viser's websocket connection with a ``FloodGuard`` in front of every message it receives."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Build the connection and its guard."""
        super().__init__(*args, **kwargs)
        self.flood = FloodGuard()

    async def recv(self, decode: bool | None = None) -> Any:
        """Return the next message that passes the guard; close the connection of a flooding browser."""
        while True:
            data = await super().recv(decode)
            verdict = self.flood.verdict()
            if verdict == "pass":
                return data
            if verdict == "close":
                log.warning("disconnected a browser: %s (%d messages dropped)", FLOOD_REASON, self.flood.dropped)
                await self.close(CLOSE_FLOOD, FLOOD_REASON)
                # the next recv raises ConnectionClosed: viser ends this browser's session


__all__ = [
    "CLOCK",
    "CLOSE_FLOOD",
    "DROPPED_REFILL",
    "FLOOD_REASON",
    "MAX_DROPPED",
    "MAX_MESSAGE_RATE",
    "MESSAGE_BURST",
    "FloodGuard",
    "ThrottledConnection",
]
