"""Placements along a sweep: the least stability of a finger placement over many samples of a motion.

A manipulation primitive (a tumble through 90 degrees, a slide) is a family of
scenarios that differ in pose and motion but share the object and the fingers.
A finger placement holds the primitive when every sample is stable with the
fingers there; its value is the **least z** over the samples, each sample's z
being exactly that of ``solver.plan`` of the sample's scenario with the fingers
moved (``stability_map.point_result``, the map's and the placement's own).

``solve_along`` evaluates many placements on the studies' executor, one task
per chunk of placements.  A worker reads each family of samples once.  Two
savings, both optional:

- ``floor``: a placement's samples are solved until one falls below the floor;
  its value is then that sample's z (an upper bound of its least z), or None
  when that sample has no stable mode.  Placements at or above the floor get
  their exact least z.
- ``order``: the order the samples are solved in (the sample that was the
  least for the best placement so far first finds a failing placement early).

``warm=True`` warm-starts each placement's samples from one another
(``solver.WarmStart``): the same z to rounding, possibly other optimal f_com.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import SolverError
from solver.exact.warm import WarmStart
from solver.io.plan_file import PlanStatus
from solver.io.scenario import Scenario, load_scenario
from solver.kept import Kept
from solver.mechanics.model import GraspModel, build_model
from solver.studies.executor import Executor
from solver.studies.stability_map import CHUNK, PointResult, _digest, point_result

FloatArray = NDArray[np.float64]

#: Families of samples a worker process keeps read (with their models), by digest.
_KEEP = 4
_READ: Kept[str, tuple[tuple[Scenario, GraspModel], ...]] = Kept(_KEEP)


@dataclass(frozen=True)
class _AlongChunk:
    """One executor task: placements (rows of ``points``/``normals``) evaluated along ``samples``."""

    samples: tuple[dict[str, Any], ...]
    base_dir: str | None
    fingers: tuple[int, ...]
    points: FloatArray  # (k, len(fingers), 3)
    normals: FloatArray  # (k, len(fingers), 3), inward
    order: tuple[int, ...]
    floor: float | None
    warm: bool
    key: str


def _read(task: _AlongChunk) -> tuple[tuple[Scenario, GraspModel], ...]:
    """Return the chunk's sample scenarios and their models, read and built once per worker process."""
    known = _READ.get(task.key)
    if known is not None:
        return known
    base = Path(task.base_dir) if task.base_dir else None
    read = []
    for data in task.samples:
        scenario = load_scenario(data, base_dir=base)
        read.append((scenario, build_model(scenario)))
    out = tuple(read)
    return _READ.put(task.key, out)


def least_along(
    read: Sequence[tuple[Scenario, GraspModel]],
    placements: Sequence[tuple[int, FloatArray, FloatArray]],
    order: Sequence[int],
    floor: float | None,
    warm: WarmStart | None = None,
) -> PointResult:
    """One placement's least z over the samples ``read`` (scenario, model), solved in ``order``.

    Parameters
    ----------
    read : sequence of (Scenario, GraspModel)
        The samples and their models (the fingers' other points: ``point_result`` moves them).
    placements : sequence of (int, (3,) float, (3,) float)
        Finger index, point [m] and inward unit normal, object frame.
    order : sequence of int
        The samples' indices in the order they are solved.
    floor : float or None
        Stop at the first sample whose z is below it (None: solve every sample).
    warm : WarmStart or None
        Carried from sample to sample.

    Returns
    -------
    PointResult
        ``stability`` the least z (None when a solved sample has no stable mode), ``modes`` and
        ``f_com`` of that sample's best, ``worst`` its index, ``solves`` the samples solved.
    """
    least: PointResult | None = None
    worst, solved = order[0], 0
    for k in order:
        r = point_result(read[k][0], read[k][1], placements, warm)
        solved += 1
        if r.stability is None:
            return PointResult(r.status, None, None, None, worst=k, solves=solved)
        if least is None or r.stability < (least.stability or math.inf):
            least, worst = r, k
        if floor is not None and r.stability < floor:
            break
    assert least is not None  # order is not empty
    return PointResult(PlanStatus.STABLE, least.stability, least.modes, least.f_com, worst=worst, solves=solved)


def solve_along_chunk(task: _AlongChunk) -> list[PointResult]:
    """Evaluate every placement of the chunk along the samples (``least_along``): an executor task."""
    read = _read(task)
    out = []
    for pts, nrm in zip(task.points, task.normals, strict=True):
        warm = WarmStart() if task.warm else None
        placements = [(i, pts[j], nrm[j]) for j, i in enumerate(task.fingers)]
        out.append(least_along(read, placements, task.order, task.floor, warm))
    return out


def spread_order(count: int, first: int | None = None) -> tuple[int, ...]:
    """Order the samples 0 .. count-1 ends first, then halving the gaps (0, K-1, K/2, K/4, 3K/4, ...).

    A placement that fails somewhere along a smooth motion is found failing after a few samples.
    ``first``: a sample to put before all others (the least of the best placement so far).
    """
    if count <= 0:
        return ()
    out: list[int] = [] if first is None else [int(first)]
    seen = set(out)
    queue = [(0, count - 1)]
    for k in (0, count - 1):
        if k not in seen:
            out.append(k)
            seen.add(k)
    while queue:
        lo, hi = queue.pop(0)
        mid = (lo + hi) // 2
        if mid not in seen:
            out.append(mid)
            seen.add(mid)
        if mid - lo > 1:
            queue.append((lo, mid))
        if hi - mid > 1:
            queue.append((mid, hi))
    return tuple(out)


@dataclass(frozen=True)
class Along:
    """How placements are solved along the samples.

    ``order``: the samples' order (None: ``spread_order``); ``floor``: stop a placement at its first sample
    below it (None: solve them all); ``warm``: warm-start each placement's samples from one another.
    """

    order: tuple[int, ...] | None = None
    floor: float | None = None
    warm: bool = False


def solve_along(
    samples: Sequence[Scenario],
    fingers: Sequence[int],
    points: FloatArray,
    normals: FloatArray,
    how: Along = Along(),
    *,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[PointResult]:
    """Evaluate many placements along the samples: their least z, in order; on the executor if given.

    Parameters
    ----------
    samples : sequence of Scenario
        The motion's samples: the same object and fingers, each its own pose and motion.
    fingers : sequence of int
        The fingers placed.
    points, normals : (P, len(fingers), 3) float
        Each placement's points [m] and inward unit normals, object frame.
    how : Along
        The order the samples are solved in, the floor that stops a placement at its first sample below it
        (``least_along``), warm starts.
    executor : Executor, optional
        An entered executor (None: this process).
    progress : callable, optional
        ``progress(done, total)`` in placements, as tasks finish.

    Returns
    -------
    list of PointResult
        One per placement (``least_along``).
    """
    if not samples:
        raise ValueError("samples: name at least one scenario")
    data = tuple(s.to_dict() for s in samples)
    base = str(samples[0].base_dir) if samples[0].base_dir is not None else None
    key = _digest({"along": list(data)}, base)
    seq = how.order if how.order is not None else spread_order(len(samples))
    ex = executor if executor is not None else Executor(workers=0)
    size = CHUNK if not ex.distributed else max(1, math.ceil(len(points) / max(ex.threads, 1)))
    which = [np.arange(a, min(a + size, len(points))) for a in range(0, len(points), size)]
    tasks = [
        _AlongChunk(data, base, tuple(fingers), points[k], normals[k], seq, how.floor, how.warm, key) for k in which
    ]
    results: list[PointResult | None] = [None] * len(points)
    done = 0
    for o in ex.map(solve_along_chunk, tasks):
        if o.error is not None or o.value is None:
            raise SolverError(f"a chunk of the study failed: {o.error}")
        for k, r in zip(which[o.index], o.value, strict=True):
            results[k] = r
        done += len(o.value)
        if progress is not None:
            progress(done, len(points))
    return [r for r in results if r is not None]


__all__ = ["Along", "least_along", "solve_along", "solve_along_chunk", "spread_order"]
