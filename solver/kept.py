"""A bounded cache shared by threads: the last values computed, by what they were computed from.

    _BODIES: Kept[str, Body] = Kept(16)
    body = _BODIES.get(key)
    if body is None:
        body = _BODIES.put(key, build(...))     # outside the lock: two threads may both build; one is kept

The model's environment and finger parts, the contacts, the checked bodies
and the studies' read scenarios are kept this way.  The values must not
change after they are put (the callers keep read-only arrays and frozen
results).  Imports only the standard library.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Hashable
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class Kept(Generic[K, V]):
    """The last ``size`` values by key (least recently used first out), under one lock."""

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"size must be at least 1, got {size}")
        self.size = size
        self._values: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: K) -> V | None:
        """Return the value kept for ``key`` (now the most recently used), or None when none is."""
        with self._lock:
            value = self._values.get(key)
            if value is not None:
                self._values.move_to_end(key)
            return value

    def put(self, key: K, value: V) -> V:
        """Keep ``value`` for ``key``, the oldest beyond ``size`` let go; return ``value``."""
        with self._lock:
            self._values[key] = value
            self._values.move_to_end(key)
            while len(self._values) > self.size:
                self._values.popitem(last=False)
        return value

    def clear(self) -> None:
        """Let every value go."""
        with self._lock:
            self._values.clear()

    def __len__(self) -> int:
        """How many values are kept."""
        with self._lock:
            return len(self._values)


__all__ = ["Kept"]
