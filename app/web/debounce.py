"""Typed values applied once the typing stops: a per-browser debouncer for the panel's number inputs.

viser sends a number input's value on every keystroke (typing ``12`` sends
``1`` and then ``12``).  Applying each of them solves the intermediate values
(``1`` is refused as a cone-edge count, ``0`` of ``0.35`` has no stable mode)
and the re-synced panel then overwrites the field being typed in.  The server
sees no Enter and no blur, so a value is applied ``delay`` seconds after the
last change of its input (a debounce, per input); ``flush`` applies every
pending value at once (what an Enter would do; the test harness uses it).

The timers run on the server's event loop (cheap ``call_later`` handles, no
thread per keystroke); the actions run on one thread of this browser's own,
in the order their inputs settled.  ``held()`` keeps every timer from firing
while it lasts, so a test can make keystrokes count as one burst whatever
the machine's speed.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
import time
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import ThreadPoolExecutor

#: Seconds without a further change before a typed value is applied.
INPUT_DELAY = 0.6


class Debouncer:
    """Run the newest action of each key ``delay`` s after the key's last ``touch``."""

    def __init__(self, loop: asyncio.AbstractEventLoop, delay: float = INPUT_DELAY) -> None:
        self.loop = loop
        self.delay = float(delay)
        self._pending: dict[Hashable, Callable[[], None]] = {}
        self._generation: dict[Hashable, int] = {}
        self._timers: dict[Hashable, asyncio.TimerHandle] = {}
        self._running = 0
        self._holds = 0
        self._cond = threading.Condition()
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-input")
        self._closed = False
        #: actions superseded by a newer value of the same input before they ran
        self.superseded = 0

    def touch(self, key: Hashable, action: Callable[[], None]) -> bool:
        """Replace ``key``'s pending action and restart its timer.  True if none was pending (thread-safe)."""
        with self._cond:
            if self._closed:
                return False
            new = key not in self._pending
            if not new:
                self.superseded += 1
            self._pending[key] = action
            gen = self._generation.get(key, 0) + 1
            self._generation[key] = gen
        self.loop.call_soon_threadsafe(self._arm, key, gen)
        return new

    def _arm(self, key: Hashable, gen: int) -> None:
        old = self._timers.pop(key, None)
        if old is not None:
            old.cancel()
        with self._cond:
            if self._generation.get(key) != gen or key not in self._pending:
                return
        self._timers[key] = self.loop.call_later(self.delay, self._fire, key, gen)

    def _fire(self, key: Hashable, gen: int) -> None:
        self._timers.pop(key, None)
        with self._cond:
            if self._generation.get(key) != gen or key not in self._pending or self._closed or self._holds:
                return  # superseded, closed, or held (``held`` arms the timer again)
            action = self._pending.pop(key)
            self._running += 1
        self._executor.submit(self._run, action)

    def _run(self, action: Callable[[], None]) -> None:
        try:
            action()
        finally:
            with self._cond:
                self._running -= 1
                self._cond.notify_all()

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        """Apply nothing while inside.

        Values go on arriving and superseding each other, and each one pending at the end waits its full
        ``delay`` from then (a seam for tests: keystrokes that must count as one burst, however slowly the
        machine delivers them).
        """
        with self._cond:
            self._holds += 1
        try:
            yield
        finally:
            with self._cond:
                self._holds -= 1
                again = [] if self._holds else [(k, self._generation[k]) for k in self._pending]
            for key, gen in again:
                self.loop.call_soon_threadsafe(self._arm, key, gen)

    def flush(self) -> None:
        """Apply every pending value now, in the calling thread (as an Enter in each field would)."""
        with self._cond:
            actions = list(self._pending.values())
            self._pending.clear()
            for k in self._generation:
                self._generation[k] += 1
            self._running += len(actions)
        for a in actions:
            self._run(a)

    def drop(self) -> list[Hashable]:
        """Forget every value still waiting (never applied) and return their keys (an undo of the typing)."""
        with self._cond:
            keys = list(self._pending)
            self._pending.clear()
            for k in keys:
                self._generation[k] += 1
            self._cond.notify_all()
        return keys

    def waiting(self) -> int:
        """Return how many typed values wait for their input delay (an undo would take them back)."""
        with self._cond:
            return len(self._pending)

    def pending(self) -> int:
        """Return how many values wait or are being applied."""
        with self._cond:
            return len(self._pending) + self._running

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until no value is waiting or being applied."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._pending or self._running:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                # a timer fires on the event loop, not here: wake up now and then to look again
                self._cond.wait(min(left, 0.05))
            return True

    def close(self) -> None:
        """Drop pending values and stop (a running action finishes on its thread)."""
        with self._cond:
            self._closed = True
            self._pending.clear()
            self._cond.notify_all()
        try:
            self.loop.call_soon_threadsafe(self._cancel_all)
        except RuntimeError:  # the loop is closed already
            pass
        self._executor.shutdown(wait=False, cancel_futures=True)

    def _cancel_all(self) -> None:
        for t in self._timers.values():
            t.cancel()
        self._timers.clear()


__all__ = ["INPUT_DELAY", "Debouncer"]
