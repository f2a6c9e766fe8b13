"""Placement search: where to put some fingers for the largest best stability, within a budget of solves.

``place(scenario, fingers, budget)`` runs two stages, every solve being
``solver.plan`` of the scenario with the fingers moved (so every reported z
is exactly that plan's):

1. global: for one finger a stability map (points spread evenly by area over
   the allowed faces); for several, placements drawn on every combination of
   faces alike (one face per finger, as many on each as the share allows;
   uniform random when the combinations outnumber them), then one map per
   finger with the others held at the best placement so far;
2. local: CMA-ES (pycma, ``cma_es``) over the fingers' offsets in their
   faces' planes, bounded by each face's extent along its axes, one run
   from the best placement of each of the best combinations of faces (at
   most ``ISLANDS`` at once), by successive halving: after each round the
   worse half stops; a run that has converged hands over to the
   next combination's best.  A candidate off the usable part of its face is
   pulled back onto it along the ray from the run's start (the optima often
   lie at the margin from an edge).

The global stage finds the combination of faces (where a local search would
stay on the faces it starts on), the local stage the points on them (where
spread-out samples would waste the budget).  How close this comes to the best
z known, against random search of the same budget, is measured by
``benchmarks/bench_placement.py`` (figures: docs/dev/performance.md).

Along a sweep (``along``: the samples of a motion, ``solver.studies.along``)
a placement's value is its least z over the samples instead: the fingers
placed for a whole tumble or slide.  ``seeds`` are placements solved first
(a grasp kept from a motion before).

The result (``graspless-placement/1``) lists at most ``TOP`` distinct
placements, best first.  ``random_search`` is the yardstick: the same budget
of placements drawn uniformly by area.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.io.scenario import Scenario
from solver.mechanics.contacts import tangent_basis
from solver.mechanics.faces import Face, faces_of
from solver.mechanics.reach import reach_over
from solver.studies.along import Along, solve_along, spread_order
from solver.studies.cma_es import spread, strategy
from solver.studies.executor import Executor
from solver.studies.stability_map import PointResult, check_finger, solve_many
from solver.studies.surface_points import StudyError, SurfacePoints, candidates, default_margin, farthest_points

PLACEMENT_FORMAT = "graspless-placement/1"
FloatArray = NDArray[np.float64]
#: Most placements reported.
TOP = 10
#: Share of the budget spent on the global stage: for several fingers at least the first and at most the
#: second, and enough for ``DRAWS`` placements on every combination of faces in its first half (a small
#: budget needs a larger share to see every combination of faces at all; a large one keeps the rest for
#: the local stage); one finger: a map.
GLOBAL_SHARE, GLOBAL_SHARE_ONE, DRAWS = (0.3, 0.5), 0.5, 2
#: Usable surface points drawn once (no solves) for the global stage.
POOL = 6000
#: CMA-ES's first step, relative to the object's extent (wide enough for a run to leave its start's
#: neighbourhood on a face), and its last, relative to the margin: a run whose spread falls below it has
#: converged.
FIRST_STEP, LAST_STEP = 0.3, 0.1
#: Most CMA-ES runs at once in the local stage (each from the best placement on one combination of faces;
#: more runs split the budget thinner without finding better optima).
ISLANDS = 4
#: Bisections that pull a candidate back onto its face.
CLAMP_STEPS = 8
#: Generations in a row without a new solve (every candidate seen before, or fingers too close) that end a run.
IDLE = 5


@dataclass(frozen=True)
class Placed:
    """One placement: per chosen finger a point (3,) [m], its face and inward normal; the plan's outcome."""

    points: tuple[tuple[float, ...], ...]
    faces: tuple[int, ...]
    normals: tuple[tuple[float, ...], ...]
    result: PointResult

    @property
    def z(self) -> float:
        """The best stability, -inf when nothing is stable (for ranking)."""
        return -math.inf if self.result.stability is None else self.result.stability

    def to_dict(self) -> dict[str, Any]:
        """Write the placement as in the ``graspless-placement/1`` file."""
        r = self.result
        z = r.stability
        return {
            "points": [list(p) for p in self.points],
            "faces": list(self.faces),
            "normals": [list(n) for n in self.normals],
            "status": r.status.value,
            "stability": None if z is None or not math.isfinite(z) else z,
            "modes": None if r.modes is None else list(r.modes),
            "f_com": None if r.f_com is None else [None if f is None else float(f) + 0.0 for f in r.f_com],
        }


@dataclass(frozen=True, eq=False)
class Placement:
    """The outcome of ``place``: at most ``TOP`` distinct placements, best first; ``solves`` <= ``budget``.

    ``plans``: the plans solved (``solves`` for a placement of one scenario; along a sweep, the samples
    solved over every placement).
    """

    scenario: Scenario
    fingers: tuple[int, ...]
    budget: int
    solves: int
    placements: tuple[Placed, ...]
    margin: float
    plans: int = 0

    @property
    def best(self) -> Placed | None:
        """The best placement with a stable mode, or None when none has one."""
        return self.placements[0] if self.placements and self.placements[0].result.stability is not None else None

    def to_dict(self) -> dict[str, Any]:
        """Return the ``graspless-placement/1`` file."""
        return {
            "format": PLACEMENT_FORMAT,
            "scenario": self.scenario.to_dict(),
            "fingers": list(self.fingers),
            "budget": self.budget,
            "solves": self.solves,
            "margin": self.margin,
            "placements": [p.to_dict() for p in self.placements],
        }


class _Search:
    """The budget, the solves done (cached by placement) and the surface of one placement search."""

    def __init__(  # noqa: PLR0913  (place's options, handed over as they are)
        self,
        scenario: Scenario,
        fingers: tuple[int, ...],
        budget: int,
        margin: float,
        allow_faces: Sequence[int] | None,
        seed: int,
        executor: Executor | None,
        progress: Callable[[int, int], None] | None,
        *,
        along: tuple[tuple[Scenario, ...], float | None, bool] = ((), None, False),
        clearance: float | None = None,
    ) -> None:
        self.scenario, self.fingers, self.budget, self.margin = scenario, fingers, budget, margin
        self.along, self.floor, self.warm = along
        self.clearance = clearance
        self.order = spread_order(len(self.along))
        self.plans = 0
        self.rng = np.random.default_rng(seed)
        self.faces = faces_of(scenario.body)
        self.reach = reach_over(self.along or (scenario,), margin)  # never under the table, at any sample
        self.pool = candidates(scenario.body, POOL, margin, self.rng, allow_faces, self.reach)
        if clearance is not None:
            self.pool = _clear_of_floor(self.pool, self.heights(self.pool.points) >= clearance)
        self.allowed = set(int(f) for f in np.unique(self.pool.face))
        self.executor, self.progress = executor, progress
        self.fixed = np.array([f.point for i, f in enumerate(scenario.fingers) if i not in fingers]).reshape(-1, 3)
        self.sep = 2.0 * margin  # fingers closer than this would share a contact
        self.solves = 0
        self.seen: dict[tuple[float, ...], Placed] = {}

    @property
    def left(self) -> int:
        return self.budget - self.solves

    def valid(self, P: FloatArray) -> bool:
        """No two fingers closer than ``sep``, none nearer the environment than the margin (or the clearance)."""
        allp = np.concatenate([P, self.fixed])
        d = np.linalg.norm(allp[:, None, :] - allp[None, :, :], axis=2)
        apart = bool(np.all(d[np.triu_indices(len(allp), 1)] >= self.sep))
        apart = apart and bool(np.all(self.reach.heights(P) >= self.reach.margin))
        return apart and (self.clearance is None or bool(np.all(self.heights(P) >= self.clearance)))

    def heights(self, P: FloatArray) -> FloatArray:
        """(k,) float: the least height [m] above the floor of each point (k, 3) over the scenario(s)."""
        out = np.full(len(P), np.inf)
        for sc in self.along or (self.scenario,):
            up = sc.rotation[2]  # the world's vertical in the object frame
            out = np.minimum(out, P @ up - float(np.min(sc.body.hull_vertices @ up)))
        return out

    def evaluate(self, configs: list[tuple[FloatArray, NDArray[np.int64]]]) -> list[Placed]:
        """Solve the placements not seen yet (within the budget), on the executor; all of them back."""
        new: dict[tuple[float, ...], tuple[FloatArray, NDArray[np.int64]]] = {}
        for P, F in configs:
            key = _key(P)
            if key not in self.seen and key not in new and len(new) < self.left:
                new[key] = (P, F)
        if new:
            pts = np.array([P for P, _ in new.values()])
            nrm = np.array([[-self.faces[f].normal for f in F] for _, F in new.values()])
            start, report = self.solves, self.progress
            res = self._solve(pts, nrm, None if report is None else (lambda d, _t: report(start + d, self.budget)))
            for (key, (P, F)), r, nr in zip(new.items(), res, nrm):
                self.seen[key] = Placed(
                    tuple(tuple(float(v) for v in p) for p in P),
                    tuple(int(f) for f in F),
                    tuple(tuple(float(v) for v in n) for n in nr),
                    r,
                )
            self.solves += len(new)
        out = []
        for P, _ in configs:
            hit = self.seen.get(_key(P))
            if hit is not None:
                out.append(hit)
        return out

    def _solve(
        self, pts: FloatArray, nrm: FloatArray, progress: Callable[[int, int], None] | None
    ) -> list[PointResult]:
        """Solve placements (P, k, 3): the scenario's plans, or their least z along the sweep."""
        if not self.along:
            res = solve_many(self.scenario, self.fingers, pts, nrm, executor=self.executor, progress=progress)
        else:
            how = Along(self.order, self.floor, self.warm)
            res = solve_along(self.along, self.fingers, pts, nrm, how, executor=self.executor, progress=progress)
        self.plans += sum(r.solves for r in res)
        if self.along:  # the least sample of the best placement so far goes first
            best = max(self.seen.values(), key=lambda p: p.z, default=None)
            top = max(res, key=lambda r: -math.inf if r.stability is None else r.stability)
            if top.stability is not None and (best is None or top.stability > best.z):
                self.order = spread_order(len(self.along), top.worst)
        return res

    def random_configs(self, count: int) -> list[tuple[FloatArray, NDArray[np.int64]]]:
        """``count`` valid placements drawn uniformly by area from the pool (fewer if the tries run out)."""
        out: list[tuple[FloatArray, NDArray[np.int64]]] = []
        for _ in range(20 * count):
            if len(out) >= count:
                break
            idx = self.rng.integers(0, len(self.pool), size=len(self.fingers))
            P = self.pool.points[idx]
            if self.valid(P):
                out.append((P, self.pool.face[idx]))
        return out

    def stratified_configs(self, count: int) -> list[tuple[FloatArray, NDArray[np.int64]]]:
        """Draw about ``count`` valid placements, as many on every combination of faces as the count allows.

        One face per finger; each placement drawn uniformly by area on its faces; uniform random when there are
        more combinations than placements.
        """
        faces = sorted(self.allowed)
        combos = list(itertools.product(faces, repeat=len(self.fingers)))
        if len(combos) > count:
            return self.random_configs(count)
        on = {f: np.flatnonzero(self.pool.face == f) for f in faces}
        out: list[tuple[FloatArray, NDArray[np.int64]]] = []
        per = count // len(combos)
        extra = set(self.rng.choice(len(combos), size=count - per * len(combos), replace=False).tolist())
        for c, combo in enumerate(combos):
            want, tries = per + (c in extra), 0
            while want > 0 and tries < 20:
                tries += 1
                idx = np.array([self.rng.choice(on[f]) for f in combo])
                P = self.pool.points[idx]
                if self.valid(P):
                    out.append((P, self.pool.face[idx]))
                    want -= 1
        return out

    def ranked(self) -> list[Placed]:
        return sorted(self.seen.values(), key=lambda p: -p.z)


def _clear_of_floor(pool: SurfacePoints, keep: NDArray[np.bool_]) -> SurfacePoints:
    """Keep the pool's points where ``keep``; a ``StudyError`` (key ``clearance``) when none is left."""
    if not np.any(keep):
        raise StudyError("clearance", "no point of the allowed faces stays that high above the floor")
    return SurfacePoints(pool.points[keep], pool.face[keep], pool.normal[keep], pool.margin)


def _in_face(face: Face, p: FloatArray, margin: float) -> bool:
    """``p`` (3,), in the face's plane, lies inside the face at least ``margin`` from its edges."""
    return face.covers(p) and float(face.edge_distance(p[None, :])[0]) >= margin


def _axes(normal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return two orthonormal directions in the plane perpendicular to ``normal``.

    The cone convention's tangents (``contacts.tangent_basis``), as (t2, -t1).
    """
    t1, t2 = tangent_basis(normal)
    return t2, -t1


class _Evolution:
    """One start's CMA-ES (pycma, ``cma_es``) over the chosen fingers' offsets in their faces' planes.

    Two coordinates per finger, along fixed face axes, from the start's points, inside the box that holds
    each face.  A candidate off the usable part of its face is pulled back along the ray from the start's
    point (bisection) and told as pulled back; fingers too close together, or no stable mode, rank last.
    """

    def __init__(self, s: _Search, start: Placed, sigma0: float) -> None:
        self.best = start
        self.P0, self.F = np.array(start.points), np.array(start.faces, dtype=np.int64)
        self.axes = [_axes(s.faces[int(f)].normal) for f in self.F]
        lower, upper = _box(s, self.P0, self.F, self.axes)
        self.es = strategy(np.zeros(2 * len(self.F)), sigma0, lower, upper, s.rng)
        self.lam = int(self.es.popsize)
        self.h = sigma0
        self.idle = 0  # generations in a row that solved nothing new

    def _at(self, s: _Search, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(points (k, 3), x pulled back onto the usable faces)."""
        P, xr = self.P0.copy(), np.array(x, dtype=float)
        for j, (u, v) in enumerate(self.axes):
            d = x[2 * j] * u + x[2 * j + 1] * v
            face = s.faces[int(self.F[j])]
            if not _in_face(face, self.P0[j] + d, s.margin):
                lo, hi = 0.0, 1.0
                for _ in range(CLAMP_STEPS):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if _in_face(face, self.P0[j] + mid * d, s.margin) else (lo, mid)
                d, xr[2 * j : 2 * j + 2] = lo * d, lo * xr[2 * j : 2 * j + 2]
            P[j] = self.P0[j] + d
        return P, xr

    def step(self, s: _Search, h_min: float) -> bool:
        """Run one generation (lambda solves at most).

        Returns False once the search distribution's spread is below ``h_min`` (converged) or the budget is
        spent.
        """
        self.h = spread(self.es)
        if self.h < h_min:
            return False
        X = np.array(self.es.ask())
        at = [self._at(s, x) for x in X]
        solves = s.solves
        got = {_key(np.array(p.points)): p for p in s.evaluate([(P, self.F) for P, _ in at if s.valid(P)])}
        self.idle = 0 if s.solves > solves else self.idle + 1
        if self.idle >= IDLE:  # generations of placements all solved before or all invalid: it ends
            self.h = 0.0
            return False
        f = np.full(len(X), BARRED)  # fingers too close, no stable mode: ranked last
        for i, (P, _) in enumerate(at):
            hit = got.get(_key(P))
            if hit is not None and hit.result.stability is not None:
                f[i] = -hit.z
                if hit.z > self.best.z:
                    self.best = hit
        if s.left <= 0:  # (some candidates may not have been solved: the run ends here)
            return False
        self.es.tell([xr for _, xr in at], f.tolist())
        return True


def _box(
    s: _Search, P0: FloatArray, F: NDArray[np.int64], axes: list[tuple[FloatArray, FloatArray]]
) -> tuple[FloatArray, FloatArray]:
    """Return the box (lower, upper) (2k,) of offsets from ``P0`` (k, 3) that holds each finger's face.

    The box runs along each face's axes: its vertices' extent along each axis (widened a little, so that
    the start lies strictly inside).  The box holds the whole face, not only its part at least the margin
    from the edges: the candidates between go on to be pulled back onto that part (``_Evolution._at``),
    and so land on its boundary, where the optima often lie (the box less the margin, with pycma's bound
    handling alone, came closer to the best z less often: docs/dev/performance.md).
    """
    lower, upper = np.empty(2 * len(F)), np.empty(2 * len(F))
    slack = 1e-9 * s.scenario.body.extent
    for j, (f, (u, v)) in enumerate(zip(F, axes)):
        corners = s.faces[int(f)].triangles.reshape(-1, 3) - P0[j]
        for k, axis in enumerate((u, v)):
            t = corners @ axis
            lo, hi = float(t.min()), float(t.max())
            lower[2 * j + k], upper[2 * j + k] = min(lo, 0.0) - slack, max(hi, 0.0) + slack
    return lower, upper


#: The value CMA-ES is told for a candidate with no stable mode (it minimises -z; only the order counts).
BARRED = 1e300


def _key(P: FloatArray) -> tuple[float, ...]:
    """Return a placement's key in the search's cache of solves."""
    return tuple(np.round(P, 12).ravel().tolist())


def _local(s: _Search) -> None:
    """Run the local stage: CMA-ES from the best placements of different face combinations.

    At most ``ISLANDS`` runs at once, by successive halving: after each round the worse half stops.
    """
    seeds: dict[tuple[int, ...], Placed] = {}
    for p in s.ranked():
        if p.result.stability is not None and p.faces not in seeds:
            seeds[p.faces] = p
    extent = s.scenario.body.extent
    h1 = max(LAST_STEP * s.margin, 1e-6 * extent)
    reserve = list(seeds.values())
    starts = [_Evolution(s, p, FIRST_STEP * extent) for p in reserve[:ISLANDS]]
    reserve = reserve[ISLANDS:]
    while s.left > 0 and starts:
        rounds = max(math.ceil(math.log2(len(starts))), 0) + 1
        generations = max(s.left // (rounds * len(starts) * starts[0].lam), 1)
        for c in starts:
            for _ in range(generations):
                if s.left <= 0 or not c.step(s, h1):
                    break
        live = [c for c in starts if c.h >= h1]
        if len(live) > 1:
            live = sorted(live, key=lambda c: -c.best.z)[: max(len(live) // 2, 1)]
        if not live and reserve:  # every run has converged: the next face combination's best
            live = [_Evolution(s, reserve.pop(0), FIRST_STEP * extent)]
        starts = live


def _global_share(s: _Search) -> float:
    """Return the share of the budget the global stage spends (``GLOBAL_SHARE``)."""
    if len(s.fingers) == 1:
        return GLOBAL_SHARE_ONE
    low, high = GLOBAL_SHARE
    combinations = len(s.allowed) ** len(s.fingers)
    return min(max(2 * DRAWS * combinations / s.budget, low), high)


def _global(s: _Search, budget: int) -> None:
    """Run the global stage: a map (one finger), or random placements then one map per finger (several)."""
    if len(s.fingers) == 1:
        pick = farthest_points(s.pool.points, max(budget, 1))
        s.evaluate([(s.pool.points[[i]], s.pool.face[[i]]) for i in pick])
        return
    s.evaluate(s.stratified_configs(max(budget // 2, 1)))
    per = max((budget - budget // 2) // len(s.fingers), 1)
    for j in range(len(s.fingers)):
        best = s.ranked()[0] if s.seen else None
        if best is None or s.left <= 0:
            return
        P0, F0 = np.array(best.points), np.array(best.faces, dtype=np.int64)
        configs = []
        for i in farthest_points(s.pool.points, per):
            P, F = P0.copy(), F0.copy()
            P[j], F[j] = s.pool.points[i], s.pool.face[i]
            if s.valid(P):
                configs.append((P, F))
        s.evaluate(configs)


def _distinct(ranked: list[Placed], apart: float) -> list[Placed]:
    """Return the best placements, each differing from every better one by ``apart`` [m] in some finger."""
    out: list[Placed] = []
    for p in ranked:
        P = np.array(p.points)
        if all(np.max(np.linalg.norm(P - np.array(q.points), axis=1)) >= apart for q in out):
            out.append(p)
        if len(out) >= TOP:
            break
    return out


def _check(scenario: Scenario, fingers: Sequence[int] | None, budget: int) -> tuple[int, ...]:
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise StudyError("budget", f"must be a whole number of solves, at least 1, got {budget!r}")
    chosen = tuple(range(scenario.n)) if fingers is None else tuple(fingers)
    if not chosen:
        raise StudyError("fingers", "name at least one finger")
    for f in chosen:
        check_finger(scenario, f, "fingers")
    if len(set(chosen)) != len(chosen):
        raise StudyError("fingers", f"a finger is named twice: {list(chosen)}")
    return tuple(int(f) for f in chosen)


def place(  # noqa: PLR0913  (the public API's options, all but the first five keyword-only)
    scenario: Scenario,
    fingers: Sequence[int] | None = None,
    budget: int = 2000,
    allow_faces: Sequence[int] | None = None,
    seed: int = 0,
    *,
    margin: float | None = None,
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
    along: Sequence[Scenario] | None = None,
    floor: float | None = None,
    seeds: Sequence[tuple[FloatArray, Sequence[int]]] = (),
    warm: bool = False,
    clearance: float | None = None,
) -> Placement:
    """Return the best distinct placements of ``fingers`` (None: all) found with at most ``budget`` solves.

    ``allow_faces``: face indices (as in the map file) the fingers may go on
    (None: every face).  Faces lying against the environment, and points
    nearer it than the margin, are never offered (``solver.mechanics.reach``).
    ``margin`` [m] from the edges (None: 2 % of the extent); fingers stay twice the margin apart.  ``executor`` runs the
    global stage's solves; ``progress(solves, budget)`` reports.  Raises
    ``StudyError`` naming ``fingers``, ``budget``, ``margin`` or ``allow_faces``.

    ``along``: the samples of a motion (scenarios of the same object and
    fingers as ``scenario``); a placement's stability is then its least z
    over them (``solver.studies.along``), each placement one of the budget's
    solves, and ``floor`` stops a placement's samples at the first below it
    (its value is then that sample's z), and ``warm`` warm-starts each
    placement's samples from one another (the same z to rounding).  ``seeds``:
    placements (points (k, 3) [m] of the chosen fingers and their face
    indices) solved before the search.  ``clearance`` [m]: every finger stays
    at least this high above the floor (at every sample along a sweep).
    """
    chosen = _check(scenario, fingers, budget)
    m = default_margin(scenario.body) if margin is None else float(margin)
    sweep = (tuple(along), floor, warm) if along else ((), None, False)
    s = _Search(
        scenario, chosen, int(budget), m, allow_faces, seed, executor, progress, along=sweep, clearance=clearance
    )
    if seeds:
        starts = [(np.array(P, dtype=float).reshape(-1, 3), np.array(F, dtype=np.int64)) for P, F in seeds]
        s.evaluate([(P, F) for P, F in starts if s.valid(P)])
    _global(s, max(int(_global_share(s) * budget), 1))
    apart = max(m, 0.05 * scenario.body.extent)
    _local(s)
    if s.left > 0:  # budget left over (the steps got small): more random placements
        s.evaluate(s.random_configs(s.left))
    found = tuple(_distinct(s.ranked(), apart))
    return Placement(scenario, chosen, int(budget), s.solves, found, m, s.plans)


def random_search(
    scenario: Scenario,
    fingers: Sequence[int] | None = None,
    budget: int = 2000,
    allow_faces: Sequence[int] | None = None,
    seed: int = 0,
    *,
    margin: float | None = None,
) -> Placement:
    """Return the yardstick: ``budget`` placements drawn uniformly by area on the allowed faces, the best kept."""
    chosen = _check(scenario, fingers, budget)
    m = default_margin(scenario.body) if margin is None else float(margin)
    s = _Search(scenario, chosen, int(budget), m, allow_faces, seed, None, None)
    s.evaluate(s.random_configs(int(budget)))
    found = tuple(_distinct(s.ranked(), max(m, 0.05 * scenario.body.extent)))
    return Placement(scenario, chosen, int(budget), s.solves, found, m)


__all__ = ["PLACEMENT_FORMAT", "Placed", "Placement", "SurfacePoints", "place", "random_search"]
