"""Candidate manipulations: the sequences of primitives that take the object from the start to the goal.

Kinematics decide a candidate before any plan is solved.  A candidate is a
path of tumbles over the stable resting faces from the start's face to the
goal's (``tumble_paths``), with at most one pivot (when the yaw the tumbles
leave is off the goal's by more than the tolerance) and at most one slide
(when the position is), each at any place in the sequence:

- tumbles and pivots set the face and the yaw; the yaw a pivot adds carries
  through the tumbles after it, so one pivot anywhere fixes the yaw;
- the displacement a tumble or pivot makes does not depend on where the
  object stands, so one slide anywhere fixes the position, by the same
  vector wherever it goes (its direction in the object frame, and so its
  plans, differ from place to place);
- every sample keeps the object inside the working area.

``candidates`` yields them by their number of primitives (the least cost
they can have), then fewer tumbles, then in a fixed order; the search
(``solver.task.search``) plans them in that order.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from solver.task.floor import Pose, resting_faces, rotation_of
from solver.task.primitives import Primitive, pivot, slide, tumble
from solver.task.rotations import angle_between, wrap
from solver.task.task_file import Task, inside_area

#: A primitive to chain: ("tumble", edge index), ("pivot", (vertex index, angle [rad])), ("slide", (x, y) [m]).
Spec = tuple[str, Any]


@dataclass(frozen=True)
class Candidate:
    """A sequence of primitives from the start to the goal, and the tumble path it follows (edge indices)."""

    primitives: tuple[Primitive, ...]
    path: tuple[int, ...]

    @property
    def count(self) -> int:
        """Its number of primitives."""
        return len(self.primitives)


@dataclass
class Census:
    """What the kinematics allowed, for the reason when nothing is planned."""

    paths: int = 0
    yaw_off: list[float] = field(default_factory=list)
    slide_off: list[float] = field(default_factory=list)
    outside: int = 0
    built: int = 0
    #: The primitives built so far, by (start pose, spec): candidates share their prefixes.
    cache: dict[tuple[Pose, str, Any], Primitive] = field(default_factory=dict)


def _distances(task: Task) -> dict[int, int]:
    """Tumbles from each stable face to the goal's face (faces that cannot reach it are left out)."""
    faces = resting_faces(task.body)
    dist = {task.goal.face: 0}
    frontier, d = {task.goal.face}, 0
    while frontier:
        d += 1
        frontier = {
            f.index for f in faces if f.index not in dist and f.stable and any(e.to_face in frontier for e in f.edges)
        }
        dist.update({f: d for f in frontier})
    return dist


def tumble_paths(task: Task, depth: int) -> list[tuple[int, ...]]:
    """Return every sequence of exactly ``depth`` tumbles from the start's face to the goal's.

    Each is a tuple of edge indices, face by face, over stable faces, in a fixed order.
    """
    if "tumble" not in task.primitives:
        return [()] if depth == 0 and task.start.face == task.goal.face else []
    faces = resting_faces(task.body)
    dist = _distances(task)
    out: list[tuple[int, ...]] = []

    def walk(face: int, path: tuple[int, ...]) -> None:
        left = depth - len(path)
        if left == 0:
            if face == task.goal.face:
                out.append(path)
            return
        for k, e in enumerate(faces[face].edges):
            if e.to_face is not None and dist.get(e.to_face, math.inf) <= left - 1:
                walk(e.to_face, (*path, k))

    if dist.get(task.start.face, math.inf) <= depth:
        walk(task.start.face, ())
    return out


def _chain(task: Task, specs: list[Spec], cache: dict[tuple[Pose, str, Any], Primitive]) -> list[Primitive]:
    """Build the primitives of ``specs`` one after the other from the start."""
    pose, out = task.start, []
    for kind, arg in specs:
        key = (pose, kind, arg)
        if key in cache:
            out.append(cache[key])
            pose = cache[key].end
            continue
        if kind == "tumble":
            p = tumble(task.body, pose, int(arg), task.step)
        elif kind == "pivot":
            p = pivot(task.body, pose, int(arg[0]), float(arg[1]), task.step)
        else:
            p = slide(task.body, pose, (float(arg[0]), float(arg[1])))
        cache[key] = p
        out.append(p)
        pose = p.end
    return out


def _end(task: Task, prims: list[Primitive]) -> Pose:
    return prims[-1].end if prims else task.start


def _yaw_fix(task: Task, path: tuple[int, ...], census: Census) -> float | None:
    """Return the pivot angle the path needs (None: none, within the angle tolerance)."""
    end = _end(task, _chain(task, [("tumble", k) for k in path], census.cache))
    if angle_between(rotation_of(task.body, end), task.goal_rotation) <= task.angle_tolerance:
        return None
    return wrap(task.goal.yaw - end.yaw)


def _with_slide(task: Task, specs: list[Spec], census: Census) -> Iterator[list[Primitive]]:
    """Return the sequence of ``specs``, and with a slide fixing the position at each place, when one is needed."""
    bare = _chain(task, specs, census.cache)
    d = np.array(task.goal.position) - np.array(_end(task, bare).position)
    if float(np.linalg.norm(d)) <= task.position_tolerance:
        yield bare
        return
    if "slide" not in task.primitives:
        census.slide_off.append(float(np.linalg.norm(d)))
        return
    vector = (float(d[0]), float(d[1]))
    for slot in reversed(range(len(specs) + 1)):  # the slide last first: a grasp for the rest often holds it
        yield _chain(task, [*specs[:slot], ("slide", vector), *specs[slot:]], census.cache)


def _pivots(task: Task, path: tuple[int, ...], census: Census) -> Iterator[list[Spec]]:
    """Return the path's specs, with a pivot at each place and about each vertex of that face when one is needed."""
    specs: list[Spec] = [("tumble", k) for k in path]
    angle = _yaw_fix(task, path, census)
    if angle is None:
        yield specs
        return
    if "pivot" not in task.primitives:
        census.yaw_off.append(abs(angle))
        return
    faces = resting_faces(task.body)
    chain = _chain(task, specs, census.cache)
    poses = [p.start for p in chain] + [_end(task, chain)]
    for slot, pose in enumerate(poses):
        for vertex in range(len(faces[pose.face].vertices)):
            yield [*specs[:slot], ("pivot", (vertex, angle)), *specs[slot:]]


def _inside(task: Task, prims: list[Primitive]) -> bool:
    return all(inside_area(task, s.rotation, s.position) for p in prims for s in p.samples)


def candidates(task: Task, census: Census | None = None) -> Iterator[Candidate]:
    """Every candidate of at most ``budget.primitives`` primitives, fewest primitives first."""
    census = census if census is not None else Census()
    limit = task.budget.primitives
    by_count: dict[int, list[Candidate]] = {}
    for depth in range(limit + 1):
        for path in tumble_paths(task, depth):
            census.paths += 1
            for specs in _pivots(task, path, census):
                for prims in _with_slide(task, specs, census):
                    if len(prims) > limit or not prims:
                        continue
                    if not _inside(task, prims):
                        census.outside += 1
                        continue
                    census.built += 1
                    by_count.setdefault(len(prims), []).append(Candidate(tuple(prims), path))
        ready = [c for c in sorted(by_count) if c <= depth]
        for count in ready:
            yield from by_count.pop(count)
    for count in sorted(by_count):
        yield from by_count.pop(count)


__all__ = ["Candidate", "Census", "candidates", "tumble_paths"]
