"""Sweeps (``graspless-sweep/1``) and their mode schedules (``graspless-schedule/1``).

A sweep is a family of scenarios along one manipulation: a base scenario,
``samples`` samples k = 0 .. K-1 at t_k = k / (K - 1), and ``vary`` keys of
the scenario (dotted form with ``[i]`` for list items, ``pose.rotation.angle_deg``,
``fingers[0].point``) interpolated linearly in t or listed.  ``sweep``
solves every sample with the exhaustive search (every admissible
combination's z, pruned or not: the schedule needs them), then schedules the
modes with the fewest switches (``solver.studies.schedule``).

Each sample is solved on its own, from its own scenario: its result does not
depend on the order of solving nor on the other samples.  The samples go in
chunks to ``solver.studies.executor.Executor`` (``workers=0``: this process).

    sw = read_sweep("assets/sweeps/ex2-tumble.json")
    result = sweep(sw)
    result.to_dict()    # the graspless-schedule/1 file
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from solver.errors import ScenarioError
from solver.exact.warm import WarmStart
from solver.io.plan_file import Choice, PlanStatus
from solver.io.scenario import load_scenario, load_varied, parse_scenario_json, read_scenario_file
from solver.mechanics.model import GraspModel, build_model
from solver.modes import Mode
from solver.planning import plan_model
from solver.studies import schedule as sch
from solver.tolerances import DEFAULT, Tolerances

SWEEP_FORMAT = "graspless-sweep/1"
SCHEDULE_FORMAT = "graspless-schedule/1"
MIN_SAMPLES, MAX_SAMPLES = 2, 10_000
#: Largest number of ``vary`` entries.
MAX_VARY = 32
#: Samples per task handed to the executor.
CHUNK = 16

_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


class SweepError(ScenarioError):
    """A sweep breaks ``graspless-sweep/1``: names the key, the reason and (if any) the sample."""

    def __init__(self, key: str, reason: str, sample: int | None = None) -> None:
        super().__init__(key, reason)
        self.sample = sample
        if sample is not None:
            self.args = (f"{key} at sample {sample}: {reason}",)

    def __str__(self) -> str:
        """Return the message, without the exception's quotes."""
        return str(self.args[0])


# ------------------------------------------------------------------ key paths


def parse_key(key: Any, where: str) -> tuple[str | int, ...]:
    """``"fingers[0].point"`` -> ``("fingers", 0, "point")``; SweepError naming ``where`` if malformed."""
    if not isinstance(key, str) or not key or len(key) > 200:
        raise SweepError(where, f"must be a key in dotted form, got {_brief(key)}")
    out: list[str | int] = []
    for seg in key.split("."):
        m = _SEGMENT.match(seg)
        if m is None:
            raise SweepError(where, f"{key!r} is not a key in dotted form with [i] for list items")
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(out)


def get_path(data: Any, path: Sequence[str | int]) -> Any:
    """Return the value at ``path``; KeyError if it does not exist."""
    cur = data
    for p in path:
        if isinstance(p, int):
            if not isinstance(cur, list) or p >= len(cur):
                raise KeyError(p)
        elif not isinstance(cur, dict) or p not in cur:
            raise KeyError(p)
        cur = cur[p]
    return cur


def set_path(raw: dict[str, Any], read: Mapping[str, Any], path: Sequence[str | int], value: Any) -> None:
    """Set ``value`` at ``path`` of ``raw``; a container missing there is copied from ``read`` (defaults)."""
    cur: Any = raw
    ref: Any = read
    for p in path[:-1]:
        ref = ref[p]
        if isinstance(p, str) and p not in cur:
            cur[p] = copy.deepcopy(ref)
        cur = cur[p]
    cur[path[-1]] = copy.deepcopy(value)


# ------------------------------------------------------------------ the sweep


@dataclass(frozen=True)
class Vary:
    """One varied key: its values at every sample (numbers or lists of numbers)."""

    key: str
    path: tuple[str | int, ...]
    values: tuple[Any, ...]


@dataclass(frozen=True, eq=False)
class Sweep:
    """A checked sweep.  ``base``: the scenario as given; ``read``: as read, defaults filled in."""

    name: str
    base: Mapping[str, Any]
    read: Mapping[str, Any]
    base_dir: Path | None
    samples: int
    vary: tuple[Vary, ...]
    min_stability: float
    min_fraction: float
    data: Mapping[str, Any]

    def t(self, k: int) -> float:
        """Return the path parameter t in [0, 1] of sample ``k``."""
        return k / (self.samples - 1)

    def values(self, k: int) -> dict[str, Any]:
        """Return the varied keys' values at sample k."""
        return {v.key: copy.deepcopy(v.values[k]) for v in self.vary}

    def scenario_data(self, k: int) -> dict[str, Any]:
        """Sample k's scenario dict (the base with the varied values set)."""
        raw = copy.deepcopy(dict(self.base))
        for v in self.vary:
            set_path(raw, self.read, v.path, v.values[k])
        return raw

    def scenario(self, k: int, tol: Tolerances = DEFAULT) -> Any:
        """Sample k's checked ``Scenario``; SweepError naming the vary key and the sample if it is bad."""
        return _load_sample(self, k, self.scenario_data(k), tol)

    def to_dict(self) -> dict[str, Any]:
        """Return the sweep as read: its scenario embedded as read (defaults filled in), so a schedule stands alone."""
        out = copy.deepcopy(dict(self.data))
        out["scenario"] = copy.deepcopy(dict(self.read))
        out["schedule"] = {"min_stability": self.min_stability, "min_fraction": self.min_fraction}
        return out


def _brief(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _load_sample(sw: Sweep, k: int, data: dict[str, Any], tol: Tolerances) -> Any:
    try:
        return load_scenario(data, base_dir=sw.base_dir, tol=tol)
    except ScenarioError as exc:
        raise _sample_error(sw, k, exc) from None


def _sample_error(sw: Sweep, k: int, exc: ScenarioError) -> SweepError:
    j = next((j for j, v in enumerate(sw.vary) if exc.key.startswith(v.key) or v.key.startswith(exc.key)), None)
    if j is None:
        j = 0
    return SweepError(f"vary[{j}]", f"{exc.key} {exc.reason}", sample=k)


def _number(v: Any, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SweepError(key, f"must be a finite number, got {_brief(v)}")
    return float(v)


def _like(value: Any, current: Any, key: str) -> Any:
    """``value`` checked to have the shape of the scenario's ``current`` value (number, or list of numbers)."""
    if isinstance(current, list):
        if not isinstance(value, list) or len(value) != len(current):
            raise SweepError(
                key, f"must be a list of {len(current)} numbers like the scenario's value, got {_brief(value)}"
            )
        return [_number(x, key) for x in value]
    if isinstance(current, bool) or not isinstance(current, (int, float)):
        raise SweepError(key, f"the scenario's value {_brief(current)} is not a number or a list of numbers")
    return _number(value, key)


def _vary_values(entry: Any, j: int, read: Mapping[str, Any], samples: int) -> Vary:
    where = f"vary[{j}]"
    if not isinstance(entry, dict):
        raise SweepError(where, f"must be an object with key and from/to or values, got {_brief(entry)}")
    path = parse_key(entry.get("key"), f"{where}.key")
    key = str(entry["key"])
    try:
        current = get_path(read, path)
    except KeyError:
        raise SweepError(f"{where}.key", f"{key!r} is not a key of the scenario as read") from None
    if "values" in entry:
        vals = entry["values"]
        if not isinstance(vals, list) or len(vals) != samples:
            n = len(vals) if isinstance(vals, list) else _brief(vals)
            raise SweepError(f"{where}.values", f"must list samples = {samples} values, got {n}")
        return Vary(key, path, tuple(_like(v, current, f"{where}.values[{k}]") for k, v in enumerate(vals)))
    if "from" not in entry or "to" not in entry:
        raise SweepError(where, "needs from and to, or values")
    a = _like(entry["from"], current, f"{where}.from")
    b = _like(entry["to"], current, f"{where}.to")
    out = []
    for k in range(samples):
        t = k / (samples - 1)
        if isinstance(a, list):
            out.append([(1.0 - t) * x + t * y for x, y in zip(a, b)])
        else:
            out.append((1.0 - t) * a + t * b)
    return Vary(key, path, tuple(out))


def _base_scenario(value: Any, base_dir: Path | None) -> tuple[dict[str, Any], Path | None]:
    if isinstance(value, dict):
        return copy.deepcopy(value), base_dir
    if isinstance(value, str) and value:
        path = Path(value) if base_dir is None else base_dir / value
        return read_scenario_file(path), path.resolve().parent
    raise SweepError("scenario", f"must be a scenario object or a path, got {_brief(value)}")


def _schedule_options(value: Any) -> tuple[float, float]:
    if value is None:
        value = {}
    if not isinstance(value, dict):
        raise SweepError("schedule", f"must be an object, got {_brief(value)}")
    zmin = _number(value.get("min_stability", 0.0), "schedule.min_stability")
    frac = _number(value.get("min_fraction", 0.8), "schedule.min_fraction")
    if zmin < 0:
        raise SweepError("schedule.min_stability", f"must be 0 or more, got {zmin:g}")
    if not 0.0 <= frac <= 1.0:
        raise SweepError("schedule.min_fraction", f"must be from 0 to 1, got {frac:g}")
    return zmin, frac


def _sweep_data(
    source: str | os.PathLike[str] | Mapping[str, Any], base_dir: str | os.PathLike[str] | None
) -> tuple[dict[str, Any], Path | None]:
    """Read a sweep's JSON object (a copy of a given dict) and the folder its relative paths start from."""
    if isinstance(source, Mapping):
        data: Any = copy.deepcopy(dict(source))
        bdir = Path(base_dir) if base_dir is not None else None
    else:
        p = Path(source)
        try:
            data = parse_scenario_json(p.read_bytes())
        except OSError as exc:
            raise SweepError("file", f"cannot read {str(p)[:200]!r}: {exc.strerror or exc}") from None
        except ScenarioError as exc:
            raise SweepError("file", exc.reason) from None
        bdir = Path(base_dir) if base_dir is not None else p.resolve().parent
    if not isinstance(data, dict):
        raise SweepError("file", "the top level must be a JSON object")
    return data, bdir


def _vary(vary_in: Any, read: dict[str, Any], samples: int) -> tuple[Vary, ...]:
    """Check the ``vary`` entries against the scenario as read: 1 to ``MAX_VARY`` of them, no key twice."""
    if not isinstance(vary_in, list) or not vary_in or len(vary_in) > MAX_VARY:
        raise SweepError("vary", f"must be a list of 1 to {MAX_VARY} entries, got {_brief(vary_in)}")
    vary = tuple(_vary_values(e, j, read, samples) for j, e in enumerate(vary_in))
    keys = [v.key for v in vary]
    for j, v in enumerate(vary):
        if keys.index(v.key) != j:
            raise SweepError(f"vary[{j}].key", f"{v.key!r} is varied twice")
    return vary


def read_sweep(
    source: str | os.PathLike[str] | Mapping[str, Any],
    *,
    base_dir: str | os.PathLike[str] | None = None,
    tol: Tolerances = DEFAULT,
) -> Sweep:
    """Read and check a sweep (a path, or a parsed dict with ``base_dir`` for relative paths).

    Checks the structure, the base scenario and every key and value; each
    sample's scenario is checked when it is solved (``sweep``), before
    anything is written.  Raises ``SweepError`` (a ``ScenarioError``).
    """
    data, bdir = _sweep_data(source, base_dir)
    if data.get("format") != SWEEP_FORMAT:
        raise SweepError("format", f"must be {SWEEP_FORMAT!r}, got {_brief(data.get('format'))}")
    samples = data.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) or not MIN_SAMPLES <= samples <= MAX_SAMPLES:
        raise SweepError("samples", f"must be an integer from {MIN_SAMPLES} to {MAX_SAMPLES}, got {_brief(samples)}")
    try:
        base, sdir = _base_scenario(data.get("scenario"), bdir)
        read = load_scenario(base, base_dir=sdir, tol=tol).to_dict()
    except SweepError:
        raise
    except ScenarioError as exc:
        raise SweepError(f"scenario.{exc.key}", exc.reason) from None
    vary = _vary(data.get("vary"), read, samples)
    zmin, frac = _schedule_options(data.get("schedule"))
    name = data.get("name", "")
    if not isinstance(name, str):
        raise SweepError("name", f"must be text, got {_brief(name)}")
    return Sweep(name, base, read, sdir, samples, vary, zmin, frac, data)


# ------------------------------------------------------------------ solving


@dataclass(frozen=True)
class SampleResult:
    """One sample: its plan's status and best, and every admissible combination (exhaustive search)."""

    index: int
    status: PlanStatus
    best: Choice
    admissible: tuple[Choice, ...]


@dataclass(frozen=True)
class _Invalid:
    index: int
    key: str
    reason: str


def solve_sample(
    scenario: Any,
    index: int = 0,
    tol: Tolerances = DEFAULT,
    warm: WarmStart | None = None,
    model: GraspModel | None = None,
) -> SampleResult:
    """Plan one sample's scenario with the exhaustive search; the admissible combinations in search order.

    Without ``warm`` the result is exactly ``solver.plan(scenario, exhaustive=True)``'s.  ``model``: the
    scenario's ``build_model``, when built already.
    """
    if model is None:
        model = build_model(scenario, tol)
    p = plan_model(scenario, model, exhaustive=True, tol=tol, warm=warm)
    adm = tuple(Choice(c.modes, c.f_com, c.stability) for c in p.combinations if not c.internal_force)
    best = p.best if p.stable else Choice(p.best.modes, p.best.f_com, None)
    return SampleResult(index, p.status, best, adm)


def solve_chunk(item: tuple[list[tuple[int, dict[str, Any]]], str | None, Tolerances, bool]) -> list[Any]:
    """Executor task: solve a chunk of (index, scenario dict); a bad sample comes back as ``_Invalid``.

    With ``warm`` (the item's last entry) one ``WarmStart`` runs along the chunk.
    """
    chunk, base_dir, tol, use_warm = item
    warm = WarmStart() if use_warm else None
    out: list[Any] = []
    for k, data in chunk:
        try:
            scenario = load_scenario(data, base_dir=base_dir, tol=tol)
        except ScenarioError as exc:
            out.append(_Invalid(k, exc.key, exc.reason))
            continue
        out.append(solve_sample(scenario, k, tol, warm))
    return out


def solve_path(item: tuple[list[tuple[int, dict[str, Any]]], str | None, Tolerances, bool, bool]) -> list[Any]:
    """``sweep``'s executor task: ``solve_chunk`` of one sweep's samples, in order along its path.

    The samples share one shape (``Sweep.scenario_data``: the same keys and lists, numbers at the varied
    keys), so once one is read the others are read by ``load_varied``; with the last entry true (every
    varied key a finger's) each model is built from the previous sample's (``build_model(base=...)``).
    Either way each answer is exactly its own scenario's ``solve_sample``.
    """
    chunk, base_dir, tol, use_warm, fingers_only = item
    warm = WarmStart() if use_warm else None
    out: list[Any] = []
    model: GraspModel | None = None
    for k, data in chunk:
        try:
            read = load_scenario if model is None else load_varied
            scenario = read(data, base_dir=base_dir, tol=tol)
        except ScenarioError as exc:
            out.append(_Invalid(k, exc.key, exc.reason))
            continue
        model = build_model(scenario, tol, base=model if fingers_only else None)
        out.append(solve_sample(scenario, k, tol, warm, model))
    return out


@dataclass(frozen=True, eq=False)
class SweepResult:
    """A solved sweep and its schedule (``to_dict()``: the ``graspless-schedule/1`` file).

    ``thresholds[k]``: max(min_stability, min_fraction z*_k), None without a
    stable best.  ``eligible[k]``: indices into ``samples[k].admissible``.
    ``scheduled[k]``: the scheduled combination (None in a gap).
    ``best_switches``: the switches of following the per-sample best
    (within the same stretches), for comparison.
    """

    sweep: Sweep
    samples: tuple[SampleResult, ...]
    thresholds: tuple[float | None, ...]
    eligible: tuple[tuple[int, ...], ...]
    plan: sch.Schedule
    scheduled: tuple[Choice | None, ...]
    best_switches: int

    @property
    def status(self) -> str:
        """``complete`` when every sample is scheduled, else ``gaps``."""
        return "complete" if self.plan.complete else "gaps"

    @property
    def switches(self) -> int:
        """The schedule's mode switches."""
        return self.plan.switches

    def switch_points(self) -> list[int]:
        """Return samples k whose scheduled combination differs from sample k-1's."""
        out = []
        for k in range(1, len(self.scheduled)):
            a, b = self.scheduled[k - 1], self.scheduled[k]
            if a is not None and b is not None and a.modes != b.modes:
                out.append(k)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Write the ``graspless-schedule/1`` file as JSON data."""
        rows = []
        for k, s in enumerate(self.samples):
            sc = self.scheduled[k]
            rows.append(
                {
                    "t": self.sweep.t(k),
                    "values": self.sweep.values(k),
                    "status": s.status.value,
                    "best": s.best.to_dict(),
                    "admissible": [a.to_dict() for a in s.admissible],
                    "threshold": self.thresholds[k],
                    "scheduled": None if sc is None else sc.to_dict(),
                }
            )
        return {
            "format": SCHEDULE_FORMAT,
            "sweep": self.sweep.to_dict(),
            "status": self.status,
            "switches": self.switches,
            "best_switches": self.best_switches,
            "scheduled_stability_sum": self.plan.total_z,
            "stretches": [list(s) for s in self.plan.stretches],
            "samples": rows,
        }

    def to_json(self, indent: int | None = 2) -> str:
        """Write the ``graspless-schedule/1`` file as JSON text (strict JSON)."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)


def _mask(c: Choice) -> tuple[bool, ...]:
    return tuple(m is Mode.FORCE for m in c.modes)


def make_schedule(sw: Sweep, samples: Sequence[SampleResult], tol: Tolerances = DEFAULT) -> SweepResult:
    """Return the schedule of solved samples (in sample order): thresholds, eligible sets, the exact DP."""
    thresholds, eligible, stages = [], [], []
    for s in samples:
        zs = [a.stability for a in s.admissible]
        thr = sch.threshold(s.best.stability, sw.min_stability, sw.min_fraction)
        el = sch.eligible(zs, s.best.stability, sw.min_stability, sw.min_fraction, tol.stable_z)
        thresholds.append(thr)
        eligible.append(tuple(el))
        stages.append([(_mask(s.admissible[i]), float(s.admissible[i].stability or 0.0)) for i in el])
    result = sch.schedule(stages)
    scheduled = tuple(None if c is None else samples[k].admissible[eligible[k][c]] for k, c in enumerate(result.chosen))
    best_masks = [_mask(s.best) if result.chosen[k] is not None else None for k, s in enumerate(samples)]
    return SweepResult(
        sw, tuple(samples), tuple(thresholds), tuple(eligible), result, scheduled, sch.count_switches(best_masks)
    )


def _run_chunks(
    ex: Any,
    items: list[Any],
    samples: int,
    progress: Callable[[int, int], None] | None,
    cancelled: Callable[[], bool] | None,
) -> tuple[list[SampleResult | None], list[_Invalid]]:
    """Solve the chunks ``items`` on the executor ``ex``: each sample's result by index, and the invalid ones."""
    results: list[SampleResult | None] = [None] * samples
    invalid: list[_Invalid] = []
    done = 0
    for outcome in ex.map(solve_path, items):
        if outcome.error is not None:
            raise SweepError("samples", f"a task failed: {outcome.error}")
        for r in outcome.value or []:
            if isinstance(r, _Invalid):
                invalid.append(r)
            else:
                results[r.index] = r
        done += len(items[outcome.index][0])
        if progress is not None:
            progress(done, samples)
        if cancelled is not None and cancelled():
            raise SweepCancelled(f"cancelled after {done} of {samples} samples")
    return results, invalid


def sweep(
    source: Sweep | str | os.PathLike[str] | Mapping[str, Any],
    *,
    executor: Any = None,
    progress: Callable[[int, int], None] | None = None,
    cancelled: Callable[[], bool] | None = None,
    warm: bool = False,
    chunk: int = CHUNK,
    tol: Tolerances = DEFAULT,
) -> SweepResult:
    """Solve every sample of a sweep and schedule its modes (see the module docstring).

    ``executor``: a ``solver.studies.executor.Executor`` (entered), None for
    this process (the same tasks, ``workers=0``).  ``progress(done, total)``
    is called as samples finish.  ``cancelled()`` true stops between chunks
    with ``SweepCancelled``.  Raises ``SweepError`` naming the vary key and
    the first bad sample.

    ``warm``: warm-start the LPs along each chunk of ``chunk`` samples.  The
    stabilities are those of cold solves (to rounding, ~1e-13 relative), but
    where an LP has several optimal commands another f_com may be reported,
    so the default is cold: every sample is then exactly ``solver.plan(...,
    exhaustive=True)`` of its scenario, whatever the order or the chunks.
    """
    from solver.studies.executor import Executor

    sw = source if isinstance(source, Sweep) else read_sweep(source, tol=tol)
    base = None if sw.base_dir is None else str(sw.base_dir)
    if chunk < 1:
        raise ValueError(f"chunk: must be 1 or more, got {chunk}")
    fingers_only = all(v.path[0] == "fingers" for v in sw.vary)
    items = [
        ([(k, sw.scenario_data(k)) for k in range(a, min(a + chunk, sw.samples))], base, tol, warm, fingers_only)
        for a in range(0, sw.samples, chunk)
    ]
    own = executor is None
    ex = Executor(workers=0) if own else executor
    try:
        if own:
            ex.__enter__()
        results, invalid = _run_chunks(ex, items, sw.samples, progress, cancelled)
    finally:
        if own:
            ex.close()
    if invalid:
        bad = min(invalid, key=lambda b: b.index)
        raise _sample_error(sw, bad.index, ScenarioError(bad.key, bad.reason))
    return make_schedule(sw, [r for r in results if r is not None], tol)


class SweepCancelled(Exception):
    """``sweep`` stopped because ``cancelled()`` said so (not an error of the input)."""


def batch_task(data: Mapping[str, Any], base_dir: str | os.PathLike[str]) -> tuple[str, str, float | None]:
    """Solve one sweep file of a batch (``solver.studies.batch``) in this process (a worker's).

    Returns (the schedule file's JSON text, its status, the best stability over the samples or None).
    """
    result = sweep(read_sweep(data, base_dir=base_dir))
    best = [s.best.stability for s in result.samples if s.best.stability is not None]
    return result.to_json() + "\n", result.status, max(best) if best else None
