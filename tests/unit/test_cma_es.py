"""The placement search's CMA-ES (pycma, set up by ``solver.studies.cma_es``): it converges, keeps to its box,
takes repaired candidates, and a seed gives one run without touching numpy's global random state."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from solver.studies.cma_es import spread, strategy


def _run(
    f: Callable[[np.ndarray], float],
    x0: np.ndarray,
    sigma0: float,
    seed: int,
    generations: int,
    box: tuple[np.ndarray, np.ndarray] | None = None,
    repair: Callable[[np.ndarray], np.ndarray] | None = None,
):
    lower, upper = box if box is not None else (np.full(len(x0), -10.0), np.full(len(x0), 10.0))
    es = strategy(x0, sigma0, lower, upper, np.random.default_rng(seed))
    for _ in range(generations):
        X = [np.asarray(x) for x in es.ask()]
        if repair is not None:
            X = [repair(x) for x in X]
        es.tell(X, [f(x) for x in X])
    return es


@pytest.mark.parametrize("n", [2, 4, 6])
def test_converges_on_a_shifted_sphere(n: int) -> None:
    centre = np.linspace(-1.0, 2.0, n)
    es = _run(lambda x: float(np.sum((x - centre) ** 2)), np.zeros(n), 1.0, seed=n, generations=150)
    assert np.linalg.norm(es.mean - centre) < 1e-4
    assert spread(es) < 1e-3  # the spread shrinks with the distance to the optimum


def test_candidates_stay_in_the_box_and_the_optimum_on_its_side_is_found() -> None:
    """The sphere's centre (2, 2) lies outside the box [-1, 1]^2: the best point is its corner (1, 1)."""
    lower, upper = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    es = strategy(np.zeros(2), 0.5, lower, upper, np.random.default_rng(0))
    for _ in range(120):
        X = np.array(es.ask())
        assert np.all(X >= lower) and np.all(X <= upper)
        es.tell(list(X), [float(np.sum((x - 2.0) ** 2)) for x in X])
    assert np.allclose(es.result.xbest, [1.0, 1.0], atol=1e-3)


def test_repaired_candidates_are_told_in_place_of_those_asked() -> None:
    """The placement pulls candidates back onto a face; told as pulled back, the run settles on the disc's
    edge nearest the optimum (the disc is not a box, so pycma's bounds alone cannot keep to it)."""

    def onto_disc(x: np.ndarray) -> np.ndarray:
        r = float(np.linalg.norm(x))
        return x if r <= 1.0 else x / r

    target = np.array([3.0, 0.0])
    es = _run(lambda x: float(np.sum((x - target) ** 2)), np.zeros(2), 0.5, seed=2, generations=150, repair=onto_disc)
    assert np.allclose(es.result.xbest, [1.0, 0.0], atol=1e-3)


def test_a_seed_gives_one_run_and_numpys_global_state_is_left_alone() -> None:
    def f(x: np.ndarray) -> float:
        return float(np.sum(np.abs(x - 0.3)))

    np.random.seed(11)  # noqa: NPY002 (the legacy global state, on purpose)
    before = np.random.get_state(legacy=False)  # noqa: NPY002 (the legacy global state, on purpose)
    a = _run(f, np.zeros(3), 0.5, seed=7, generations=20)
    after = np.random.get_state(legacy=False)  # noqa: NPY002 (the legacy global state, on purpose)
    assert (
        np.array_equal(after["state"]["key"], before["state"]["key"])
        and after["state"]["pos"] == before["state"]["pos"]
    )
    np.random.seed(12345)  # noqa: NPY002 (the legacy global state, on purpose)
    b = _run(f, np.zeros(3), 0.5, seed=7, generations=20)
    c = _run(f, np.zeros(3), 0.5, seed=8, generations=20)
    assert np.array_equal(a.mean, b.mean) and a.sigma == b.sigma
    assert not np.array_equal(a.mean, c.mean)
    assert a.popsize == 4 + int(3 * np.log(3))  # pycma's default population


def test_it_prints_nothing_and_writes_no_files(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    # a flat objective makes pycma warn ("flat fitness") unless it is silenced
    _run(lambda x: 1.0, np.zeros(2), 0.5, seed=0, generations=5)
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")
    assert os.listdir(tmp_path) == []
