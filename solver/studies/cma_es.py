"""A small CMA-ES (covariance matrix adaptation evolution strategy), ask and tell, for placement search.

The (mu/mu_w, lambda)-CMA-ES of Hansen's tutorial ("The CMA Evolution
Strategy: A Tutorial", 2016, Table 1 defaults, with rank-one and rank-mu
updates and cumulative step-size adaptation), written for the few dimensions
of a placement (two per finger) and budgets of hundreds of evaluations:
dense matrices, an eigendecomposition every generation.  It minimises; the
caller ranks its candidates (only their order counts) and may hand back
repaired candidates (points moved onto the usable surface) in place of those
it was asked about.  Draws come from the caller's ``numpy`` generator, so a
seed gives one run.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class CMAES:
    """CMA-ES from mean ``x0`` (N,) with step ``sigma0``; ``ask()`` lambda candidates, ``tell(X, f)``."""

    def __init__(self, x0: FloatArray, sigma0: float, rng: np.random.Generator) -> None:
        n = len(x0)
        self.n, self.rng = n, rng
        self.mean, self.sigma = np.array(x0, dtype=float), float(sigma0)
        self.lam = 4 + int(3 * math.log(n))
        self.mu = self.lam // 2
        w = math.log(self.mu + 0.5) - np.log(np.arange(1, self.mu + 1))
        self.weights = w / w.sum()
        self.mueff = float(1.0 / np.sum(self.weights**2))
        me = self.mueff
        self.cc = (4 + me / n) / (n + 4 + 2 * me / n)
        self.cs = (me + 2) / (n + me + 5)
        self.c1 = 2 / ((n + 1.3) ** 2 + me)
        self.cmu = min(1 - self.c1, 2 * (me - 2 + 1 / me) / ((n + 2) ** 2 + me))
        self.damps = 1 + 2 * max(0.0, math.sqrt((me - 1) / (n + 1)) - 1) + self.cs
        self.chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
        self.pc, self.ps = np.zeros(n), np.zeros(n)
        self.C, self.B, self.D = np.eye(n), np.eye(n), np.ones(n)
        self.generation = 0

    def ask(self) -> FloatArray:
        """(lambda, N) candidates: mean + sigma B D z, z standard normal."""
        z = self.rng.standard_normal((self.lam, self.n))
        return np.asarray(self.mean + self.sigma * (z * self.D) @ self.B.T)

    def tell(self, X: FloatArray, f: FloatArray) -> None:
        """Update from candidates ``X`` (k, N) with values ``f`` (k,) (smaller is better; k >= mu)."""
        order = np.argsort(f, kind="stable")[: self.mu]
        Y = (np.asarray(X)[order] - self.mean) / self.sigma
        y_w = self.weights @ Y
        self.mean = self.mean + self.sigma * y_w
        inv_sqrt = self.B @ np.diag(1.0 / self.D) @ self.B.T
        self.ps = (1 - self.cs) * self.ps + math.sqrt(self.cs * (2 - self.cs) * self.mueff) * (inv_sqrt @ y_w)
        self.generation += 1
        norm_ps = float(np.linalg.norm(self.ps))
        hsig = norm_ps / math.sqrt(1 - (1 - self.cs) ** (2 * self.generation)) / self.chi_n < 1.4 + 2 / (self.n + 1)
        self.pc = (1 - self.cc) * self.pc + hsig * math.sqrt(self.cc * (2 - self.cc) * self.mueff) * y_w
        rank_mu = (Y * self.weights[:, None]).T @ Y
        self.C = (
            (1 - self.c1 - self.cmu) * self.C
            + self.c1 * (np.outer(self.pc, self.pc) + (1 - hsig) * self.cc * (2 - self.cc) * self.C)
            + self.cmu * rank_mu
        )
        self.sigma *= math.exp((self.cs / self.damps) * (norm_ps / self.chi_n - 1))
        self.C = 0.5 * (self.C + self.C.T)
        eig, self.B = np.linalg.eigh(self.C)
        self.D = np.sqrt(np.maximum(eig, 1e-20))

    @property
    def scale(self) -> float:
        """The largest standard deviation of the search distribution (sigma times the largest axis)."""
        return self.sigma * float(self.D.max())


__all__ = ["CMAES"]
