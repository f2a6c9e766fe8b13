"""LP data built without a solver: shapes, names and the paper's structure."""

from __future__ import annotations

import numpy as np
import pytest

import solver
from solver.formulation.internal_force import build_internal_force_lp
from solver.formulation.stability import build_stability_lp, stability_block, wrench_row_scale
from solver.mechanics.contacts import cone_edges, sliding_edge, tangent_basis
from solver.mechanics.model import scaling_half, skew, sphere_vertices, wrench_matrix
from tests.helpers import SCENARIOS


@pytest.fixture(scope="module")
def pinch() -> solver.GraspModel:
    return solver.build_model(solver.load_scenario(SCENARIOS / "ex1-pinch.json"))


def test_sphere_vertices_eq9() -> None:
    l = sphere_vertices()
    k = 2 * np.sqrt(3 - np.sqrt(6))
    assert l.shape == (76, 6)
    assert k == pytest.approx(1.48, abs=0.005)
    assert np.allclose(np.linalg.norm(l, axis=1), k)
    assert len({tuple(np.round(v, 12)) for v in l}) == 76
    # the facets touch the unit sphere: the polytope's inradius is 1 along (1,1,0,0,0,0)/sqrt(2) etc.
    assert np.allclose(l.sum(axis=0), 0.0)


def test_cone_convention() -> None:
    n = np.array([0.0, 0.0, 1.0])
    t1, t2 = tangent_basis(n)
    assert np.allclose(t1, [1, 0, 0]) and np.allclose(t2, [0, 1, 0])
    n = np.array([-1.0, 0.0, 0.0])  # |n.x| >= 0.9: reference y
    t1, t2 = tangent_basis(n)
    assert np.allclose(t1, [0, 1, 0]) and np.allclose(t2, [0, 0, -1])
    C = cone_edges(np.array([0.0, 0.0, 1.0]), 0.5, 6, 0.0)
    assert C.shape == (3, 6)
    assert np.allclose(np.linalg.norm(C, axis=0), 1.0)
    assert np.allclose(C[:, 0], np.array([0.5, 0, 1]) / np.sqrt(1.25))
    assert np.allclose(C[2], 1 / np.sqrt(1.25))  # all on the true cone
    C30 = cone_edges(np.array([0.0, 0.0, 1.0]), 0.5, 6, 30.0)
    assert np.allclose(C30[:, 0], np.array([0.5 * np.cos(np.pi / 6), 0.5 * np.sin(np.pi / 6), 1]) / np.sqrt(1.25))
    c = sliding_edge(np.array([0.0, 0.0, 1.0]), 0.2, np.array([-1.0, 0.0, 0.0]))
    assert np.allclose(c[:, 0], np.array([0.2, 0, 1]) / np.sqrt(1.04))


def test_wrench_matrix() -> None:
    p = np.array([[1.0, 2.0, 3.0], [0.0, -1.0, 0.5]])
    W = wrench_matrix(p)
    assert W.shape == (6, 6)
    f = np.array([0.3, -0.2, 0.7])
    assert np.allclose(W[:, :3] @ f, np.concatenate([f, np.cross(p[0], f)]))
    assert np.allclose(skew(p[1]) @ f, np.cross(p[1], f))


def test_scaling_eq7(pinch: solver.GraspModel) -> None:
    R_half = pinch.R_half
    R = R_half.T @ R_half
    J = np.diag([5 / 12, 5 / 12, 2 / 3])
    assert np.allclose(R[:3, :3], np.eye(3)) and np.allclose(R[3:, 3:], np.linalg.inv(J))
    assert np.allclose(np.triu(R_half), R_half)  # upper Cholesky factor
    # a non-diagonal inertia: ||Q||_R == ||R_half Q||
    sc = solver.load_scenario(
        {
            **solver.load_scenario(SCENARIOS / "ex1-pinch.json").to_dict(),
            "object": {
                "shape": {"box": [2, 2, 1]},
                "mass": 2.0,
                "inertia": [[1, 0.2, 0.1], [0.2, 1.5, 0.0], [0.1, 0.0, 2.0]],
            },
        }
    )
    Rh = scaling_half(sc)
    Jn = np.array([[1, 0.2, 0.1], [0.2, 1.5, 0.0], [0.1, 0.0, 2.0]])
    Q = np.array([1.0, -2.0, 0.5, 0.3, 0.7, -0.4])
    R = np.eye(6)
    R[3:, 3:] = 2.0 * np.linalg.inv(Jn)
    assert np.linalg.norm(Rh @ Q) == pytest.approx(np.sqrt(Q @ R @ Q))


def test_model_shapes(pinch: solver.GraspModel) -> None:
    m, n, s = 4, 2, 6
    assert pinch.W_env.shape == (6, 3 * m)
    assert pinch.C_env.shape == (3 * m, m)  # sliding: one column each
    assert pinch.W_rob.shape == (6, 3 * n)
    assert pinch.C_rob.shape == (3 * n, n * s)
    assert pinch.N_rob.shape == (3 * n, n)
    assert np.allclose(pinch.N_rob.T @ pinch.C_rob, np.kron(np.eye(n), np.ones((1, s))) / np.sqrt(1.25))
    assert np.allclose(pinch.G_env, pinch.W_env @ pinch.C_env)


def test_internal_force_lp_is_feasibility_form(pinch: solver.GraspModel) -> None:
    lp = build_internal_force_lp(pinch, np.array([False, False]))
    rows, cols = lp.shape
    assert (rows, cols) == (7, 4 + 2 * 6)
    assert np.all(lp.c == 0.0)
    assert np.allclose(lp.row_lower, [0, 0, 0, 0, 0, 0, 1]) and np.allclose(lp.row_upper, lp.row_lower)
    assert np.allclose(lp.A.toarray()[6], 1.0)  # b^T k = 1
    assert np.allclose(np.abs(lp.A.toarray()[:6]).max(axis=1), 1.0)  # wrench rows normalised
    assert np.all(lp.col_lower == 0.0) and np.all(np.isinf(lp.col_upper))
    # a force finger drops out (A_pos zeroes it, b_rob_i = 0): its columns are fixed at 0
    lp_f = build_internal_force_lp(pinch, np.array([True, False]))
    assert np.all(lp_f.col_upper[4:10] == 0.0) and np.all(np.isinf(lp_f.col_upper[10:]))
    assert (lp_f.A != lp.A).nnz == 0  # the same structure for every combination


def test_stability_lp_structure(pinch: solver.GraspModel) -> None:
    force = np.array([True, False])
    lp, lay = build_stability_lp(pinch, force)
    N, n, s, m_k = 76, 2, 6, 4
    assert lp.maximize and lp.c[0] == 1.0 and np.count_nonzero(lp.c) == 1
    assert lp.shape == (N * (6 + n), 1 + n + N * (m_k + n * s))
    assert lay.first == 3 and lay.width == m_k + n * s
    A = lp.A.tocsr()
    d = wrench_row_scale(pinch)
    B = stability_block(pinch)
    assert np.allclose(B[:6], d[:, None] * (pinch.R_half @ np.hstack([pinch.G_env, pinch.G_rob])))
    j = 17
    rows = slice(j * (6 + n), (j + 1) * (6 + n))
    assert np.allclose(A[rows, lay.block(j)].toarray(), B)
    assert np.allclose(A[rows, 0].toarray()[:6, 0], -d * pinch.l[j])  # z l_j moved left
    assert A[rows, 1].toarray()[6, 0] == -1.0  # f_com_0 in finger 0's row
    assert A[rows, 2].toarray()[7, 0] == -1.0  # f_com_1 in finger 1's row
    assert A[rows, 1].toarray()[7, 0] == 0.0
    lo, hi = lp.row_lower[rows], lp.row_upper[rows]
    assert np.allclose(lo[:6], -d * (pinch.R_half @ pinch.Q_known)) and np.allclose(hi[:6], lo[:6])
    assert lo[6] == 0.0 and hi[6] == 0.0  # force finger: normal = f_com
    assert lo[7] == -np.inf and hi[7] == 10.0  # position finger: normal <= f_max
    assert lp.col_lower[0] == 0.0 and lp.col_upper[0] == np.inf  # z >= 0 (eq. 9 is symmetric)
    assert (lp.col_lower[1], lp.col_upper[1]) == (0.0, 10.0)  # free command of the force finger
    assert (lp.col_lower[2], lp.col_upper[2]) == (0.0, 0.0)  # position finger: f_com = 0
    # the matrix is the same for every combination; only bounds change
    other, _ = build_stability_lp(pinch, np.array([False, True]))
    assert (other.A != lp.A).nnz == 0
    # the numpy assembly equals a scipy kron assembly
    import scipy.sparse as sp

    ref = sp.hstack(
        [
            sp.csc_matrix(
                np.kron(np.ones((N, 1)), np.vstack([np.zeros((6, 1)), np.zeros((n, 1))]))
                - np.concatenate([np.hstack([d * pinch.l[q], np.zeros(n)]) for q in range(N)])[:, None]
            ),
            sp.csc_matrix(np.kron(np.ones((N, 1)), np.vstack([np.zeros((6, n)), -np.eye(n)]))),
            sp.kron(sp.identity(N), sp.csc_matrix(B)),
        ]
    ).toarray()
    assert np.allclose(lp.A.toarray(), ref)
    # fixing f_com fixes the column
    fixed, _ = build_stability_lp(pinch, force, np.array([7.5, np.nan]))
    assert (fixed.col_lower[1], fixed.col_upper[1]) == (7.5, 7.5)
