"""Stability maps: the best stability with one finger at each of many points of the surface.

``stability_map(scenario, finger)`` spreads points evenly by area over the
faces a fingertip can reach (``surface_points``, ``solver.mechanics.reach``),
moves finger i to each (its normal from the face, the other fingers where they
are) and records the plan's status, best z and modes: the ``graspless-map/1`` file.  The points go to the studies' Dask
executor in a few large tasks, one per worker thread for a map of a few
hundred points, each dealt points from all over the surface so that the tasks
cost alike (``task_points``).  A worker reads
each scenario once and builds its model once: each point's model takes the
environment's contacts and blocks from it (moving a finger leaves them as
they are).  A point where nothing can hold the object even at z = 0
(``shared_block.model_without_equilibrium``, most points of a map) is
answered without the search.  Solves are cold by default, so that every value
is exactly that of ``solver.plan`` of the moved scenario whatever the chunks;
``warm=True`` starts each point of a task from the one before (the blocks'
bases and the cuts' rays, ``solver.WarmStart``): the same values to rounding
(1e-13); it pays where neighbouring points share their optima, so it is off by
default.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.errors import SolverError
from solver.exact.shared_block import model_without_equilibrium
from solver.exact.warm import WarmStart
from solver.io.fields import normalised
from solver.io.plan_file import PlanStatus
from solver.io.scenario import Finger, Scenario, load_scenario
from solver.kept import Kept
from solver.mechanics.model import GraspModel, build_model, model_with_fingers
from solver.mechanics.reach import reach_of
from solver.planning import plan_model
from solver.studies.executor import Executor
from solver.studies.surface_points import StudyError, SurfacePoints, surface_points

MAP_FORMAT = "graspless-map/1"
FloatArray = NDArray[np.float64]
#: Points per task in this process (progress moves task by task), the most a cluster's task gets, and the
#: run of consecutive points (a path over a face) a warm task keeps together (``task_points``).
CHUNK, TASK_MOST, WARM_RUN = 64, 256, 32
IntArray = NDArray[np.int64]


def placed(scenario: Scenario, placements: Sequence[tuple[int, FloatArray, FloatArray]]) -> tuple[Finger, ...]:
    """Return the scenario's fingers with some moved.

    ``placements``: ``(i, point (3,) [m], inward unit normal (3,))`` each (the normal made unit as the scenario
    reader makes a given one).
    """
    fingers = list(scenario.fingers)
    for i, point, normal in placements:
        nrm = normalised(np.array(normal, dtype=float))
        fingers[i] = Finger(np.array(point, dtype=float), nrm, fingers[i].mu, fingers[i].f_max)
    return tuple(fingers)


def with_fingers(scenario: Scenario, fingers: tuple[Finger, ...]) -> Scenario:
    """Return the scenario with these fingers (points and normals; ``placed``), its data to match."""
    data = dict(scenario.data)
    data["fingers"] = list(data["fingers"])
    for i, (old, new) in enumerate(zip(scenario.fingers, fingers)):
        if new is not old:
            fd = dict(data["fingers"][i])
            fd["point"], fd["normal"] = new.point.tolist(), new.normal.tolist()
            data["fingers"][i] = fd
    return dataclasses.replace(scenario, fingers=fingers, data=data)


def moved(scenario: Scenario, placements: Sequence[tuple[int, FloatArray, FloatArray]]) -> Scenario:
    """Return the scenario with fingers moved: ``(i, point (3,) [m], inward unit normal (3,))`` each.

    The same scenario as ``Scenario.with_finger`` with that normal gives
    (same fingers, same data), without reading the whole scenario again.
    """
    return with_fingers(scenario, placed(scenario, placements))


@dataclass(frozen=True)
class PointResult:
    """One placement's plan: status, best z, modes and f_com [N] of ``best`` (all None unless stable).

    Along a sweep (``solver.studies.along``): the least z over the samples, ``worst`` the sample that has it
    (or the first that failed) and ``solves`` the samples solved; a single plan leaves them None and 1.
    """

    status: PlanStatus
    stability: float | None
    modes: tuple[str, ...] | None
    f_com: tuple[float | None, ...] | None = None
    worst: int | None = None
    solves: int = 1


def point_result(
    scenario: Scenario,
    base: GraspModel,
    placements: Sequence[tuple[int, FloatArray, FloatArray]],
    warm: WarmStart | None = None,
) -> PointResult:
    """``solver.plan`` of ``moved(scenario, placements)`` reduced to what a map keeps.

    ``base`` the model of ``scenario`` (``build_model``: each point's model is built from it).
    """
    fingers = placed(scenario, placements)
    model = model_with_fingers(scenario, base, fingers)
    if model_without_equilibrium(model):  # every combination infeasible: the plan's answer, without its search
        return PointResult(PlanStatus.NO_STABLE_MODE, None, None)
    # the combinations decided by their own LP: the best is among them (the frontier), so it is the plan's
    p = plan_model(with_fingers(scenario, fingers), model, warm=warm, all_combinations=False)
    if p.stable:
        return PointResult(p.status, p.best.stability, tuple(m.value for m in p.best.modes), p.best.f_com)
    return PointResult(p.status, None, None)


@dataclass(frozen=True)
class _Chunk:
    scenario: dict[str, Any]
    base_dir: str | None
    fingers: tuple[int, ...]
    points: FloatArray  # (k, len(fingers), 3)
    normals: FloatArray  # (k, len(fingers), 3), inward
    warm: bool
    key: str  # the scenario's digest (``_digest``): a worker reads each scenario once


#: Scenarios a worker process has read (with their models), by digest: the last few.
_READ_KEEP = 4
_READ: Kept[str, tuple[Scenario, GraspModel]] = Kept(_READ_KEEP)  # the planner's map runs in a thread of its own


def _digest(data: dict[str, Any], base_dir: str | None) -> str:
    return hashlib.sha1(json.dumps([data, base_dir], sort_keys=True, default=str).encode()).hexdigest()


def _read(task: _Chunk) -> tuple[Scenario, GraspModel]:
    """Return the chunk's scenario and its model, read and built once per worker process."""
    known = _READ.get(task.key)
    if known is not None:
        return known
    base = load_scenario(task.scenario, base_dir=Path(task.base_dir) if task.base_dir else None)
    read = (base, build_model(base))  # moving fingers leaves the environment's contacts and blocks as they are
    return _READ.put(task.key, read)


def solve_chunk(task: _Chunk) -> list[PointResult]:
    """Plan the scenario with the fingers at each row of points (an executor task).

    Warm-started in turn when ``task.warm``.
    """
    base, model = _read(task)
    warm = WarmStart() if task.warm else None
    out = []
    for pts, nrm in zip(task.points, task.normals):
        out.append(point_result(base, model, [(i, pts[k], nrm[k]) for k, i in enumerate(task.fingers)], warm))
    return out


def task_points(
    points: int, threads: int | None, warm: bool, chunk: int | None = None, most: int | None = None
) -> list[IntArray]:
    """Return the indices of the points of each executor task.

    In this process (``threads`` None), or with ``chunk`` given: consecutive chunks of ``chunk`` (default
    ``CHUNK``) points.  On a cluster of ``threads`` worker threads: ``threads`` ceil(points / (threads
    ``TASK_MOST``)) tasks, one per thread for a map of a few hundred points, with runs of consecutive points
    (1 point cold, ``WARM_RUN`` warm: a warm start follows a path) dealt to them in turn.  Every task then
    has points from all over the surface and they cost alike, though a stable point costs far more than
    another and the stable points lie on a few faces; and few tasks cost little (every Dask task costs
    CPU time of the client's and of the worker's, whatever it holds).  ``most``: the most points of a
    task on a cluster (None: ``TASK_MOST``; forked local processes, whose tasks cost next to nothing,
    take ``CHUNK``: the progress moves more often).
    """
    size = chunk if chunk is not None else CHUNK
    if size < 1:
        raise StudyError("chunk", f"must be 1 or more points per task, got {size}")
    if threads is None or chunk is not None:
        return [np.arange(a, min(a + size, points)) for a in range(0, points, size)]
    threads = max(1, threads)
    most = TASK_MOST if most is None else most
    tasks = min(threads * math.ceil(points / (threads * most)), points)
    run = WARM_RUN if warm else 1
    runs = np.arange(points) // run  # each point's run; run r goes to task r mod tasks
    return [np.flatnonzero(runs % tasks == t) for t in range(tasks)]


def solve_many(
    scenario: Scenario,
    fingers: Sequence[int],
    points: FloatArray,
    normals: FloatArray,
    *,
    executor: Executor | None = None,
    warm: bool = False,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[PointResult]:
    """Plans for many placements: points/normals (P, len(fingers), 3), in order; on the executor if given.

    ``chunk``: consecutive points per task (None: ``task_points``'s choice).
    """
    data = scenario.to_dict()
    base = str(scenario.base_dir) if scenario.base_dir is not None else None
    key = _digest(data, base)
    ex = executor if executor is not None else Executor(workers=0)
    threads = ex.threads if ex.distributed else None
    which = task_points(len(points), threads, warm, chunk, CHUNK if ex.forked else None)
    tasks = [_Chunk(data, base, tuple(fingers), points[k], normals[k], warm, key) for k in which]
    if ex.forked and tasks:
        _read(tasks[0])  # read and built here once: the forked processes inherit it
    results: list[PointResult | None] = [None] * len(points)
    done = 0
    for o in ex.map(solve_chunk, tasks):
        if o.error is not None or o.value is None:
            raise SolverError(f"a chunk of the study failed: {o.error}")
        for k, r in zip(which[o.index], o.value):
            results[k] = r
        done += len(o.value)
        if progress is not None:
            progress(done, len(points))
    return [r for r in results if r is not None]


@dataclass(frozen=True, eq=False)
class StabilityMap:
    """A stability map of finger ``finger``: per point (``surface``), the plan's status, z and modes."""

    scenario: Scenario
    finger: int
    surface: SurfacePoints
    results: tuple[PointResult, ...]
    seconds: float

    @property
    def stability(self) -> FloatArray:
        """(N,) best z per point, NaN where no mode is stable."""
        return np.array([np.nan if r.stability is None else r.stability for r in self.results], dtype=float)

    def best(self) -> int | None:
        """Index of the point of largest z (None when no point is stable)."""
        z = self.stability
        return None if np.all(np.isnan(z)) else int(np.nanargmax(z))

    def to_dict(self) -> dict[str, Any]:
        """Return the ``graspless-map/1`` file."""
        pts = []
        for p, f, n, r in zip(self.surface.points, self.surface.face, self.surface.normal, self.results):
            pts.append(
                {
                    "point": [float(v) + 0.0 for v in p],
                    "face": int(f),
                    "normal": [float(-v) + 0.0 for v in n],
                    "status": r.status.value,
                    "stability": None if r.stability is None or not math.isfinite(r.stability) else r.stability,
                    "modes": None if r.modes is None else list(r.modes),
                }
            )
        return {
            "format": MAP_FORMAT,
            "scenario": self.scenario.to_dict(),
            "finger": self.finger,
            "samples": len(pts),
            "margin": self.surface.margin,
            "seconds": self.seconds,
            "points": pts,
        }


def check_finger(scenario: Scenario, finger: int, key: str = "finger") -> int:
    """Check that ``finger`` is a finger's index of ``scenario``; ``StudyError`` naming ``key`` otherwise."""
    if isinstance(finger, bool) or not isinstance(finger, (int, np.integer)) or not 0 <= finger < scenario.n:
        raise StudyError(
            key, f"must be a finger index 0 .. {scenario.n - 1} (the scenario has {scenario.n} fingers), got {finger!r}"
        )
    return int(finger)


def stability_map(  # noqa: PLR0913 - the public API: every option a keyword, each documented
    scenario: Scenario,
    finger: int,
    samples: int = 500,
    margin: float | None = None,
    seed: int = 0,
    *,
    allow_faces: Sequence[int] | None = None,
    executor: Executor | None = None,
    warm: bool = False,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    surface: SurfacePoints | None = None,
) -> StabilityMap:
    """Return the stability map of ``finger``: ``samples`` points, ``margin`` [m] from edges (None: 2 % of the extent).

    ``executor``: an entered ``Executor`` (None: in this process).  ``warm``
    True warm-starts each point of a chunk from the one before.  ``progress(done, total)`` is called as
    chunks finish.  Only points a fingertip can reach (``solver.mechanics.reach``): none on a face lying
    against the environment, none nearer it than the margin.  ``allow_faces``: the face indices the
    points may lie on (None: every reachable face).  Raises ``StudyError`` for a bad finger, samples,
    margin or faces.  ``surface``: the points ``surface_points`` draws for these arguments, when the caller
    has them already (the command line draws them to check its options before any work starts); they are
    not drawn again, nor checked against the arguments.
    """
    i = check_finger(scenario, finger)
    t0 = time.perf_counter()
    sp = surface
    if sp is None:
        sp = surface_points(scenario.body, samples, margin, seed, allow_faces, reach_of(scenario, margin))
    res = solve_many(
        scenario,
        [i],
        sp.points[:, None, :],
        -sp.normal[:, None, :],
        executor=executor,
        warm=warm,
        chunk=chunk,
        progress=progress,
    )
    return StabilityMap(scenario, i, sp, tuple(res), time.perf_counter() - t0)
