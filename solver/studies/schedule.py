"""The mode schedule with the fewest switches: exact dynamic programming along a sweep.

The paper ends on "Avoiding frequent switching of control modes is very
important but it is another problem."  Along a sweep (samples k = 0 .. K-1)
every sample has a set of *eligible* combinations (admissible there and at
least the threshold ``max(min_stability, min_fraction * z*_k)``, see
``eligible``).  A schedule picks one eligible combination per sample; its
cost is, first, the number of **switches** (finger-mode changes between
consecutive samples, summed over fingers: F P -> P F counts 2), and second,
minus the sum of the scheduled stabilities z.  ``schedule`` finds the
lexicographic minimum exactly, by dynamic programming over samples and
combinations (O(K C^2) for C combinations a sample, vectorised over C).

Samples without an eligible combination are *gaps*; the schedule is optimal
on each stretch between gaps, switches counted within stretches.

A manipulation lifts fingers off the object between its motions (regrasps):
``present[k]`` then says which fingers touch it at sample k, and a finger
counts as switching only between consecutive samples that it touches both.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: One candidate of a sample: (force mask per finger, stability z).
Candidate = tuple[tuple[bool, ...], float]


@dataclass(frozen=True)
class Schedule:
    """The optimal schedule.

    ``chosen[k]``: index into sample k's candidate list, None in a gap.
    ``switches``: total finger-mode changes within stretches.  ``total_z``:
    sum of the scheduled z.  ``stretches``: (first, last) sample of each run
    without gaps.
    """

    chosen: tuple[int | None, ...]
    switches: int
    total_z: float
    stretches: tuple[tuple[int, int], ...]

    @property
    def complete(self) -> bool:
        """Whether every sample has a scheduled combination."""
        return all(c is not None for c in self.chosen)


def threshold(best_z: float | None, min_stability: float, min_fraction: float) -> float | None:
    """``max(min_stability, min_fraction * z*_k)``; None when the sample has no stable best."""
    if best_z is None:
        return None
    return max(min_stability, min_fraction * best_z)


def eligible(
    stabilities: Sequence[float | None],
    best_z: float | None,
    min_stability: float,
    min_fraction: float,
    stable_z: float,
) -> list[int]:
    """Return indices of the eligible ones among a sample's admissible stabilities (None: not solved/infeasible).

    Eligible: z > ``stable_z`` (a stable combination) and z >= the threshold.
    """
    thr = threshold(best_z, min_stability, min_fraction)
    if thr is None:
        return []
    return [i for i, z in enumerate(stabilities) if z is not None and z > stable_z and z >= thr]


def switches_between(a: Sequence[bool], b: Sequence[bool]) -> int:
    """Finger-mode changes from combination ``a`` to ``b`` (Hamming distance of the force masks)."""
    return sum(x != y for x, y in zip(a, b, strict=True))


def _masks(cands: Sequence[Candidate]) -> NDArray[np.bool_]:
    return np.array([m for m, _ in cands], dtype=bool).reshape(len(cands), -1)


#: Which fingers touch the object at each sample (None: every finger at every sample).
Presence = Sequence[Sequence[bool]] | None


def _touching(present: Presence, k: int, j: int, n: int) -> NDArray[np.bool_]:
    """(n,) bool: the fingers touching at both samples k and j (every finger without ``present``)."""
    if present is None:
        return np.ones(n, dtype=bool)
    return np.asarray(present[k], dtype=bool) & np.asarray(present[j], dtype=bool)


def _stretch(
    stages: Sequence[Sequence[Candidate]], first: int, last: int, present: Presence = None
) -> tuple[list[int], int, float]:
    """DP over samples first..last (all non-empty): (chosen indices, switches, total z)."""
    masks = _masks(stages[first])
    cost = np.zeros(len(masks), dtype=np.int64)
    total = np.array([z for _, z in stages[first]], dtype=float)
    back: list[NDArray[np.intp]] = []
    for k in range(first + 1, last + 1):
        new = _masks(stages[k])
        z = np.array([zz for _, zz in stages[k]], dtype=float)
        diff = masks[:, None, :] != new[None, :, :]
        if present is not None:  # only fingers that touch the object at both samples can switch
            diff &= _touching(present, k - 1, k, new.shape[1])[None, None, :]
        ham = diff.sum(axis=2)  # (C_prev, C_cur)
        s = cost[:, None] + ham
        least = s.min(axis=0)
        # among the predecessors with the least switches, the largest sum of z (first index on ties)
        zs = np.where(s == least[None, :], total[:, None], -math.inf)
        prev = np.argmax(zs, axis=0)
        cols = np.arange(len(new))
        total = zs[prev, cols] + z
        cost = least
        back.append(prev)
        masks = new
    # the end: least switches, then largest sum, then first index
    order = np.lexsort((-total, cost))
    j = int(order[0])
    out_switches, out_z = int(cost[j]), float(total[j])
    chosen = [j]
    for prev in reversed(back):
        j = int(prev[j])
        chosen.append(j)
    chosen.reverse()
    return chosen, out_switches, out_z


def schedule(stages: Sequence[Sequence[Candidate]], present: Presence = None) -> Schedule:
    """Return the exact least-switch, then largest-sum-of-z, schedule over ``stages`` (one list per sample).

    Each stage lists the sample's eligible candidates as (force mask, z); an
    empty stage is a gap.  All masks have the same length (the fingers).
    ``present[k]``: the fingers touching the object at sample k (a lifted
    finger's entry in the masks is ignored); None: every finger everywhere.
    """
    chosen: list[int | None] = [None] * len(stages)
    stretches: list[tuple[int, int]] = []
    switches, total_z = 0, 0.0
    k = 0
    while k < len(stages):
        if not stages[k]:
            k += 1
            continue
        first = k
        while k + 1 < len(stages) and stages[k + 1]:
            k += 1
        picks, s, z = _stretch(stages, first, k, present)
        chosen[first : k + 1] = picks
        stretches.append((first, k))
        switches += s
        total_z += z
        k += 1
    return Schedule(tuple(chosen), switches, total_z, tuple(stretches))


def count_switches(masks: Sequence[Sequence[bool] | None], present: Presence = None) -> int:
    """Count the switches of a sequence of combinations.

    None is a gap, not counted across; ``present`` as in ``schedule``.
    """
    n = 0
    for k, (a, b) in enumerate(itertools.pairwise(masks)):
        if a is not None and b is not None:
            if present is None:
                n += switches_between(a, b)
            else:
                both = _touching(present, k, k + 1, len(a))
                n += sum(bool(x != y) and bool(t) for x, y, t in zip(a, b, both, strict=True))
    return n
