"""Manipulation tasks for the tests: the example tasks planned once per test session, and the independent
re-solve check every returned manipulation must pass.

``planned(name)`` plans ``assets/tasks/NAME.json`` (or one of the extra tasks here) once and keeps it;
``resolve_problems(doc)`` re-solves every sample of a manipulation file with ``solver.plan`` (exhaustive, as
``graspless solve --exhaustive`` does) from what the file says alone, and lists what does not hold.
"""

from __future__ import annotations

import copy
import functools
import json
import math
from typing import Any

import numpy as np

import solver
from solver.io.scenario import rotation_matrix
from tests.helpers import ROOT

TASKS = ROOT / "assets" / "tasks"


def ex2_box(mass: float = 1.0, mu: float = 0.5, floor_mu: float = 0.2) -> dict[str, Any]:
    """The paper's Example 2 cuboid (1 x 1 x 2) standing on its end, pinched by two fingers."""
    return {
        "format": "graspless-scenario/1",
        "object": {"shape": {"box": [1, 1, 2]}, "mass": mass},
        "environment": {"floor": {"mu": floor_mu}},
        "finger_defaults": {"mu": mu, "f_max": 10.0},
        "fingers": [{"point": [0, 0.5, 0.5]}, {"point": [0, -0.5, 0.5]}],
    }


def onto_next_face(scenario: dict[str, Any], **extra: Any) -> dict[str, Any]:
    """A task: the standing cuboid tumbled onto its +x face (where a tumble alone leaves it)."""
    task = {
        "format": "graspless-task/1",
        "name": "onto the next face",
        "scenario": scenario,
        "start": {"face": 2, "yaw_deg": 0, "position": [0, 0]},
        "goal": {"face": 5, "yaw_deg": 0, "position": [1.5, 0]},
        "min_stability": 0.2,
        "budget": {"placements": 60},
    }
    task.update(copy.deepcopy(extra))
    return task


def leaning_prism() -> dict[str, Any]:
    """A parallelepiped leaning so far that it cannot stand on its base (its centre of mass is not over it)."""
    base = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    top = [[x + 2.0, y, 3.0] for x, y, _z in base]
    faces = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4]]
    faces += [[1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]
    return {
        "format": "graspless-scenario/1",
        "object": {"shape": {"vertices": base + top, "faces": faces}},
        "environment": {"floor": {"mu": 0.5}},
        "fingers": [{"point": [1.5, 0.0, 1.5]}],
    }


#: Tasks that are no asset file: the cuboid too heavy for the fingers' f_max, and too slippery.
EXTRA = {
    "too-heavy": onto_next_face(ex2_box(mass=30.0)),
    "too-slippery": onto_next_face(ex2_box(mu=0.0, floor_mu=0.05)),
}


@functools.cache
def planned(name: str) -> solver.Manipulation:
    """The manipulation of a task: ``assets/tasks/NAME.json`` or ``EXTRA[name]``, planned once per session."""
    if name in EXTRA:
        return solver.plan_task(solver.read_task(EXTRA[name]))
    return solver.plan_task(solver.read_task(TASKS / f"{name}.json"))


def document(name: str) -> dict[str, Any]:
    """The manipulation file of a planned task, as JSON data (written and read back)."""
    out: dict[str, Any] = json.loads(planned(name).to_json())
    return out


def resolve_problems(doc: dict[str, Any], rel: float = 1e-9) -> list[str]:
    """What does not hold when every sample of a manipulation file is re-solved from the file alone.

    Each sample's inline scenario, solved exhaustively, must give the sample's modes the sample's
    stability (to ``rel``), at least the task's ``min_stability``; its fingers must be the scenario's.
    """
    floor = float(doc["task_file"].get("min_stability", 0.0))
    problems = []
    for k, step in enumerate(doc["steps"]):
        for j, s in enumerate(step["samples"]):
            where = f"step {k} ({step['kind']}) sample {j}"
            p = solver.plan(solver.load_scenario(s["scenario"]), exhaustive=True)
            modes = [solver.Mode(m) for m in s["modes"]]
            found = [c for c in p.combinations if list(c.modes) == modes]
            if len(found) != 1 or found[0].stability is None:
                problems.append(f"{where}: the modes {s['modes']} have no stability when re-solved")
                continue
            z = found[0].stability
            if not math.isclose(z, s["stability"], rel_tol=rel):
                problems.append(f"{where}: re-solved z = {z!r}, the file says {s['stability']!r}")
            if z < floor * (1 - rel):
                problems.append(f"{where}: z = {z:.6g} below min_stability {floor:g}")
            if len(s["scenario"]["fingers"]) != len(s["fingers"]):
                problems.append(f"{where}: {len(s['fingers'])} finger ids for {len(s['scenario']['fingers'])} fingers")
    return problems


def rotation(sample: dict[str, Any]) -> np.ndarray:
    """(3, 3) the rotation of a sample's scenario."""
    r = sample["scenario"]["pose"]["rotation"]
    return np.asarray(rotation_matrix(np.array(r["axis"], dtype=float), float(r["angle_deg"])))


def angle(A: np.ndarray, B: np.ndarray) -> float:
    """The angle [rad] between two rotations."""
    return math.acos(min(1.0, max(-1.0, (float(np.trace(A.T @ B)) - 1.0) / 2.0)))
