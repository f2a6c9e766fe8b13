"""Warm starts: what one search learnt, typed, to start a similar one from (a drag moves the optimum little).

One ``WarmStart`` per caller (the web planner keeps one per browser); it holds one store per method.  The
``fast`` method keeps ``FastStore``: the cutting planes' block bases, and the constraint generation's vertex
set, relaxation basis and support libraries.  The ``reference`` method rebuilds every LP and keeps nothing.
Every entry is keyed by the model's dimensions ``Dims`` (and the mode mask where it is the mask's own), and
used only when they match.  The values found are the same as without a warm start (an LP's optimum does not
depend on where the simplex starts), except that where an LP has several optimal f_com another of them may be
reported.  Not thread-safe: one per session.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import TYPE_CHECKING, Generic, TypeVar

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # a type only: highspy is imported at the first LP HiGHS solves
    from solver.backends.highs import Basis

IntArray = NDArray[np.int64]

Dims = tuple[int, int, int, int]
"""(n, m_k, s, N): fingers, environment cone edges, edges per finger cone, sphere vertices."""

Mask = tuple[bool, ...]
"""A mode mask as a key: True where the finger is force-controlled."""

Key = TypeVar("Key", bound=Hashable)
Value = TypeVar("Value")


class Store(Generic[Key, Value]):
    """A bounded map: the oldest entry goes first once ``capacity`` is reached; counts its hits."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.hits = 0
        self._entries: dict[Key, Value] = {}

    def get(self, key: Key) -> Value | None:
        """Return the value stored under ``key``, or None (counted as a hit when found)."""
        value = self._entries.get(key)
        self.hits += value is not None
        return value

    def put(self, key: Key, value: Value) -> None:
        """Store ``value`` under ``key``, dropping the oldest entry when full."""
        if len(self._entries) >= self.capacity and key not in self._entries:
            self._entries.pop(next(iter(self._entries)))
        self._entries[key] = value

    def __len__(self) -> int:
        """Count the stored entries."""
        return len(self._entries)


class FastStore:
    """The ``fast`` method's warm state.

    ``block_bases[(dims, mask)]`` (N, 6 + n): each vertex block's basis at the mask's last optimum
    (``cutting_plane``); ``rays[(dims, mask)]`` (k, 6 + n): the rays of that run's cuts, which the next
    run checks against its own B and keeps where valid (so that it may skip its probe).
    ``vertices[dims]``: the vertex set J of the constraint generation;
    ``relaxation_bases[(dims, J)]``: its relaxation's optimal basis; ``supports[(dims, mask)]``: the
    mask's support library (``vertex_generation``).
    """

    def __init__(self, capacity: int) -> None:
        self.block_bases: Store[tuple[Dims, Mask], IntArray] = Store(capacity)
        self.rays: Store[tuple[Dims, Mask], NDArray[np.float64]] = Store(capacity)
        self.vertices: Store[Dims, tuple[int, ...]] = Store(capacity)
        self.relaxation_bases: Store[tuple[Dims, tuple[int, ...]], Basis] = Store(capacity)
        self.supports: Store[tuple[Dims, Mask], list[IntArray]] = Store(capacity)

    @property
    def hits(self) -> int:
        """How many times a stored entry was used, over every store."""
        stores = (self.block_bases, self.rays, self.vertices, self.relaxation_bases, self.supports)
        return sum(st.hits for st in stores)


class WarmStart:
    """What earlier searches learnt, one typed store per method that keeps any (``capacity`` entries each).

    Give ``solver.plan(..., warm=...)`` the same one across similar scenarios.  ``hits``: how many times a
    stored entry was used.
    """

    def __init__(self, capacity: int = 4096) -> None:
        self.capacity = capacity
        self.fast = FastStore(capacity)

    @property
    def hits(self) -> int:
        """How many times a stored entry was used."""
        return self.fast.hits


def dims_of(n: int, m_k: int, s: int, N: int) -> Dims:
    """Return the ``Dims`` key of a model with these sizes."""
    return (n, m_k, s, N)


def mask_key(force: NDArray[np.bool_]) -> Mask:
    """Return the ``Mask`` key of mode mask ``force`` (n,) bool."""
    return tuple(bool(f) for f in force)


__all__ = ["Dims", "FastStore", "Mask", "Store", "WarmStart", "dims_of", "mask_key"]
