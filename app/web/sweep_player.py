"""The Sweep tab's playback: Play / Pause through the samples, and a recording of them for viser's static viewer.

``SweepPlayer`` steps a ``show(k)`` through the samples, one every
``PLAY_PERIOD`` seconds, on a thread of its own: ``play`` starts it from the
sample shown (from the first at the end), ``stop`` pauses it and waits for
the thread (it also ends at the last sample, or when the browser leaves).
Waits are on an event, so a pause takes effect at once.

``record`` draws the samples in order into the browser's scene while viser
records it (``app.web.viser_adapter.client_scene_serializer``), one
``PLAY_PERIOD`` apart: the bytes are a ``.viser`` file that viser's static
viewer plays back (``viser-client --playback-path``, see docs/guide/sweeps.md).
``recording_messages`` / ``recording_frames`` read such a file back (its messages' times), for tests.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

from app.web.viser_adapter import client_scene_serializer

log = logging.getLogger(__name__)

#: Time between two samples when playing, and in a recording [s].
PLAY_PERIOD = 0.25


class SweepPlayer:
    """Plays ``show(k)`` for k in ``0 .. count() - 1`` (see the module's docstring); ``at()``: the sample shown."""

    def __init__(
        self,
        show: Callable[[int], bool],
        at: Callable[[], int],
        count: Callable[[], int],
        closed: Callable[[], bool],
        on_end: Callable[[], None],
    ) -> None:
        self._show, self._at, self._count, self._closed, self._on_end = show, at, count, closed, on_end
        self._pause = threading.Event()
        self._pause.set()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    @property
    def playing(self) -> bool:
        """Whether Play is on."""
        return not self._pause.is_set()

    @property
    def paused(self) -> threading.Event:
        """Set while not playing (the samples' drawing checks it under its own lock)."""
        return self._pause

    def play(self) -> None:
        """Play from the sample shown (from the first when at the last)."""
        with self._lock:
            if self.playing or self._count() < 2:
                return
            self.stop()
            start = 0 if self._at() >= self._count() - 1 else self._at()
            self._pause.clear()
            self._thread = threading.Thread(target=self._run, args=(start,), name="graspless-sweep-play", daemon=True)
            self._thread.start()

    def _run(self, k: int) -> None:
        try:
            if k == 0 and not self._show(0):
                return
            while not self._pause.wait(PLAY_PERIOD) and not self._closed():
                if k >= self._count() - 1 or not self._show(k + 1):
                    break
                k += 1
        except Exception:
            log.exception("playing the sweep failed")
        finally:
            self._pause.set()
            try:
                self._on_end()
            except Exception:
                log.exception("ending the sweep's playback failed")

    def stop(self) -> None:
        """Pause, and wait for the player's thread to end (not from the thread itself)."""
        self._pause.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join()


def record(client: Any, show: Callable[[int], bool], count: int, renew: Callable[[], None]) -> bytes:
    """Draw samples ``0 .. count - 1`` into ``client``'s scene, recorded ``PLAY_PERIOD`` apart; the ``.viser`` bytes.

    ``renew()`` makes the next draw create every node anew (viser keeps no copy of
    a browser's own scene: the recording must see each node created).  Raises
    ``ValueError`` when this viser cannot record a browser's scene.
    """
    serializer = client_scene_serializer(client)
    if serializer is None:
        raise ValueError("Export recording: this version of viser cannot record a browser's scene")
    try:
        renew()
        for k in range(count):
            show(k)
            client.flush()
            serializer.insert_sleep(PLAY_PERIOD)
    finally:
        data = serializer.serialize()  # also ends the recording
    assert isinstance(data, bytes)
    return data


def recording_messages(data: bytes) -> tuple[float, list[tuple[float, str]]]:
    """Read a ``.viser`` file (viser 1.1's layout): its duration [s] and its messages' (time, type), in order."""
    import msgspec
    import zstandard

    inner_size = int.from_bytes(data[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=inner_size)
    n = int.from_bytes(inner[:8], "little")
    payload = msgspec.msgpack.decode(inner[8 : 8 + n])
    return float(payload["durationSeconds"]), [(float(t), str(m.get("type", ""))) for t, m in payload["messages"]]


def recording_frames(data: bytes) -> tuple[float, list[float]]:
    """Read a ``.viser`` file: its duration [s] and the distinct times of its messages, in order."""
    duration, messages = recording_messages(data)
    return duration, sorted({t for t, _ in messages})


__all__ = ["PLAY_PERIOD", "SweepPlayer", "record", "recording_frames", "recording_messages"]
