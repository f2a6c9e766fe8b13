"""The master of the cutting planes (``solver.master``): the closed form for one free command, the dual
simplex for several (the same optimum as HiGHS, an exact vertex, kept across rounds), and HiGHS where
the dual simplex gives no answer."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
from solver.exact import master
from solver.formulation.lp import LPStatus
from tests.helpers import STRICT


def _reference(H: np.ndarray, G: np.ndarray, r: np.ndarray, hi: np.ndarray) -> tuple[int, float]:
    """scipy's HiGHS on max z s.t. z H + G f <= r, 0 <= f <= hi, z >= 0: (status, z)."""
    k = len(hi)
    c = np.zeros(1 + k)
    c[0] = -1.0
    res = scipy.optimize.linprog(
        c, A_ub=np.column_stack([H, G]), b_ub=r, bounds=[(0, None)] + [(0, float(h)) for h in hi], method="highs"
    )
    return res.status, (-res.fun if res.status == 0 else math.nan)


tenths = st.integers(-30, 30).map(lambda v: v / 10)  # well-scaled numbers, ties and zeros among them
masters = st.integers(2, 4).flatmap(
    lambda k: st.tuples(
        st.just(k),
        st.lists(
            st.tuples(
                st.integers(0, 30).map(lambda v: v / 10),
                st.lists(tenths, min_size=k, max_size=k),
                st.integers(-20, 80).map(lambda v: v / 10),
            ),
            min_size=1,
            max_size=40,
        ),
        st.lists(st.integers(5, 100).map(lambda v: v / 10), min_size=k, max_size=k),
        st.integers(1, 4),
    )
)


@settings(max_examples=300, deadline=None)
@given(masters)
def test_dual_simplex_equals_highs(case: tuple[int, list, list, int]) -> None:
    """Random masters (2-4 free commands; flat cuts, ties and degenerate vertices among them), the cuts
    given in a few batches as the rounds of the method give them: the same status and z as scipy's
    HiGHS, at a vertex that keeps every cut and bound to rounding; infeasible where HiGHS says so."""
    k, cuts, hi_list, batches = case
    H = np.array([c[0] for c in cuts])
    H[0] = max(H[0], 0.5)  # one cut bounds z
    G = np.array([c[1] for c in cuts])
    r = np.array([c[2] for c in cuts])
    hi = np.array(hi_list)
    simplex = master.DualSimplex(np.zeros(k), hi, STRICT)
    ends = np.linspace(0, len(H), batches + 1).round().astype(int)
    got = None
    for a, b in itertools.pairwise(ends):
        simplex.add(H[a:b], G[a:b], r[a:b])
        if b > 0 and (H[:b] > STRICT.cut).any():
            got = simplex.solve(STRICT.cut)
            if got.status is LPStatus.INFEASIBLE:  # more cuts cannot make it feasible again
                break
    assert got is not None
    status, z = _reference(H, G, r, hi)
    if got.status is LPStatus.INFEASIBLE:
        assert status == 2
        return
    assert got.status is LPStatus.OPTIMAL, got.detail
    assert status == 0
    assert math.isclose(got.z, z, rel_tol=1e-9, abs_tol=1e-9)
    u = np.concatenate([[got.z], got.f])
    room = 1e-11 * max(1.0, float(np.abs(r).max()), float(np.abs(u).max()))
    assert float((np.column_stack([H, G]) @ u - r).max()) <= room
    assert (got.f >= 0.0).all() and (got.f <= hi).all()


def test_dual_simplex_goes_on_from_its_basis() -> None:
    """A solve stopped by its pivot limit keeps where it got to: the next one goes on from there to the
    optimum, and a solve with nothing new makes no pivot."""
    rng = np.random.default_rng(3)
    H = rng.uniform(0.1, 2.0, 30)
    G = rng.uniform(-1.0, 1.0, (30, 3))
    r = rng.uniform(1.0, 5.0, 30)
    hi = np.full(3, 10.0)
    simplex = master.DualSimplex(np.zeros(3), hi, STRICT)
    simplex.add(H, G, r)
    stopped = simplex.solve(STRICT.cut, limit=1)
    assert stopped.status is LPStatus.ITERATION_LIMIT and stopped.pivots == 1
    done = simplex.solve(STRICT.cut)
    assert done.status is LPStatus.OPTIMAL
    assert math.isclose(done.z, _reference(H, G, r, hi)[1], rel_tol=1e-9)
    again = simplex.solve(STRICT.cut)
    assert again.status is LPStatus.OPTIMAL and again.pivots == 0 and again.z == done.z
    assert simplex.pivots == 1 + done.pivots


def test_no_cut_bounds_z() -> None:
    """Without a cut that bounds z the dual simplex gives no answer (z is unbounded over the box)."""
    simplex = master.DualSimplex(np.zeros(2), np.full(2, 5.0), STRICT)
    simplex.add(np.zeros(2), np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([1.0, 1.0]))
    got = simplex.solve(STRICT.cut)
    assert got.status is LPStatus.ERROR and "bounds z" in got.detail


def test_several_commands_go_on_in_highs(monkeypatch: pytest.MonkeyPatch) -> None:
    """From the first round the dual simplex gives no answer, ``SeveralCommands`` asks HiGHS, with every
    cut so far: the same z, at an exact vertex."""
    model = solver.build_model(
        solver.load_scenario(
            {
                "format": "graspless-scenario/1",
                "object": {"shape": {"box": [2, 2, 1]}, "mass": 1.0},
                "environment": {"floor": {"mu": 0.2}},
                "motion": {"linear": [-1, 0, 0]},
                "finger_defaults": {"mu": 0.5, "f_max": 10.0},
                "fingers": [{"point": p} for p in ([1, 0.5, 0], [0, 1, 0], [0, -1, 0])],
            }
        )
    )
    force = np.array([True, True, True])
    free = force.nonzero()[0]
    rng = np.random.default_rng(5)
    H, G, r = rng.uniform(0.1, 2.0, 20), rng.uniform(-1.0, 1.0, (20, 3)), rng.uniform(1.0, 5.0, 20)
    both = master.SeveralCommands(model, force, free, STRICT)
    first, exact = both.solve(H[:10], G[:10], r[:10])
    assert first is not None and exact and both.simplex is not None
    monkeypatch.setattr(
        master.DualSimplex,
        "solve",
        lambda self, *a, **k: master.MasterResult(
            LPStatus.ITERATION_LIMIT, float("nan"), np.zeros(self.k), 0, "patched"
        ),
    )
    out, exact = both.solve(H, G, r)
    assert both.simplex is None and both.session is not None and exact
    assert out is not None
    assert math.isclose(out[0], _reference(H, G, r, model.f_max[free])[1], rel_tol=1e-9)
    assert both.session.shape[0] == 20  # every cut, each once


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=12),
    st.floats(0, 3),
    st.floats(0, 3),
    st.none() | st.floats(-1, 7),
    st.booleans(),
)
def test_master_peak_is_the_maximum(
    lines: list[tuple[float, float]], lo: float, width: float, start: float | None, flat: bool
) -> None:
    """The walk finds max over [lo, hi] of min_e (c_e + s_e f): no grid point is higher; from any start
    (inside, outside, on a plateau) the same peak, at the leftmost f attaining it (up to the walk's
    tolerance: lines within 1e-13 of the minimum count as attaining it)."""
    c = np.array([a for a, _ in lines])
    s = np.array([b for _, b in lines])
    if flat:  # a plateau: the top line level
        s[int(np.argmax(c))] = 0.0
    hi = lo + width
    z, f = master.master_peak(c, s, lo, hi, start)
    assert lo <= f <= hi
    assert math.isclose(z, float((c + s * f).min()), rel_tol=1e-12, abs_tol=1e-12)
    grid = np.linspace(lo, hi, 401)
    phi = (c[None, :] + s[None, :] * grid[:, None]).min(axis=1)
    best = phi.max()
    tol = 1e-9 * max(1.0, abs(best))
    assert z >= best - tol
    z0, f0 = master.master_peak(c, s, lo, hi)  # from lo: the leftmost f attaining the peak
    assert math.isclose(z, z0, rel_tol=1e-9, abs_tol=1e-9)
    if not math.isclose(f, f0, rel_tol=1e-9, abs_tol=1e-9):  # only where a line is flat to within 1e-13
        between = np.linspace(min(f, f0), max(f, f0), 101)
        flat = (c[None, :] + s[None, :] * between[:, None]).min(axis=1)
        assert np.all(flat >= z0 - 1e-12 * max(1.0, abs(z0)))
