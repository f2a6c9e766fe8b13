"""Non-negative least squares, ``scipy.optimize.nnls`` without its per-call checks.

A search calls NNLS a few times per combination on small, finite, C-ordered
float matrices (problem (8)'s certificates, the start bases of the cutting
planes); scipy's wrapper spends about a third of such a call converting and
checking its arguments.  Where scipy has the routine behind ``nnls`` (scipy
1.15 on) it is called directly, with the same iteration limit and the same
answer; elsewhere, and for anything but a float64 matrix and vector, the
public function.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import nnls as _public

try:  # scipy >= 1.15: the compiled routine ``nnls`` calls
    from scipy.optimize._slsqplib import nnls as _routine
except ImportError:  # pragma: no cover - older scipy
    _routine = None

FloatArray = NDArray[np.float64]


def nnls(A: FloatArray, b: FloatArray, maxiter: int) -> tuple[FloatArray, float]:
    """(x, ||A x - b||) with x = argmin ||A x - b||, x >= 0; ``A`` (m, n), ``b`` (m,), finite.

    Raises ``RuntimeError`` after ``maxiter`` iterations, as ``scipy.optimize.nnls``.
    """
    if (_routine is None or A.dtype != np.float64 or b.dtype != np.float64 or A.ndim != 2 or b.ndim != 1
            or A.shape[0] != b.shape[0]):
        x, r = _public(A, b, maxiter=maxiter)
        return x, float(r)
    x, r, info = _routine(np.ascontiguousarray(A), np.ascontiguousarray(b), maxiter)
    if info == 3:
        raise RuntimeError("Maximum number of iterations reached.")
    return x, float(r)


__all__ = ["nnls"]
