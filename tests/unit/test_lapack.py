"""The block simplex's LAPACK routines, loaded without scipy.linalg's package, are scipy's own: same numbers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import lapack as scipy_lapack

from solver.backends import lapack


@pytest.mark.parametrize("shape", [(6, 6), (7, 12), (18, 40), (3, 1)])
def test_the_routines_give_scipy_lapack_s_numbers_bit_for_bit(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(sum(shape))
    M = rng.standard_normal(shape)
    M[:, -1] = 0.0  # a zero column, as a rank-deficient block has
    for name in ("dgeqrf", "dgeqp3"):
        ours, theirs = getattr(lapack, name)(M), getattr(scipy_lapack, name)(M)
        assert len(ours) == len(theirs)
        for a, b in zip(ours, theirs, strict=True):
            assert np.array_equal(np.asarray(a), np.asarray(b)), name
    qr, tau, _, _ = lapack.dgeqrf(M)
    q_ours, _, _ = lapack.dorgqr(qr, tau)
    q_theirs, _, _ = scipy_lapack.dorgqr(qr, tau)
    assert np.array_equal(q_ours, q_theirs)


def test_the_routines_come_from_scipy_s_compiled_module() -> None:
    """The fallback (``scipy.linalg.lapack`` itself) is for a scipy laid out otherwise, not this one."""
    assert lapack._flapack is not scipy_lapack
    assert "scipy/linalg/_flapack" in lapack._flapack.__file__.replace("\\", "/")
