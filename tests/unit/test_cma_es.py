"""The small CMA-ES of the placement search: it converges on smooth problems, adapts its shape, and a seed
gives one run."""

from __future__ import annotations

import numpy as np
import pytest

from solver.studies.cma_es import CMAES


def _run(f, x0: np.ndarray, sigma0: float, seed: int, generations: int) -> CMAES:
    es = CMAES(x0, sigma0, np.random.default_rng(seed))
    for _ in range(generations):
        X = es.ask()
        es.tell(X, np.array([f(x) for x in X]))
    return es


@pytest.mark.parametrize("n", [2, 4, 6])
def test_converges_on_a_shifted_sphere(n: int) -> None:
    centre = np.linspace(-1.0, 2.0, n)
    es = _run(lambda x: float(np.sum((x - centre) ** 2)), np.zeros(n), 1.0, seed=n, generations=150)
    assert np.linalg.norm(es.mean - centre) < 1e-4
    assert es.scale < 1e-3  # the spread shrinks with the distance to the optimum


def test_adapts_to_an_ill_conditioned_rotated_ellipsoid() -> None:
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    H = Q @ np.diag([1.0, 1e2, 1e4, 1e6]) @ Q.T
    es = _run(lambda x: float((x - 1.0) @ H @ (x - 1.0)), np.zeros(4), 0.5, seed=1, generations=300)
    assert np.linalg.norm(es.mean - 1.0) < 1e-3
    # the learnt covariance is elongated along the flat direction, as the inverse Hessian
    axis = es.B[:, int(np.argmax(es.D))]
    flat = Q[:, 0]
    assert abs(float(axis @ flat)) > 0.99


def test_a_seed_gives_one_run_and_candidates_have_the_shape_asked() -> None:
    def f(x: np.ndarray) -> float:
        return float(np.sum(np.abs(x - 0.3)))

    a = _run(f, np.zeros(3), 0.5, seed=7, generations=20)
    b = _run(f, np.zeros(3), 0.5, seed=7, generations=20)
    assert np.array_equal(a.mean, b.mean) and a.sigma == b.sigma
    X = a.ask()
    assert X.shape == (a.lam, 3) and a.lam == 4 + int(3 * np.log(3)) and a.mu == a.lam // 2
    assert np.isclose(a.weights.sum(), 1.0) and np.all(np.diff(a.weights) < 0)
