"""A straightforward build of the paper's method, kept as the benchmark's reference.

Every LP is rebuilt from scratch for every combination with dense numpy and
solved by ``scipy.optimize.linprog(method="highs")``; the search is the same
(all position first, more and more force fingers, pruning by properties 1
and 2, or exhaustive).  It shares only the scenario reading and the model
matrices (W, C, Q_known, R^(1/2), sphere) with ``solver``.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

import solver


@dataclass(frozen=True)
class BaselineResult:
    modes: tuple[str, ...] | None
    stability: float | None
    f_com: tuple[float | None, ...]
    combos: dict[tuple[bool, ...], tuple[bool, float | None]]
    lp8: int
    lp5: int
    seconds: float


def _lp8(model: solver.GraspModel, force: tuple[bool, ...]) -> bool:
    """Problem (8) as the paper writes it: maximise b^T k; unbounded = internal force."""
    blocks = [model.W_env @ model.C_env] if model.m_k else []
    b = [np.ones(model.m_k)]
    for i in range(model.n):
        Ci = model.C_rob[3 * i : 3 * i + 3, i * model.s : (i + 1) * model.s]
        Wi = model.W_rob[:, 3 * i : 3 * i + 3]
        a_pos = 0.0 if force[i] else 1.0
        blocks.append(Wi @ (a_pos * Ci))
        b.append(np.full(model.s, a_pos))
    A = np.hstack(blocks)
    c = -np.concatenate(b)
    # bounded by k <= 1 / ... no: the feasibility form, as in the solver (unbounded <=> feasible)
    A_eq = np.vstack([A, -c[None, :]])
    b_eq = np.concatenate([np.zeros(6), [1.0]])
    res = linprog(np.zeros(A.shape[1]), A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    return bool(res.status == 0)


def _lp5(model: solver.GraspModel, force: tuple[bool, ...]) -> tuple[float | None, tuple[float | None, ...]]:
    n, s, m_k, N = model.n, model.s, model.m_k, len(model.l)
    fi = [i for i in range(n) if force[i]]
    w = m_k + n * s
    cols = 1 + len(fi) + N * w
    G = model.R_half @ np.hstack([model.W_env @ model.C_env if m_k else np.zeros((6, 0)), model.W_rob @ model.C_rob])
    NC = model.N_rob.T @ model.C_rob  # (n, n s)
    A_eq_rows, b_eq, A_ub_rows, b_ub = [], [], [], []
    for j in range(N):
        off = 1 + len(fi) + j * w
        rows = np.zeros((6, cols))
        rows[:, 0] = -model.l[j]
        rows[:, off : off + w] = G
        A_eq_rows.append(rows)
        b_eq.append(-model.R_half @ model.Q_known)
        for i in range(n):
            r = np.zeros(cols)
            r[off + m_k : off + w] = NC[i]
            if force[i]:
                r[1 + fi.index(i)] = -1.0
                A_eq_rows.append(r[None, :])
                b_eq.append(np.zeros(1))
            else:
                A_ub_rows.append(r[None, :])
                b_ub.append(np.array([model.f_max[i]]))
    c = np.zeros(cols)
    c[0] = -1.0
    bounds = [(None, None)] + [(0, model.f_max[i]) for i in fi] + [(0, None)] * (N * w)
    res = linprog(
        c,
        A_ub=np.vstack(A_ub_rows) if A_ub_rows else None,
        b_ub=np.concatenate(b_ub) if b_ub else None,
        A_eq=np.vstack(A_eq_rows),
        b_eq=np.concatenate(b_eq),
        bounds=bounds,
        method="highs",
    )
    if res.status != 0:
        return None, (None,) * n
    it = iter(res.x[1 : 1 + len(fi)])
    return float(res.x[0]), tuple(float(next(it)) if force[i] else None for i in range(n))


def baseline_plan(scenario: solver.Scenario, exhaustive: bool = False) -> BaselineResult:
    """The whole determination, straightforwardly."""
    t0 = time.perf_counter()
    model = solver.build_model(scenario)
    n = model.n
    order = [tuple(i in idx for i in range(n)) for k in range(n + 1) for idx in itertools.combinations(range(n), k)]
    admissible: list[tuple[bool, ...]] = []
    combos: dict[tuple[bool, ...], tuple[bool, float | None]] = {}
    best: tuple[float, int, int, tuple[bool, ...], tuple[float | None, ...]] | None = None
    n8 = n5 = 0
    for idx, force in enumerate(order):
        if not exhaustive and any(all(f or not a for f, a in zip(force, adm)) for adm in admissible):
            continue
        n8 += 1
        if _lp8(model, force):
            combos[force] = (True, None)
            continue
        n5 += 1
        z, f = _lp5(model, force)
        combos[force] = (False, z)
        admissible.append(force)
        if z is not None:
            key = (z, -sum(force), -idx, force, f)
            if best is None or z > best[0] * (1 + 1e-6) + 1e-12 or (
                abs(z - best[0]) <= 1e-6 * abs(best[0]) and (sum(force), idx) < (-best[1], -best[2])
            ):
                best = key
    seconds = time.perf_counter() - t0
    if best is None or best[0] <= 1e-9:
        return BaselineResult(None, None, (None,) * n, combos, n8, n5, seconds)
    modes = tuple("force" if f else "position" for f in best[3])
    return BaselineResult(modes, best[0], best[4], combos, n8, n5, seconds)
