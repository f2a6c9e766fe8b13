"""The solver plans with one BLAS thread; the command and the planner start with one."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from typing import Any

import pytest
from threadpoolctl import threadpool_limits

import solver
import solver.backends.blas as blas
import solver.formulation.search as search_module
from tests.helpers import ROOT, SCENARIOS, box_with

needs_blas = pytest.mark.skipif(not blas.blas_threads(), reason="numpy loaded no BLAS that threadpoolctl knows")


def _spy(monkeypatch: pytest.MonkeyPatch) -> list[list[int]]:
    """Record the BLAS thread counts each search runs with (a fresh controller, as a new process has)."""
    seen: list[list[int]] = []
    inner = search_module.search_combinations

    def spy(*args: Any, **kwargs: Any) -> Any:
        seen.append(blas.blas_threads())
        return inner(*args, **kwargs)

    monkeypatch.setattr("solver.methods.search_combinations", spy)
    monkeypatch.setattr(blas, "_controller", None)
    monkeypatch.setattr(blas, "_single", False)
    return seen


@needs_blas
def test_a_plan_of_many_fingers_runs_on_one_blas_thread_and_restores_the_setting(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    seen = _spy(monkeypatch)
    with threadpool_limits(limits=2, user_api="blas"):
        solver.plan(solver.load_scenario(box_with(blas.FROM_FINGERS, 0)))
        after = blas.blas_threads()
    assert seen and all(n == [1] * len(n) for n in seen)
    assert after == [2] * len(after)


@needs_blas
def test_a_plan_of_few_fingers_sets_no_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    seen = _spy(monkeypatch)
    with threadpool_limits(limits=2, user_api="blas"):
        solver.plan(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))
    assert seen and all(n == [2] * len(n) for n in seen)


class _Lib:
    user_api = "blas"

    def __init__(self, threads: int) -> None:
        self.num_threads = threads


class _Controller:
    """Stands in for threadpoolctl's controller: counts the limits set and restored."""

    def __init__(self, threads: int = 2) -> None:
        self.set = 0
        self.restored = 0
        self.lib_controllers = [_Lib(threads)]

    def limit(self, limits: int, user_api: str) -> Any:
        assert (limits, user_api) == (1, "blas")
        self.set += 1
        outer = self

        class _Limiter:
            def restore_original_limits(self) -> None:
                outer.restored += 1

        return _Limiter()


def test_concurrent_and_nested_uses_share_one_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = _Controller()
    monkeypatch.setattr(blas, "_controller", fake)
    monkeypatch.setattr(blas, "_single", False)
    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()
    during: dict[str, tuple[int, int]] = {}

    def a() -> None:
        with blas.one_thread():
            a_in.set()
            assert b_in.wait(10)
        a_out.set()

    def b() -> None:
        assert a_in.wait(10)
        with blas.one_thread():
            b_in.set()
            assert a_out.wait(10)
            during["after a left"] = (fake.set, fake.restored)
            with blas.one_thread():
                during["nested"] = (fake.set, fake.restored)

    threads = [threading.Thread(target=f) for f in (a, b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(20)
    assert during == {"after a left": (1, 0), "nested": (1, 0)}
    assert (fake.set, fake.restored) == (1, 1)


def test_no_limit_is_set_where_blas_runs_one_thread_already(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = _Controller(threads=1)
    monkeypatch.setattr(blas, "_controller", None)
    monkeypatch.setattr(blas, "_new_controller", lambda: fake)
    with blas.one_thread():
        pass
    assert (fake.set, fake.restored) == (0, 0)


def test_the_command_starts_with_one_blas_thread_unless_the_user_set_one() -> None:
    names = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
    code = f"import app, json, os; print(json.dumps([os.environ.get(k) for k in {names!r}]))"
    env = {k: v for k, v in os.environ.items() if k not in names}
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert json.loads(out.stdout) == ["1", "1"], out.stderr
    env["OPENBLAS_NUM_THREADS"] = "2"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert json.loads(out.stdout) == ["2", "1"], out.stderr
