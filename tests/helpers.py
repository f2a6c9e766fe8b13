"""Shared test helpers: scenario builders, the strict tolerances, the long-tests switch, waiting on a
condition."""

from __future__ import annotations

import asyncio
import copy
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import solver

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "assets" / "scenarios"
STRICT = solver.DEFAULT.with_(strict=True)
#: ``GRASPLESS_LONG_TESTS=1``: the long hunts run (tests marked ``long``), and the tests that shrink by
#: default (the planner's fuzzing, the many-browsers test) run at their full size.
LONG_TESTS = os.environ.get("GRASPLESS_LONG_TESTS", "") not in ("", "0")


def wait_until(condition: Callable[[], object], timeout: float = 60.0, what: str = "the condition") -> None:
    """Return as soon as ``condition()`` is true; AssertionError naming ``what`` after ``timeout`` seconds.

    For state that offers nothing to wait on (a file, another process, an attribute another thread
    sets).  The timeout only bounds a failing test: a passing one returns as soon as the condition holds,
    whatever the machine's speed.
    """
    deadline = time.monotonic() + timeout
    pause = 0.001
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up after {timeout:g} s waiting for {what}")
        # Polling, not ordering: nothing waits on this pause, it only sets how soon a change is seen.
        time.sleep(pause)
        pause = min(2.0 * pause, 0.05)


def loop_time_passes(loop: asyncio.AbstractEventLoop, seconds: float, timeout: float = 60.0) -> None:
    """Return once ``seconds`` have passed on ``loop``'s own clock: every timer armed on it before this
    call and due by then has run (an event set by a timer of the loop's, not a sleep of this thread)."""
    done = threading.Event()
    loop.call_soon_threadsafe(loop.call_later, seconds, done.set)
    if not done.wait(timeout):
        raise AssertionError(f"the event loop did not run a {seconds:g} s timer within {timeout:g} s")


def asset(name: str) -> dict[str, Any]:
    """The parsed JSON of assets/scenarios/NAME.json."""
    return json.loads((SCENARIOS / f"{name}.json").read_text())


def box_scenario(
    size: list[float],
    fingers: list[list[float]],
    *,
    linear: list[float] | None = None,
    mu_env: float = 0.2,
    mu: float = 0.5,
    f_max: float = 10.0,
    **extra: Any,
) -> dict[str, Any]:
    d: dict[str, Any] = {
        "format": "graspless-scenario/1",
        "object": {"shape": {"box": size}, "mass": 1.0},
        "environment": {"floor": {"mu": mu_env}},
        "motion": {"linear": linear if linear is not None else [-1, 0, 0]},
        "finger_defaults": {"mu": mu, "f_max": f_max},
        "fingers": [{"point": p} for p in fingers],
    }
    d.update(copy.deepcopy(extra))
    return d


def plan_of(data: dict[str, Any], **kw: Any) -> solver.Plan:
    return solver.plan(solver.load_scenario(data), tol=STRICT, **kw)


def box_with(n: int, seed: int) -> dict[str, Any]:
    """A sliding 2 x 2 x 1 box with n fingertips on its sides and top (the benchmark's cases)."""
    rng = np.random.default_rng(seed)
    faces = [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0), (2, 0.5)]
    fingers = []
    for i in range(n):
        axis, value = faces[i % len(faces)]
        p = rng.uniform(-0.8, 0.8, size=3)
        p[2] = rng.uniform(-0.4, 0.4)
        p[axis] = value
        fingers.append({"point": [float(x) for x in p]})
    return {
        "format": "graspless-scenario/1",
        "name": f"{n} fingers",
        "object": {"shape": {"box": [2, 2, 1]}, "mass": 1.0},
        "environment": {"floor": {"mu": 0.2}},
        "motion": {"linear": [-1, 0, 0]},
        "finger_defaults": {"mu": 0.5, "f_max": 10.0},
        "fingers": fingers,
    }


def modules_after(code: str) -> set[str]:
    """The names in ``sys.modules`` after running ``code`` in a fresh interpreter at the checkout's root."""
    script = code + "\nimport json as _j, sys as _s\nprint('\\nMODULES ' + _j.dumps(sorted(_s.modules)))\n"
    r = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    line = [x for x in r.stdout.splitlines() if x.startswith("MODULES ")][-1]
    return set(json.loads(line[len("MODULES ") :]))
