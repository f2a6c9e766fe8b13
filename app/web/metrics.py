"""What one browser's session measures: drag latencies, their breakdown, counters (bounded lists)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

#: Latency samples (and notifications) kept per browser (the oldest fifth is dropped beyond this).
MAX_SAMPLES = 5000

T = TypeVar("T")


def percentile(values: list[float], q: float) -> float:
    """Return the ``q``-th percentile of ``values`` (NaN for none)."""
    if not values:
        return math.nan
    return float(np.percentile(np.asarray(values), q))


def keep(samples: list[T], value: T) -> None:
    """Append ``value``; beyond ``MAX_SAMPLES`` the oldest fifth is dropped."""
    samples.append(value)
    if len(samples) > MAX_SAMPLES:
        del samples[: MAX_SAMPLES // 5]


@dataclass
class Metrics:
    """One browser's measurements [s]; every list keeps at most ``MAX_SAMPLES``."""

    #: drag event received -> scene with the re-solved plan sent, one per drawn drag update
    latencies: list[float] = field(default_factory=list)
    #: drag event received -> fingertip sphere moved on the surface
    move_latencies: list[float] = field(default_factory=list)
    #: per drawn drag update: (wait before the solve started, load + plan, draw + send)
    breakdown: list[tuple[float, float, float]] = field(default_factory=list)
    #: drag updates and ends received (on the event loop)
    drag_events: int = 0
    #: drag updates ignored: positions not finite or absurdly far
    ignored_drags: int = 0
    #: drag updates dropped because the browser sent them faster than ``drag.MAX_DRAG_RATE``
    dropped_drags: int = 0
    #: scenes drawn
    draws: int = 0

    def drag_latency_p95(self) -> float:
        """95th percentile of the drag latency [s] (event received -> re-solved scene sent)."""
        return percentile(self.latencies, 95.0)
