"""Nominal contact forces of a chosen combination: a least-squares QP solved with OSQP.

With the object at rest under the known wrench (no disturbance), find

    minimise   sum_c ||C_c k_c||^2  (+ eps ||k||^2, to make the minimiser unique)
    s.t.       Q_known + G_env k_env + G_rob k_rob = 0
               n_i^T C_rob_i k_rob_i = f_com_i      (force fingers)
               n_i^T C_rob_i k_rob_i <= f_max_i     (position fingers)
               k >= 0

so every force lies in its (polyhedral) cone and the force fingers push with
their commanded force.  Forces are in the object frame [N].
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

if TYPE_CHECKING:
    import scipy.sparse as sp

FloatArray = NDArray[np.float64]


class NominalStatus(enum.StrEnum):
    """Outcome of the nominal-force QP."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"
    FAILED = "failed"


@dataclass(frozen=True, eq=False)
class NominalForces:
    """Nominal contact forces of a combination, in the object frame.

    env : (m, 3) float, one force per environment contact (zero for dropped ones) [N]; fingers : (n, 3) float [N];
    residual : wrench balance ||.||_inf [N, N m].
    """

    status: NominalStatus
    env: FloatArray
    fingers: FloatArray
    residual: float


def build_nominal_qp(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray, eps: float = DEFAULT.qp_regularisation
) -> tuple[sp.csc_matrix, FloatArray, sp.csc_matrix, FloatArray, FloatArray]:
    """OSQP data (P, q, A, l, u) of the nominal-force QP; ``f_com : (n,)`` (ignored for position fingers)."""
    import scipy.sparse as sp  # here: a study that computes no nominal forces never loads it (a slow import)

    m_k, n, s = model.m_k, model.n, model.s
    cols = m_k + n * s
    C = np.zeros((3 * (len(_active(model)) + n), cols))
    if m_k:
        C[: model.C_env.shape[0], :m_k] = model.C_env
    if n:
        C[model.C_env.shape[0] :, m_k:] = model.C_rob
    P = sp.triu(sp.csc_matrix(2.0 * (C.T @ C) + 2.0 * eps * np.eye(cols)), format="csc")
    q = np.zeros(cols)
    N = np.zeros((n, cols))
    for i in range(n):
        N[i, m_k + i * s : m_k + (i + 1) * s] = model.rob_edges_normal[i]
    G = np.hstack([model.G_env, model.G_rob])
    A = sp.csc_matrix(np.vstack([G, N, np.eye(cols)]))
    lo = np.concatenate([-model.Q_known, np.where(force, f_com, -np.inf), np.zeros(cols)])
    hi = np.concatenate([-model.Q_known, np.where(force, f_com, model.f_max), np.full(cols, np.inf)])
    return P, q, A, lo, hi


def _active(model: GraspModel) -> list[int]:
    return [i for i, c in enumerate(model.env) if c.edges.shape[1] > 0]


def nominal_forces(
    model: GraspModel, force: NDArray[np.bool_], f_com: FloatArray, tol: Tolerances = DEFAULT
) -> NominalForces:
    """Solve the nominal-force QP for one combination with OSQP."""
    P, q, A, lo, hi = build_nominal_qp(model, force, np.nan_to_num(f_com), tol.qp_regularisation)
    import osqp  # here: its import (and jinja2's) is as long as many plans, and most studies never get here

    solver = osqp.OSQP()
    solver.setup(
        P,
        q,
        A,
        lo,
        hi,
        verbose=False,
        eps_abs=tol.qp_eps,
        eps_rel=tol.qp_eps,
        polishing=True,
        max_iter=10000,
        time_limit=5.0,
    )
    res = solver.solve(raise_error=False)
    text = str(res.info.status).lower()
    if "infeasible" in text:
        status = NominalStatus.INFEASIBLE
    elif text == "solved":
        status = NominalStatus.SOLVED
    elif "inaccurate" in text or "max_iter" in text.replace(" ", "_"):
        status = NominalStatus.INACCURATE
    else:
        status = NominalStatus.FAILED
    m = len(model.env)
    env = np.zeros((m, 3))
    fingers = np.zeros((model.n, 3))
    if status in (NominalStatus.SOLVED, NominalStatus.INACCURATE) and res.x is not None:
        k = np.maximum(np.asarray(res.x, dtype=float), 0.0)
        col = 0
        for i, c in enumerate(model.env):
            w = c.edges.shape[1]
            env[i] = c.edges @ k[col : col + w]
            col += w
        for i, f in enumerate(model.fingers):
            fingers[i] = f.edges @ k[col : col + model.s]
            col += model.s
        G = np.hstack([model.G_env, model.G_rob])
        residual = float(np.max(np.abs(model.Q_known + G @ k)))
    else:
        residual = float("nan")
    return NominalForces(status, env, fingers, residual)


__all__ = ["NominalForces", "NominalStatus", "build_nominal_qp", "nominal_forces"]
