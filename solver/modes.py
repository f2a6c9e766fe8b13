"""Finger control modes and combinations of them."""

from __future__ import annotations

import enum
import itertools
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray


class Mode(enum.StrEnum):
    """Control mode of one finger."""

    POSITION = "position"
    FORCE = "force"


def modes_of(force: NDArray[np.bool_] | tuple[bool, ...]) -> tuple[Mode, ...]:
    """Modes from a force mask (True = force-controlled)."""
    return tuple(Mode.FORCE if f else Mode.POSITION for f in force)


def mask_of(modes: tuple[Mode, ...]) -> NDArray[np.bool_]:
    """Force mask (n,) bool from modes."""
    return np.array([m is Mode.FORCE for m in modes], dtype=bool)


def search_order(n: int) -> Iterator[tuple[bool, ...]]:
    """Every combination as a force mask: all position first, then more and more force fingers.

    Within a level the sets of force fingers come in lexicographic order of
    their indices ((0,), (1,), ...; (0, 1), (0, 2), ...).
    """
    for k in range(n + 1):
        for idx in itertools.combinations(range(n), k):
            mask = [False] * n
            for i in idx:
                mask[i] = True
            yield tuple(mask)
