"""CMA-ES for the placement search: pycma's ask-and-tell strategy, quiet, bounded and seeded.

``strategy(x0, sigma0, lower, upper, rng)`` is a ``cma.CMAEvolutionStrategy``
(pycma, maintained by the algorithm's author) with its defaults (population
size, recombination weights, active covariance update, cumulative step-size
adaptation) and its own handling of the box ``[lower, upper]`` (pycma's
``BoundTransform``).  Its normal draws come from the caller's ``numpy``
generator (pycma's ``randn`` option, with its ``seed`` option off), so a seed
gives one run and pycma never reads or reseeds numpy's global random state:
two searches in two threads do not disturb each other.  It prints nothing and
writes no files.  It minimises; the caller may tell repaired candidates
(points moved onto the usable surface) in place of those it was asked about,
which pycma accepts as such (``tell``'s ``check_points``).

When to stop is the caller's: ``spread(es)``, the largest standard deviation
of the search distribution, against the caller's resolution; pycma's own
termination criteria are not consulted.
"""

from __future__ import annotations

import warnings
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import cma

FloatArray = NDArray[np.float64]


def _cma() -> ModuleType:
    """Import ``cma`` on first use (it loads scipy.stats), without its warning about plotting."""
    with warnings.catch_warnings():
        # pycma warns at import when matplotlib is missing: only its plots need it
        warnings.filterwarnings("ignore", message=".*matplotlib.*", category=UserWarning)
        import cma as module
    return module


def strategy(
    x0: FloatArray, sigma0: float, lower: FloatArray, upper: FloatArray, rng: np.random.Generator
) -> cma.CMAEvolutionStrategy:
    """Start a pycma strategy from mean ``x0`` (N,) with step ``sigma0``, inside the box [``lower``, ``upper``].

    Parameters
    ----------
    x0 : (N,) float
        The first mean; it must lie inside the box.
    sigma0 : float
        The first step (the same unit as ``x0``).
    lower, upper : (N,) float
        The box pycma's bound handling keeps candidates in (``lower < upper``).
    rng : numpy.random.Generator
        The source of every normal draw.

    Returns
    -------
    cma.CMAEvolutionStrategy
        ``ask()`` gives lambda candidates, ``tell(X, f)`` updates from them (smaller ``f`` is better).
    """
    module = _cma()

    def randn(*shape: int) -> FloatArray:
        return rng.standard_normal(shape)

    options = {
        "bounds": [np.asarray(lower, dtype=float).tolist(), np.asarray(upper, dtype=float).tolist()],
        "randn": randn,
        "seed": np.nan,  # pycma's seed reseeds numpy's global generator: the draws are ``rng``'s instead
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
    }
    es: cma.CMAEvolutionStrategy = module.CMAEvolutionStrategy(
        np.asarray(x0, dtype=float).tolist(), float(sigma0), options
    )
    return es


def spread(es: cma.CMAEvolutionStrategy) -> float:
    """Return the largest standard deviation of ``es``'s search distribution: sigma times its longest axis."""
    axes = np.sqrt(np.maximum(np.asarray(es.sm.eigenspectrum, dtype=float), 0.0))
    return float(es.sigma * np.max(es.sigma_vec.scaling) * np.max(axes))


__all__ = ["spread", "strategy"]
