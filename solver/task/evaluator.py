"""What a task's search spends its plans on, memoised, counted against the budget, on the executor.

Three kinds of evaluation, each remembered by what it depends on (so a
primitive met again in another candidate manipulation costs nothing):

- ``holds``: the least z of a grasp along a primitive's samples
  (``solver.studies.along``), solved until a sample falls below the task's
  least stability;
- ``search``: the placement search along a primitive's samples
  (``solver.studies.placement.place(..., along=...)``), for some fingers with
  the others held;
- ``exhaustive``: every admissible combination of a sample's scenario
  (``solver.studies.sweep.solve_sample``: the schedule needs them all), cold,
  so that the manipulation file's numbers are those ``graspless solve``
  gives.

With ``warm`` the searches' plans are warm-started along each primitive's
samples (the same z to rounding, possibly another of several optimal f_com);
the file's numbers come from the cold exhaustive solves either way.

Every plan counts against ``budget.solves``: past it, ``BudgetSpent``;
``cancelled()`` true, ``TaskCancelled``.  ``progress(plans, budget)`` is
called as plans are solved.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from solver.io.scenario import Scenario, load_scenario
from solver.studies.along import Along, solve_along
from solver.studies.executor import Executor
from solver.studies.placement import Placement, place
from solver.studies.stability_map import PointResult
from solver.studies.surface_points import StudyError
from solver.studies.sweep import CHUNK, SampleResult, solve_chunk
from solver.task.samples import Grasp, finger_entries, key_of
from solver.task.task_file import Task
from solver.tolerances import DEFAULT, Tolerances


class BudgetSpent(Exception):
    """The search has solved ``budget.solves`` plans."""


class TaskCancelled(Exception):
    """``plan_task`` stopped because ``cancelled()`` said so (not an error of the input)."""


@dataclass(frozen=True, eq=False)
class Family:
    """A primitive's samples as the planner solves them, and their keys.

    The scenario dicts (``samples.solved_data``) carry the task scenario's own fingers, standing in for a
    grasp's.
    """

    data: tuple[dict[str, Any], ...]
    keys: tuple[str, ...]

    @property
    def key(self) -> tuple[str, ...]:
        """The family's key: its samples' keys."""
        return self.keys


def family(datas: Sequence[dict[str, Any]]) -> Family:
    """Return the family of these solved scenario dicts (identical samples kept once: their plans are the same)."""
    seen: dict[str, dict[str, Any]] = {}
    for d in datas:
        seen.setdefault(key_of(d), d)
    return Family(tuple(seen.values()), tuple(seen.keys()))


class Evaluator:
    """The task's memo of plans, its count of them against the budget, and the executor they run on."""

    def __init__(
        self,
        task: Task,
        executor: Executor | None,
        progress: Callable[[int, int], None] | None = None,
        cancelled: Callable[[], bool] | None = None,
        tol: Tolerances = DEFAULT,
        warm: bool = False,
    ) -> None:
        self.task, self.tol, self.warm = task, tol, warm
        self.executor = executor if executor is not None else Executor(workers=0)
        self.progress, self.cancelled = progress, cancelled
        self.plans = 0
        self.limit = task.budget.solves
        self.base_dir = None if task.scenario.base_dir is None else str(task.scenario.base_dir)
        self._scenarios: dict[str, Scenario] = {}
        self._holds: dict[tuple[Any, ...], PointResult] = {}
        self._searches: dict[tuple[Any, ...], Placement] = {}
        self._exhaustive: dict[str, SampleResult] = {}

    # ------------------------------------------------------------ accounting

    def tick(self, plans: int) -> None:
        """Count ``plans`` solved; report; stop when cancelled or past the budget."""
        self.plans += plans
        self.check()

    def check(self) -> None:
        """Report the plans so far; ``TaskCancelled`` when cancelled, ``BudgetSpent`` past the budget."""
        if self.progress is not None:
            self.progress(min(self.plans, self.limit), self.limit)
        if self.cancelled is not None and self.cancelled():
            raise TaskCancelled(f"cancelled after {self.plans} plans")
        if self.plans >= self.limit:
            raise BudgetSpent(f"{self.plans} plans solved, the budget is {self.limit}")

    @property
    def left(self) -> int:
        """Plans left in the budget."""
        return max(self.limit - self.plans, 0)

    # ------------------------------------------------------------ evaluations

    def scenario(self, data: dict[str, Any]) -> Scenario:
        """Return the scenario of a solved dict, read once."""
        key = key_of(data)
        if key not in self._scenarios:
            self._scenarios[key] = load_scenario(data, base_dir=self.base_dir, tol=self.tol)
        return self._scenarios[key]

    def holds(self, grasp: Grasp, fam: Family) -> PointResult:
        """Return the least z of the family's samples with the fingers as in ``grasp``.

        The samples are solved until one falls below the task's least stability.
        """
        key = (fam.key, grasp.key())
        if key not in self._holds:
            samples = [self.scenario(d) for d in fam.data]
            fingers = tuple(range(grasp.n))
            how = Along(floor=self.floor, warm=self.warm)
            (r,) = solve_along(
                samples, fingers, grasp.points[None, :, :], grasp.normals[None, :, :], how, executor=self.executor
            )
            self._holds[key] = r
            self.tick(r.solves)
        return self._holds[key]

    def remember(self, fam: Family, grasp: Grasp, result: PointResult) -> None:
        """Keep a search's least z of ``grasp`` along ``fam`` (exact where at or above the floor) for ``holds``."""
        if result.stability is not None and result.stability >= self.floor:
            self._holds.setdefault((fam.key, grasp.key()), result)

    @property
    def floor(self) -> float:
        """The least stability a sample must keep (a stable one: above ``stable_z`` at least)."""
        return max(self.task.min_stability, self.tol.stable_z)

    def search(
        self,
        fam: Family,
        grasp: Grasp,
        move: tuple[int, ...],
        faces: Sequence[int],
        seeds: Sequence[Grasp] = (),
    ) -> Placement:
        """Search placements of fingers ``move`` along the family's samples, on ``faces``.

        The other fingers stay where ``grasp`` has them; ``seeds`` are solved first.
        """
        held = [i for i in range(grasp.n) if i not in move]
        key = (fam.key, move, tuple(faces), tuple(np.round(grasp.points[held], 12).ravel().tolist()))
        if key in self._searches:
            return self._searches[key]
        fingers = finger_entries(self.task.scenario.data["fingers"], grasp, range(grasp.n))
        samples = [self.scenario({**d, "fingers": fingers}) for d in fam.data]
        start = self.plans

        def report(done: int, _total: int) -> None:
            if self.progress is not None:
                self.progress(min(start + done, self.limit), self.limit)
            if self.cancelled is not None and self.cancelled():
                raise TaskCancelled(f"cancelled after {start + done} plans")

        try:
            result = self._place(samples, move, faces, seeds, report)
        except StudyError:  # no room on those faces for the margin or the clearance: nothing to find
            result = Placement(samples[0], move, 0, 0, (), self.task.margin or 0.0)
        self._searches[key] = result
        self.tick(result.plans)
        return result

    def _place(
        self,
        samples: list[Scenario],
        move: tuple[int, ...],
        faces: Sequence[int],
        seeds: Sequence[Grasp],
        report: Callable[[int, int], None],
    ) -> Placement:
        budget = max(1, min(self.task.budget.placements, self.left))
        return place(
            samples[0],
            list(move),
            budget,
            list(faces),
            self.task.seed,
            margin=self.task.margin,
            executor=self.executor,
            progress=report,
            along=samples,
            floor=self.floor,
            seeds=[(s.points[list(move)], [s.faces[i] for i in move]) for s in seeds],
            warm=self.warm,
            clearance=self.task.clearance,
        )

    def exhaustive(self, datas: Sequence[dict[str, Any]]) -> list[SampleResult]:
        """Every admissible combination of each scenario dict (cold, exhaustive), memoised by the dict."""
        keys = [key_of(d) for d in datas]
        todo: dict[str, dict[str, Any]] = {}
        for k, d in zip(keys, datas, strict=True):
            if k not in self._exhaustive:
                todo.setdefault(k, d)
        if todo:
            items = list(todo.items())
            chunks = [
                ([(j, d) for j, (_k, d) in enumerate(items[a : a + CHUNK], start=a)], self.base_dir, self.tol, False)
                for a in range(0, len(items), CHUNK)
            ]
            for o in self.executor.map(solve_chunk, chunks):
                if o.error is not None or o.value is None:
                    raise RuntimeError(f"a chunk of the manipulation's samples failed: {o.error}")
                for r in o.value:
                    if not isinstance(r, SampleResult):
                        raise RuntimeError(f"a sample's scenario is not valid: {r.key}: {r.reason}")
                    self._exhaustive[items[r.index][0]] = r
            self.tick(len(todo))
        return [self._exhaustive[k] for k in keys]


__all__ = ["BudgetSpent", "Evaluator", "Family", "TaskCancelled", "family"]
