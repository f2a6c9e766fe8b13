"""Plan analysis checked against independent LPs (scipy's linprog, built here from the model's matrices).

Nothing here uses the solver's LP builders: problem (5) over any vertex set,
the radial value along one direction, and problem (8) on a subset of contacts
are written out below from W, C, R^(1/2), Q_known as the paper states them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

import solver
from solver.analysis.witness import contact_columns
from solver.modes import mask_of
from tests.helpers import SCENARIOS

PAPER = ["ex1-pinch", "ex1-push", "ex1-drag", "ex2-pinch", "ex2-top-side", "ex3-pinch-x", "ex3-pinch-y"]
FORCE_CASES = ["ex1-pinch", "ex1-drag", "ex2-pinch", "ex3-pinch-x", "ex3-pinch-y"]


def plan_of(name: str, **kw: object) -> solver.Plan:
    return solver.plan(solver.load_scenario(SCENARIOS / f"{name}.json"), **kw)  # type: ignore[arg-type]


def stability_of(p: solver.Plan) -> float:
    assert p.best.stability is not None
    return float(p.best.stability)


def problem5(
    model: solver.GraspModel,
    force: np.ndarray,
    V: np.ndarray,
    f_fixed: np.ndarray | None = None,
    free: int | None = None,
    z_floor: float = 0.0,
    cost: np.ndarray | None = None,
):
    """Problem (5) over vertices V (N, 6), dense-in-spirit, solved by linprog.  Columns [z, f (n), k_1..k_N]."""
    n, m_k, s = model.n, model.m_k, model.s
    w = m_k + n * s
    N = len(V)
    G = model.R_half @ np.hstack([model.G_env, model.G_rob])
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    lo_list: list[float] = []
    hi_list: list[float] = []
    r = 0
    rhs = -model.R_half @ model.Q_known
    for j in range(N):
        base = 1 + n + j * w
        for a in range(6):
            rows += [r] * (w + 1)
            cols += [0, *list(range(base, base + w))]
            vals += [-V[j, a], *list(G[a])]
            lo_list.append(rhs[a])
            hi_list.append(rhs[a])
            r += 1
        for i in range(n):
            e = model.rob_edges_normal[i]
            c0 = base + m_k + i * s
            rows += [r] * (s + 1)
            cols += [*list(range(c0, c0 + s)), 1 + i]
            vals += [*list(e), -1.0 if force[i] else 0.0]
            lo_list.append(0.0 if force[i] else -np.inf)
            hi_list.append(0.0 if force[i] else model.f_max[i])
            r += 1
    A = sp.csr_matrix((vals, (rows, cols)), shape=(r, 1 + n + N * w))
    bounds: list[tuple[float | None, float | None]] = [(z_floor, None)]
    for i in range(n):
        if not force[i]:
            bounds.append((0.0, 0.0))
        elif f_fixed is not None and i != free:
            bounds.append((f_fixed[i], f_fixed[i]))
        else:
            bounds.append((0.0, model.f_max[i]))
    bounds += [(0.0, None)] * (N * w)
    lo, hi = np.array(lo_list), np.array(hi_list)
    eq = lo == hi
    c = np.zeros(A.shape[1])
    if cost is None:
        c[0] = -1.0
    else:
        c[: len(cost)] = cost
    res = linprog(
        c,
        A_ub=sp.vstack([A[~eq], -A[~eq & np.isfinite(lo)]]),
        b_ub=np.concatenate([hi[~eq], -lo[~eq & np.isfinite(lo)]]),
        A_eq=A[eq],
        b_eq=lo[eq],
        bounds=bounds,
        method="highs",
    )
    return res


def z_at(model, force, V, f) -> float:
    res = problem5(model, force, V, f_fixed=f)
    return float(res.x[0]) if res.status == 0 else -math.inf


@pytest.mark.parametrize("name", FORCE_CASES)
def test_the_band_ends_keep_z_and_just_outside_they_do_not(name: str) -> None:
    p = plan_of(name, analyse=True)
    a = p.analysis
    assert a is not None and a.f_com_band is not None
    force = mask_of(p.best.modes)
    f = np.array([0.0 if v is None else v for v in p.best.f_com])
    z_star = stability_of(p)
    floor = (1 - a.band_fraction) * z_star
    for i, band in enumerate(a.f_com_band):
        if not force[i]:
            assert band is None
            continue
        assert band is not None
        low, high = band
        assert low <= f[i] + 1e-9 <= high + 2e-9
        for end in (low, high):
            g = f.copy()
            g[i] = end
            assert z_at(p.model, force, p.model.l, g) >= floor - 1e-6 * z_star
        step = 1e-3 * p.model.f_max[i]
        if low - step > 0.0:
            g = f.copy()
            g[i] = low - step
            assert z_at(p.model, force, p.model.l, g) < floor
        if high + step < p.model.f_max[i]:
            g = f.copy()
            g[i] = high + step
            assert z_at(p.model, force, p.model.l, g) < floor


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(6, 6)))
    return q * np.sign(np.diag(r))


@pytest.mark.parametrize("name", PAPER)
def test_the_bracket_holds_against_brute_force(name: str) -> None:
    p = plan_of(name, analyse=True)
    br = p.analysis.bracket  # type: ignore[union-attr]
    assert br is not None
    z = stability_of(p)
    force = mask_of(p.best.modes)
    assert z * (1 - 1e-9) <= br.lower <= br.upper
    assert br.upper <= 1.10 * br.lower  # the goal on the paper's scenarios
    rng = np.random.default_rng(7)
    # from below: the paper's polytope and four random rotations of it still circumscribe the sphere
    V = np.vstack([p.model.l] + [p.model.l @ random_rotation(rng).T for _ in range(4)])
    res = problem5(p.model, force, V)
    assert res.status == 0
    assert float(res.x[0]) <= br.upper * (1 + 1e-7)
    # from above, at the commands of the lower bound: random unit directions, and directions near the limit
    f = np.array(br.f_com_lower)
    U = rng.normal(size=(800, 6))
    lim = p.model.R_half @ p.analysis.limiting_disturbance  # type: ignore[union-attr, operator]
    near = lim / np.linalg.norm(lim) + 0.15 * rng.normal(size=(200, 6))
    U = np.vstack([U, near])
    U /= np.linalg.norm(U, axis=1)[:, None]
    z_rand = z_at(p.model, force, U, f)
    assert br.lower <= z_rand * (1 + 1e-7)


@pytest.mark.parametrize("name", PAPER)
def test_the_limiting_disturbance_is_a_binding_vertex(name: str) -> None:
    p = plan_of(name, analyse=True)
    d = p.analysis.limiting_disturbance  # type: ignore[union-attr]
    assert d is not None and d.shape == (6,)
    z = stability_of(p)
    scaled = p.model.R_half @ d / z
    j = int(np.argmin(np.linalg.norm(p.model.l - scaled, axis=1)))
    assert np.allclose(scaled, p.model.l[j], atol=1e-9)
    f = np.array([0.0 if v is None else v for v in p.best.f_com])
    assert z_at(p.model, mask_of(p.best.modes), p.model.l[j : j + 1], f) == pytest.approx(z, rel=1e-6)


def problem8_feasible(model: solver.GraspModel, force: np.ndarray, allowed: list[int]) -> bool:
    """Problem (8)'s cone: k >= 0 on the allowed contacts' columns (position fingers only), G k = 0, sum k = 1."""
    G = np.hstack([model.G_env, model.G_rob])
    cols = contact_columns(model)
    m = len(model.env)
    keep = np.zeros(G.shape[1], dtype=bool)
    for j in allowed:
        if j >= m and force[j - m]:
            continue
        keep[cols[j]] = True
    if not keep.any():
        return False
    A = np.vstack([G[:, keep], np.ones(keep.sum())])
    b = np.concatenate([np.zeros(6), [1.0]])
    res = linprog(np.zeros(keep.sum()), A_eq=A, b_eq=b, bounds=[(0, None)] * int(keep.sum()), method="highs")
    return bool(res.status == 0)


@pytest.mark.parametrize("name", PAPER)
def test_witnesses_squeeze_and_are_minimal(name: str) -> None:
    p = plan_of(name, exhaustive=True, analyse=True)
    a = p.analysis
    assert a is not None
    m = len(p.model.env)
    have = dict(a.witnesses)
    for i, c in enumerate(p.combinations):
        if not c.internal_force:
            assert i not in have
            continue
        w = have[i]
        support = list(w.environment) + [m + f for f in w.fingers]
        assert all(c.modes[f] is solver.Mode.POSITION for f in w.fingers)
        assert problem8_feasible(p.model, c.force, support)
        for drop in support:
            assert not problem8_feasible(p.model, c.force, [j for j in support if j != drop])
    d = p.to_dict()
    for i, w in have.items():
        assert d["combinations"][i]["witness"] == w.to_dict()


@pytest.mark.parametrize(("name", "fraction"), [(n, 0.9) for n in PAPER] + [("ex1-drag", 0.5), ("ex2-pinch", 0.5)])
def test_min_force_is_the_least_total_command(name: str, fraction: float) -> None:
    z_star = stability_of(plan_of(name))
    Z = fraction * z_star
    p = plan_of(name, objective="min-force", min_stability=Z)
    assert p.stable
    totals = []
    for c in p.combinations:
        if c.internal_force:
            continue
        force = c.force
        cost = np.zeros(1 + p.model.n)
        cost[1:] = np.where(force, 1.0, 0.0)
        res = problem5(p.model, force, p.model.l, z_floor=Z, cost=cost)
        if res.status == 2:
            assert c.stability is None
            continue
        assert res.status == 0
        total = sum(f for f in c.f_com if f is not None)
        assert total == pytest.approx(res.fun, abs=1e-6)
        assert c.stability is not None and c.stability >= Z * (1 - 1e-9)
        totals.append(total)
    best_total = sum(f for f in p.best.f_com if f is not None)
    assert best_total == pytest.approx(min(totals), abs=1e-6)
    d = p.to_dict()
    assert d["objective"] == {"kind": "min-force", "min_stability": Z}


def test_min_force_above_the_best_stability_has_no_stable_mode() -> None:
    z_star = stability_of(plan_of("ex1-pinch"))
    p = plan_of("ex1-pinch", objective="min-force", min_stability=1.5 * z_star)
    assert not p.stable
    assert all(c.stability is None for c in p.combinations)


def test_plan_keys_and_read_plan() -> None:
    p = plan_of("ex2-pinch", analyse=True)
    d = p.to_dict()
    best = d["best"]
    assert best["band_fraction"] == 0.1
    assert best["f_com_band"][1] is None and len(best["f_com_band"][0]) == 2
    lo, hi = best["stability_bracket"]
    assert lo <= hi and best["stability_bracket_directions"] >= 76
    assert len(best["limiting_disturbance"]) == 6
    assert solver.read_plan(d).to_dict()["best"]["stability_bracket"] == [lo, hi]


def test_analysis_of_an_unstable_plan_is_empty() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    d = sc.to_dict()
    for f in d["fingers"]:
        f["f_max"] = 1e-3
    p = solver.plan(solver.load_scenario(d), analyse=True)
    if p.stable:
        pytest.skip("still stable")
    assert p.analysis is not None and p.analysis.bracket is None and p.analysis.f_com_band is None
