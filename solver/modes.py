"""Finger control modes and combinations of them."""

from __future__ import annotations

import enum
import functools
import itertools
import math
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


def force_bits(mask: tuple[bool, ...]) -> int:
    """Return the force fingers of a mask as bits (finger i = bit i)."""
    out = 0
    for i, f in enumerate(mask):
        if f:
            out |= 1 << i
    return out


def fingers_of(bits: int) -> list[int]:
    """Return the fingers (indices) set in the bit mask ``bits``, in increasing order."""
    out = []
    while bits:
        low = bits & -bits  # the lowest set bit
        out.append(low.bit_length() - 1)
        bits ^= low
    return out


def mask_of_bits(bits: int, n: int) -> tuple[bool, ...]:
    """Return the force mask (n,) of a bit set."""
    return tuple(bool((bits >> i) & 1) for i in range(n))


@functools.cache
def _level_start(n: int, k: int) -> int:
    """Return how many combinations of n fingers have fewer than k force fingers."""
    return sum(math.comb(n, j) for j in range(k))


def search_rank(bits: int, n: int) -> int:
    """Return the position of the combination with force fingers ``bits`` in ``search_order(n)``.

    The levels before its own, then the lexicographic rank of its k-subset
    among the k-subsets of n (combinatorial number system): the subsets whose
    finger at position ``pos`` is any skipped one before its own, each run of
    skipped fingers summed in one step (hockey stick: the sum of
    C(n - 1 - s, m) over s = a .. b is C(n - a, m + 1) - C(n - 1 - b, m + 1)).
    """
    k = bits.bit_count()
    before = _level_start(n, k)
    rank, prev = 0, -1
    for pos, c in enumerate(fingers_of(bits)):
        rank += math.comb(n - 1 - prev, k - pos) - math.comb(n - c, k - pos)
        prev = c
    return before + rank
