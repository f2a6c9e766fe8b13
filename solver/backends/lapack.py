"""The LAPACK routines of the block simplex: QR (``dgeqrf``), its Q (``dorgqr``), pivoted QR (``dgeqp3``).

They are ``scipy.linalg.lapack``'s own (the same compiled module, ``scipy/linalg/_flapack``,
linked to scipy's OpenBLAS), loaded without ``scipy.linalg``'s package, whose import costs
more than a small plan: a plan imports no ``scipy.linalg``.  Where that module cannot be
loaded alone, ``scipy.linalg.lapack``.
"""

from __future__ import annotations

from typing import Any

from solver.backends.scipy_ext import load_extension


def _routines() -> Any:
    """Return scipy's ``_flapack`` loaded alone, or ``scipy.linalg.lapack`` where that cannot be done."""
    module = load_extension("linalg", "_flapack")
    if module is None:  # pragma: no cover - a scipy laid out otherwise
        from scipy.linalg import lapack

        return lapack
    return module


_flapack = _routines()

dgeqrf = _flapack.dgeqrf
dorgqr = _flapack.dorgqr
dgeqp3 = _flapack.dgeqp3

__all__ = ["dgeqp3", "dgeqrf", "dorgqr"]
