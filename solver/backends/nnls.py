"""Non-negative least squares, ``scipy.optimize.nnls`` without its per-call checks.

A search calls NNLS a few times per combination on small, finite, C-ordered
float matrices (problem (8)'s certificates, the start bases of the cutting
planes); on such matrices scipy's wrapper spends much of a call converting
and checking its arguments.  Where scipy has the routine behind ``nnls`` (scipy
1.15 on) it is called directly, with the same iteration limit and the same
answer; elsewhere, and for anything but a float64 matrix and vector, the
public function.

The routine's extension module is loaded from its file on its own, without
``scipy.optimize``'s package (whose import is slow and pulls in most of
scipy): a plan imports no ``scipy.optimize``.  The public function is
imported only when needed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.backends.scipy_ext import load_extension

FloatArray = NDArray[np.float64]


def _load_routine() -> Callable[..., Any] | None:
    """Load scipy >= 1.15's compiled ``nnls`` (``scipy/optimize/_slsqplib``) alone; None if absent."""
    module = load_extension("optimize", "_slsqplib")
    return None if module is None else getattr(module, "nnls", None)


_routine = _load_routine()


def _public(A: FloatArray, b: FloatArray, maxiter: int) -> tuple[FloatArray, float]:
    from scipy.optimize import nnls as public

    x, r = public(A, b, maxiter=maxiter)
    return x, float(r)


def nnls(A: FloatArray, b: FloatArray, maxiter: int) -> tuple[FloatArray, float]:
    """(x, ||A x - b||) with x = argmin ||A x - b||, x >= 0; ``A`` (m, n), ``b`` (m,), finite.

    Raises ``RuntimeError`` after ``maxiter`` iterations, as ``scipy.optimize.nnls``.  A matrix
    without columns gives x = [] and ||b|| (the compiled routine aborts the process on one).
    """
    if A.ndim == 2 and A.shape[1] == 0:
        return np.zeros(0), float(np.linalg.norm(b))
    if (
        _routine is None
        or A.dtype != np.float64
        or b.dtype != np.float64
        or A.ndim != 2
        or b.ndim != 1
        or A.shape[0] != b.shape[0]
    ):
        return _public(A, b, maxiter)
    x, r, info = _routine(np.ascontiguousarray(A), np.ascontiguousarray(b), maxiter)
    if info == 3:
        raise RuntimeError("Maximum number of iterations reached.")
    return x, float(r)


__all__ = ["nnls"]
