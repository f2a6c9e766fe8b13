"""``solver.nnls``: scipy's NNLS without its per-call checks gives scipy's answer, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls as scipy_nnls

from solver.backends import nnls as fast


def test_same_answer_as_scipy() -> None:
    rng = np.random.default_rng(7)
    for _ in range(300):
        m, n = int(rng.integers(1, 10)), int(rng.integers(1, 30))
        A = rng.normal(size=(m, n))
        b = rng.normal(size=m)
        x, r = fast.nnls(A, b, maxiter=50 * n)
        x0, r0 = scipy_nnls(A, b, maxiter=50 * n)
        np.testing.assert_array_equal(x, x0)
        assert r == r0
    A = rng.normal(size=(7, 18))[:, ::2]  # not C-ordered: copied, same answer
    np.testing.assert_array_equal(fast.nnls(A, np.ones(7), 500)[0], scipy_nnls(A, np.ones(7), maxiter=500)[0])


def test_iteration_limit_and_bad_arguments_as_scipy() -> None:
    rng = np.random.default_rng(3)
    A, b = rng.normal(size=(8, 40)), rng.normal(size=8)
    with pytest.raises(RuntimeError):
        fast.nnls(A, b, maxiter=1)
    with pytest.raises(ValueError):  # handed to scipy, which names the mismatch
        fast.nnls(A, np.ones(5), maxiter=100)
    x, _ = fast.nnls(A.astype(np.float32), b, maxiter=400)  # not float64: scipy converts
    assert x.shape == (40,)


def test_a_matrix_without_columns_is_answered_not_aborted() -> None:
    from solver.backends.nnls import nnls as fast_nnls

    x, r = fast_nnls(np.zeros((6, 0)), np.arange(6.0), maxiter=10)
    assert x.shape == (0,) and r == pytest.approx(float(np.linalg.norm(np.arange(6.0))))
