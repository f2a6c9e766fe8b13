"""Batch studies: many scenario and sweep files solved on the executor, one result file each.

``graspless batch INPUT... -o OUTDIR`` (``app/cli/batch.py``) is::

    inputs = collect_inputs(["studies/"], outdir=Path("out"))
    with Executor(workers=2) as ex:
        report = run_batch(inputs, Path("out"), ex)

- ``collect_inputs``: files given by name, and the ``*.json`` files under
  directories (recursively, hidden ones and the output folder left out). A
  file's ``format`` says its kind: ``graspless-scenario/1`` (kind
  ``scenario``, result ``NAME.plan.json``) or ``graspless-sweep/1`` (kind
  ``sweep``, result ``NAME.schedule.json``). Under a directory, files of the
  studies' result formats (plans, schedules, maps, placements) are passed
  over; anything else that is not an input becomes an error line. NAME is the
  file name without ``.json``, for files under a directory its path relative
  to that directory (``sub/ex1-pinch``, the result ``OUTDIR/sub/ex1-pinch.plan.json``).
- ``run_batch``: each input is one task (``solve_task``, a module-level
  function of a picklable ``BatchTask``: the parsed file and its folder, so a
  worker needs no access to the input files, only to mesh files). The
  client writes each result atomically as it arrives, then
  ``OUTDIR/summary.jsonl``: one line per input, in input order (see
  ``summary_line``). An input whose result is newer than the input (and its
  mesh or sweep scenario file) is skipped unless ``force``. A bad input is an
  error line, never the end of the batch.
"""

from __future__ import annotations

import importlib
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from solver.errors import GrasplessError, ScenarioError
from solver.io.atomic import atomic_write
from solver.io.scenario import FORMAT, load_scenario, read_scenario_file
from solver.studies.executor import Executor

SWEEP_FORMAT = "graspless-sweep/1"
SCENARIO, SWEEP, UNKNOWN = "scenario", "sweep", "unknown"
#: The result file of each kind of input: ``NAME.<suffix>.json``.
RESULT_SUFFIX = {SCENARIO: "plan", SWEEP: "schedule"}
SUMMARY_NAME = "summary.jsonl"
#: Formats of files that a directory walk passes over: the studies' results, not inputs.
RESULT_FORMATS = ("graspless-plan/", "graspless-schedule/", "graspless-map/", "graspless-placement/")


class SweepsUnsupported(GrasplessError):
    """A sweep file in a build without ``solver.studies.sweep`` (or without its batch hook)."""


@dataclass(frozen=True)
class BatchInput:
    """One input of a batch: its file, NAME, kind, and an error found while reading it (or None)."""

    path: Path
    name: str
    kind: str
    error: str | None = None
    data: Mapping[str, Any] | None = field(default=None, repr=False, compare=False)

    def result_path(self, outdir: Path) -> Path:
        """``OUTDIR/NAME.plan.json`` or ``OUTDIR/NAME.schedule.json``."""
        return outdir / f"{self.name}.{RESULT_SUFFIX.get(self.kind, 'result')}.json"


@dataclass(frozen=True)
class BatchTask:
    """What travels to a worker: the parsed input file and the folder its relative paths start from."""

    name: str
    kind: str
    data: Mapping[str, Any]
    base_dir: str


@dataclass(frozen=True)
class TaskResult:
    """A solved input: the result file's text, its status, and the best stability (None if none / unbounded)."""

    text: str
    status: str
    best_stability: float | None


@dataclass(frozen=True)
class BatchReport:
    """What ``run_batch`` did: the summary lines (input order) and the counts."""

    lines: tuple[dict[str, Any], ...]
    solved: int
    skipped: int
    failed: int
    summary_path: Path


def _finite(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and math.isfinite(x) else None


def solve_task(task: BatchTask) -> TaskResult:
    """Solve one input (runs on a worker): a scenario's plan, or a sweep's schedule."""
    if task.kind == SCENARIO:
        from solver.planning import plan

        p = plan(load_scenario(task.data, base_dir=task.base_dir))
        return TaskResult(p.to_json() + "\n", p.status.value, _finite(p.best.stability))
    if task.kind == SWEEP:
        return run_sweep(task.data, Path(task.base_dir))
    raise ScenarioError("format", f"must be {FORMAT!r} or {SWEEP_FORMAT!r}, got {task.data.get('format')!r}")


def run_sweep(data: Mapping[str, Any], base_dir: Path) -> TaskResult:
    """Solve a sweep file's schedule, through the sweep module's hook.

    The hook (for the lead to wire): ``solver.studies.sweep.batch_task(data,
    base_dir) -> (schedule JSON text, status, best stability or None)``, run
    in the worker's process. Without the module or the hook: ``SweepsUnsupported``
    (an error line in the summary).
    """
    try:
        sweep = importlib.import_module("solver.studies.sweep")
    except ModuleNotFoundError as exc:
        if exc.name != "solver.studies.sweep":
            raise
        raise SweepsUnsupported("sweeps not supported in this build (no solver.studies.sweep)") from None
    hook = getattr(sweep, "batch_task", None)
    if hook is None:
        raise SweepsUnsupported("sweeps not supported in this build (solver.studies.sweep has no batch_task)")
    text, status, best = hook(data, base_dir)
    return TaskResult(str(text), str(status), _finite(best))


def _stem(name: str) -> str:
    return name[: -len(".json")] if name.endswith(".json") else name


def _resolved(path: Path) -> Path:
    """``path`` resolved; a loop of symbolic links (which ``resolve`` refuses) as it is, made absolute."""
    try:
        return path.resolve()
    except (OSError, RuntimeError):
        return path.absolute()


def _inside(path: Path, folder: Path) -> bool:
    try:
        _resolved(path).relative_to(_resolved(folder))
        return True
    except ValueError:
        return False


def _walk(folder: Path, outdir: Path | None) -> list[tuple[Path, str]]:
    """Return the ``*.json`` entries under ``folder`` with their NAMEs, sorted; hidden ones and ``outdir``'s left out.

    Every entry that is not a directory is an input, whatever it is: a FIFO, a
    device, a dangling link or a loop of links gets its line in the summary
    (the reader refuses it by what it is), never a silent skip.
    """
    found = []
    for f in sorted(folder.rglob("*.json")):
        rel = f.relative_to(folder)
        if any(part.startswith(".") for part in rel.parts) or f.is_dir():
            continue
        if outdir is not None and _inside(f, outdir):
            continue
        found.append((f, _stem(rel.as_posix())))
    return found


def _classify(path: Path, name: str, explicit: bool) -> BatchInput | None:
    """Return the input of one file, or None for a result file met under a directory."""
    try:
        data = read_scenario_file(path)
    except ScenarioError as exc:
        return BatchInput(path, name, UNKNOWN, f"{type(exc).__name__}: {exc}")
    fmt = data.get("format")
    if fmt == FORMAT:
        return BatchInput(path, name, SCENARIO, data=data)
    if fmt == SWEEP_FORMAT:
        return BatchInput(path, name, SWEEP, data=data)
    if not explicit and isinstance(fmt, str) and fmt.startswith(RESULT_FORMATS):
        return None
    return BatchInput(
        path, name, UNKNOWN, f"ScenarioError: format: must be {FORMAT!r} or {SWEEP_FORMAT!r}, got {fmt!r}"
    )


def collect_inputs(paths: Iterable[str | Path], outdir: Path | None = None) -> list[BatchInput]:
    """Return the inputs of a batch, in the order given (directories: sorted paths).

    A path that does not exist or cannot be read is an input with an error. A
    file met twice (by name and in a directory) counts once; two different
    files with one NAME: the second is an error naming the first.
    """
    found: list[tuple[Path, str, bool]] = []
    for p in map(Path, paths):
        if p.is_dir():
            found += [(f, name, False) for f, name in _walk(p, outdir)]
        else:
            found.append((p, _stem(p.name), True))
    seen_files: set[Path] = set()
    names: dict[str, Path] = {}
    out: list[BatchInput] = []
    for f, name, explicit in found:
        key = _resolved(f)
        if key in seen_files:
            continue
        seen_files.add(key)
        inp = _classify(f, name, explicit)
        if inp is None:
            continue
        if name in names:
            inp = BatchInput(
                f,
                name,
                inp.kind,
                f"name: {name!r} is also the NAME of {str(names[name])!r}; their results would overwrite each other",
            )
        else:
            names[name] = f
        out.append(inp)
    return out


def _dependencies(inp: BatchInput) -> list[Path]:
    """Return the files a result depends on: the input, its mesh file, a sweep's scenario file (and its mesh)."""
    deps = [inp.path]
    data: Any = inp.data or {}
    base = inp.path.parent
    if inp.kind == SWEEP and isinstance(data.get("scenario"), str):
        scenario_file = base / data["scenario"]
        deps.append(scenario_file)
        try:
            data, base = read_scenario_file(scenario_file), scenario_file.parent
        except ScenarioError:
            return deps
    shape = data.get("object", {}).get("shape", {}) if isinstance(data.get("object"), Mapping) else {}
    if isinstance(shape, Mapping) and isinstance(shape.get("mesh"), str):
        deps.append(base / shape["mesh"])
    return deps


def _best_of(result: Mapping[str, Any]) -> float | None:
    """Return the best stability recorded in a plan file or a schedule file (the largest over its samples)."""
    best = result.get("best")
    if isinstance(best, Mapping):
        return _finite(best.get("stability"))
    values = [
        _finite(s.get("best", {}).get("stability"))
        for s in result.get("samples", [])
        if isinstance(s, Mapping) and isinstance(s.get("best"), Mapping)
    ]
    finite = [v for v in values if v is not None]
    return max(finite) if finite else None


def summary_line(
    inp: BatchInput,
    status: str,
    best: float | None,
    seconds: float | None,
    worker: str,
    error: str | None,
    outdir: Path,
    skipped: bool = False,
) -> dict[str, Any]:
    """One line of ``summary.jsonl``.

    Keys: ``name`` (NAME), ``input`` (the file as given), ``kind``
    (``scenario``, ``sweep``, ``unknown``), ``status`` (the plan's or
    schedule's status, ``error`` for a failed input), ``best_stability``
    (None when there is none), ``seconds`` (solve time on the worker),
    ``worker`` (its address, ``local`` in this process), ``error`` (the
    message, or None), ``result`` (the result file relative to OUTDIR, or
    None), ``skipped`` (true: up to date from an earlier run).
    """
    result = inp.result_path(outdir).relative_to(outdir).as_posix() if error is None else None
    return {
        "name": inp.name,
        "input": str(inp.path),
        "kind": inp.kind,
        "status": status,
        "best_stability": best,
        "seconds": seconds,
        "worker": worker,
        "error": error,
        "result": result,
        "skipped": skipped,
    }


def _read_summary(path: Path) -> dict[str, dict[str, Any]]:
    """Return an earlier run's summary lines by NAME (unreadable lines are left out)."""
    lines: dict[str, dict[str, Any]] = {}
    try:
        text = path.read_text()
    except OSError:
        return lines
    for raw in text.splitlines():
        try:
            line = json.loads(raw)
        except ValueError:
            continue
        if isinstance(line, dict) and isinstance(line.get("name"), str):
            lines[line["name"]] = line
    return lines


def _up_to_date(inp: BatchInput, outdir: Path, previous: Mapping[str, dict[str, Any]]) -> dict[str, Any] | None:
    """Return the summary line of an input whose result is newer than all it depends on (None: solve it)."""
    target = inp.result_path(outdir)
    try:
        made = target.stat().st_mtime_ns
        if any(dep.stat().st_mtime_ns >= made for dep in _dependencies(inp) if dep.exists()):
            return None
        result = json.loads(target.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(result, dict) or not isinstance(result.get("status"), str):
        return None
    old = previous.get(inp.name, {})
    seconds, worker = old.get("seconds"), old.get("worker", "")
    return summary_line(inp, result["status"], _best_of(result), seconds, worker, None, outdir, skipped=True)


def run_batch(
    inputs: Sequence[BatchInput],
    outdir: Path,
    executor: Executor,
    *,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    chunk_size: int | None = None,
    on_ready: Callable[[int], None] | None = None,
) -> BatchReport:
    """Solve ``inputs`` on ``executor``; write each result and ``OUTDIR/summary.jsonl`` atomically.

    ``on_ready(n)`` is called with the number of inputs to solve, before the
    first is sent (the CLI sizes its progress bar with it); ``progress`` and
    ``chunk_size`` go to ``Executor.map`` (``None``: its automatic size, or 1
    when there are sweeps among the inputs). The summary is written even when
    the run is interrupted (with the lines of what finished).
    """
    outdir.mkdir(parents=True, exist_ok=True)
    previous = _read_summary(outdir / SUMMARY_NAME)
    lines: dict[int, dict[str, Any]] = {}
    todo: list[int] = []
    skipped = 0
    for k, inp in enumerate(inputs):
        old = None if force or inp.error is not None else _up_to_date(inp, outdir, previous)
        if inp.error is not None:
            lines[k] = summary_line(inp, "error", None, None, "", inp.error, outdir)
        elif old is not None:
            lines[k], skipped = old, skipped + 1
        else:
            todo.append(k)
    tasks = [
        BatchTask(inputs[k].name, inputs[k].kind, inputs[k].data or {}, str(inputs[k].path.parent.resolve()))
        for k in todo
    ]
    if chunk_size is None and any(t.kind == SWEEP for t in tasks):
        chunk_size = 1  # a sweep is many plans: chunks of them would spoil the balance
    if on_ready is not None:
        on_ready(len(tasks))
    try:
        for o in executor.map(solve_task, tasks, progress=progress, chunk_size=chunk_size):
            k = todo[o.index]
            lines[k] = _record(inputs[k], outdir, o.value, o.error, o.seconds, o.worker)
    finally:
        ordered = tuple(lines[k] for k in sorted(lines))
        atomic_write(outdir / SUMMARY_NAME, "".join(json.dumps(line, allow_nan=False) + "\n" for line in ordered))
    failed = sum(1 for line in ordered if line["error"] is not None)
    return BatchReport(ordered, len(ordered) - failed - skipped, skipped, failed, outdir / SUMMARY_NAME)


def _record(
    inp: BatchInput, outdir: Path, value: TaskResult | None, error: str | None, seconds: float, worker: str
) -> dict[str, Any]:
    """Write one solved input's result (or remove a stale one of a failed input); its summary line."""
    target = inp.result_path(outdir)
    if value is not None:
        try:
            atomic_write(target, value.text)
            return summary_line(inp, value.status, value.best_stability, seconds, worker, None, outdir)
        except OSError as exc:
            error = f"{type(exc).__name__}: cannot write {target}: {exc.strerror or exc}"
    target.unlink(missing_ok=True)  # the input changed and fails now: its old result would mislead
    return summary_line(inp, "error", None, seconds, worker, error or "no result", outdir)
