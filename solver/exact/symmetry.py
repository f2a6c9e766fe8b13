"""Symmetries of problem (5).

A reflection or rotation of the grasp that maps one mode mask's problem onto another's (a pinch and its mirror image),
so that only one of the two is solved (``cutting_plane.CuttingPlane.solve_many``).

A signed permutation S of the object frame's axes (through the centre of mass) acts on wrenches as
T_0 = diag(S, det(S) S) (a moment is a cross product), a signed permutation of the six wrench rows.
With a permutation pi of the fingers it is a symmetry of the model when, on the rows of the vertex
blocks themselves (``Columns.P``: D R^(1/2) wrench rows, then one row per finger, the rows mapped by
T_0 and pi):

- it maps every column of P onto a column of P: the environment's cone edges onto theirs, finger i's
  onto finger pi(i)'s, its slack column onto pi(i)'s;
- it keeps the right-hand side c_0 (D R^(1/2) Q_known and every f_max) and the row scale D, so that it
  maps the sphere vertices' rows D l_j onto each other (l_j -> l_sigma(j), eq. 9: the vertex set is
  closed under signed permutations).

Then block j of mask A at (z, f) is block sigma(j) of mask pi(A) at (z, f o pi^-1), its rows and
columns permuted: problem (5) of pi(A) is that of A with its rows, columns and vertices renamed, and has
the same optimum z.  "Maps onto" is to ``Tolerances.symmetry`` of the data's scale (the data are computed from
mirrored geometry in float64); the mirrored answer is checked again as a certificate of every block
(``CuttingPlane._mirror``), so a false symmetry cannot give an infeasible answer.  Candidates are found
cheaply first (``candidates``: the contact points, the cone edges' sums and Q_known); ``verify`` then
checks the definition.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: skew(p)[2, 1] = p_0, skew(p)[0, 2] = p_1, skew(p)[1, 0] = p_2, in W_rob's moment rows (3 + row)
_SKEW_ROWS = np.array([5, 3, 4])
_SKEW_COLS = np.array([1, 2, 0])


@dataclass(frozen=True, eq=False)
class Symmetry:
    """A signed permutation of a block's rows that maps problem (5) of a mask onto that of its image.

    ``fingers`` (n,): finger i becomes finger ``fingers[i]``.  ``rows`` (6 + n,), ``signs`` (6 + n,):
    a block row vector v becomes v' with v'[rows[r]] = signs[r] v[r].  ``columns`` (W,): column c of
    ``Columns.P`` becomes column ``columns[c]``.  ``vertices`` (N,): block j becomes block
    ``vertices[j]``.
    """

    fingers: IntArray
    rows: IntArray
    signs: FloatArray
    columns: IntArray
    vertices: IntArray
    known_back: IntArray | None = None  # the inverse of ``vertices`` where known (``_vertex_map`` keeps it)

    @functools.cached_property
    def back_vertices(self) -> IntArray:
        """(N,): the inverse of ``vertices``."""
        return np.argsort(self.vertices) if self.known_back is None else self.known_back

    @functools.cached_property
    def back_columns(self) -> IntArray:
        """(m_k + n s,): the inverse of ``columns`` on the block's columns (which map onto themselves)."""
        return np.argsort(self.columns[: len(self.columns) - len(self.fingers)])

    def mask(self, force: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """(n,) bool: the image of mode mask ``force`` (finger ``fingers[i]`` has finger i's mode)."""
        out = np.empty_like(force)
        out[self.fingers] = force
        return out

    def map_rows(self, Y: FloatArray) -> FloatArray:
        """(e, 6 + n): the image of block row vectors Y (e, 6 + n), a cut rho say."""
        out = np.empty_like(Y)
        out[:, self.rows] = Y * self.signs
        return out


@functools.lru_cache(maxsize=1)
def _axis_maps() -> tuple[FloatArray, ...]:
    """Return the 47 signed permutations S of three axes other than the identity (3, 3)."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            S = np.zeros((3, 3))
            S[np.arange(3), perm] = signs
            if not np.array_equal(S, np.eye(3)):
                S.setflags(write=False)
                out.append(S)
    return tuple(out)


_DIGITS = 3 ** np.arange(6)


@functools.lru_cache(maxsize=4)
def _sign_lookup(l_bytes: bytes, shape: tuple[int, int]) -> IntArray:
    """Return the vertex of each sign pattern, (3^6,), -1 for none.

    A pattern's digits: 0 zero, 1 positive, 2 negative.  Where two vertices share one, every entry is -1 (no
    symmetry is then found).
    """
    codes = (np.sign(np.frombuffer(l_bytes).reshape(shape)).astype(np.int64) % 3) @ _DIGITS
    out = np.full(3**6, -1, dtype=np.int64)
    if len(set(codes.tolist())) == len(codes):  # distinct (np.unique would import numpy.ma: 4 ms of a start)
        out[codes] = np.arange(len(codes))
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=1)
def _stacked() -> tuple[FloatArray, FloatArray, IntArray, FloatArray]:
    """Return ``_axis_maps`` stacked (47, 3, 3), their T_0, and T_0 as a signed permutation (read-only).

    T_0 = diag(S, det(S) S) of each (47, 6, 6); as a signed permutation of the wrench rows, (T_0 v)_r = sign[r]
    v[perm[r]]: perm (47, 6), sign (47, 6).
    """
    S = np.stack(_axis_maps())
    T0 = np.zeros((len(S), 6, 6))
    T0[:, :3, :3] = S
    T0[:, 3:, 3:] = np.linalg.det(S)[:, None, None] * S
    perm = np.abs(T0).argmax(axis=2)
    sign = np.take_along_axis(T0, perm[:, :, None], axis=2)[:, :, 0]
    for a in (S, T0, perm, sign):
        a.setflags(write=False)
    return S, T0, perm, sign


@functools.lru_cache(maxsize=64)
def _point_entries(n: int, width: int) -> IntArray:
    """(n, 3): where finger i's contact point lies in W_rob (6, ``width``) read flat: skew(p) in its moment rows."""
    out = _SKEW_ROWS[None, :] * width + 3 * np.arange(n)[:, None] + _SKEW_COLS[None, :]
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Candidate:
    """An axis map S (index ``index`` into the 47) that maps the fingers' contact points onto each other.

    It maps finger i onto ``fingers[i]`` (not every finger onto itself), and keeps the sums of the cone edges'
    wrenches and Q_known.
    """

    index: int
    fingers: tuple[int, ...]

    def image(self, mask: tuple[bool, ...]) -> tuple[bool, ...]:
        """Return the image of mode mask ``mask``: finger ``fingers[i]`` has finger i's mode."""
        return tuple(mask[self.fingers.index(f)] for f in range(len(mask)))


def candidates(model: GraspModel, tol: Tolerances = DEFAULT) -> tuple[Candidate, ...]:
    """Return the axis maps that map the fingers' contact points onto each other and move a finger.

    Cheap where there is none: two fingers must have the same distances from the centre of mass along
    the axes (else every candidate keeps every finger); a map must keep the sums of the environment's and
    the fingers' cone edge wrenches and Q_known (all 47 tested at once: a motion that breaks the
    symmetry mostly ends it there); then the contact points.
    """
    n = model.n
    if n < 2:
        return ()
    # the fingers' contact points relative to the centre of mass, from W_rob's moment rows (skew(p))
    p = model.W_rob.take(_point_entries(n, model.W_rob.shape[1]))  # (n, 3)
    # what a signed permutation keeps of a point: its sorted |coordinates| (plain floats: a few fingers)
    points = p.tolist()
    keys = [sorted(map(abs, q)) for q in points]
    reach = tol.symmetry * max(1.0, max(k[2] for k in keys))
    if not any(max(abs(a - b) for a, b in zip(keys[i], keys[j])) <= reach for i in range(n) for j in range(i + 1, n)):
        return ()  # no two fingers alike: every map keeps every finger
    S_all, T0_all, _, _ = _stacked()
    # T_0 permutes the columns of G_env and of G_rob and keeps Q_known: it keeps their sums (all 47 at once)
    sums = np.empty((6, 3))
    np.add.reduce(model.G_env, axis=1, out=sums[:, 0])
    np.add.reduce(model.G_rob, axis=1, out=sums[:, 1])
    sums[:, 2] = model.Q_known
    # a sum of k columns matched to tol.symmetry keeps to k times that (the test is only a necessary one)
    room = tol.symmetry * (model.m_k + n * model.s + 1) * max(1.0, float(np.abs(sums).max()))
    keep = (np.abs(T0_all @ sums - sums).max(axis=(1, 2)) <= room).nonzero()[0]
    if not len(keep):
        return ()
    if len(keep) * n * n <= FEW_POINT_GAPS and all(math.isfinite(v) for q in points for v in q):
        return _point_candidates(keep.tolist(), points, reach)
    gap = np.abs((S_all[keep] @ p.T)[:, :, :, None] - p.T[None, :, None, :]).max(axis=1)  # (c, n, n)
    image = gap.argmin(axis=2)  # (c, n): finger i onto image[i]
    close = (gap.min(axis=2).max(axis=1) <= reach) & (image != np.arange(n)).any(axis=1)
    return tuple(
        Candidate(a, tuple(pi)) for a, pi in zip(keep[close].tolist(), image[close].tolist()) if len(set(pi)) == n
    )


#: Up to how many (map, finger, finger) gaps ``candidates`` computes in plain floats (a pinch's one or two maps).
FEW_POINT_GAPS = 64


@functools.lru_cache(maxsize=1)
def _axis_perms() -> tuple[tuple[tuple[int, int, int], tuple[float, float, float]], ...]:
    """``_axis_maps`` as signed permutations: (S p)[r] = signs[r] p[perm[r]], as plain numbers."""
    out = []
    for S in _axis_maps():
        perm = np.abs(S).argmax(axis=1)
        out.append((tuple(perm.tolist()), tuple(S[np.arange(3), perm].tolist())))
    return tuple(out)


def _point_candidates(keep: list[int], points: list[list[float]], reach: float) -> tuple[Candidate, ...]:
    """``candidates``' test of the contact points for the axis maps ``keep``, in plain floats.

    The numbers of the array test: S p of a signed permutation S is exact (+-p[perm], the sign of a zero
    aside, which no |S p - q| sees), the gaps' maxima and minima exact, the first of equal gaps taken.
    """
    n, perms, out = len(points), _axis_perms(), []
    for a in keep:
        perm, signs = perms[a]
        image, worst = [], 0.0
        for q in points:
            mapped = [signs[r] * q[perm[r]] for r in range(3)]
            gaps = [max(abs(u - v) for u, v in zip(mapped, other)) for other in points]
            least = min(gaps)
            image.append(gaps.index(least))
            worst = max(worst, least)
        if worst <= reach and image != list(range(n)) and len(set(image)) == n:
            out.append(Candidate(a, tuple(image)))
    return tuple(out)


def symmetries(model: GraspModel, P: FloatArray, d: FloatArray, tol: Tolerances = DEFAULT) -> tuple[Symmetry, ...]:
    """Every symmetry of the model (see the module docstring) that moves a finger.

    ``P`` (6 + n, W): ``Columns.P`` (the environment's m_k columns, each finger's s, then each finger's
    slack column); ``d`` (6,): its wrench-row scale.
    """
    found = (verify(model, P, d, c, tol) for c in candidates(model, tol))
    return tuple(sym for sym in found if sym is not None)


def verify(
    model: GraspModel, P: FloatArray, d: FloatArray, candidate: Candidate, tol: Tolerances = DEFAULT
) -> Symmetry | None:
    """Return the symmetry of ``candidate`` (see ``symmetries``), or None where it is none.

    The definition, on the rows of problem (5) themselves: P's rows mapped are its columns permuted (the
    fingers' cone edges matched onto each other's, the environment's too), c_0 is kept, the row scale is
    kept (so the vertices D l_j map as the l_j, found by their sign patterns).
    """
    n, s, m_k = model.n, model.s, model.m_k
    pi, rows, signs = _row_map(candidate.index, candidate.fingers)
    perm = _stacked()[2][candidate.index]
    room = tol.symmetry * max(1.0, float(np.abs(P).max()))
    c0 = np.concatenate([d * (model.R_half @ model.Q_known), model.f_max])
    if np.abs(c0 * signs - c0[rows]).max() > tol.symmetry * max(1.0, float(np.abs(c0).max())) or np.abs(
        d[perm] - d
    ).max() > tol.symmetry * float(d.max()):
        return None
    W0 = m_k + n * s  # the block's columns: the environment's, then each finger's s
    Pm = np.empty((len(P), W0))
    Pm[rows] = P[:, :W0] * signs[:, None]  # the image of every column
    gap = np.abs(Pm[:, :, None] - P[:, None, :W0]).max(axis=0)  # (W0, W0)
    gap[_foreign_columns(m_k, s, candidate.fingers)] = np.inf
    onto = gap.argmin(axis=1)  # column c onto column onto[c]
    if float(gap.min(axis=1).max(initial=0.0)) > room or len(set(onto.tolist())) != W0:
        return None
    vertices = _vertex_map(model.l.tobytes(), model.l.shape, candidate.index)
    if vertices is None:
        return None
    columns = np.concatenate([onto, W0 + pi])  # a slack column onto its finger's image's (both unit columns)
    return Symmetry(pi, rows, signs, columns.astype(np.int64), *vertices)


@functools.lru_cache(maxsize=64)
def _row_map(index: int, fingers: tuple[int, ...]) -> tuple[IntArray, IntArray, FloatArray]:
    """``Symmetry``'s fingers, rows and signs of axis map ``index`` with the fingers' map ``fingers`` (read-only)."""
    pi = np.array(fingers, dtype=np.int64)
    _, _, perm_all, sign_all = _stacked()
    perm, sign = perm_all[index], sign_all[index]
    rows = np.empty(6 + len(fingers), dtype=np.int64)  # v'[rows[r]] = signs[r] v[r]
    rows[perm] = np.arange(6)
    rows[6:] = 6 + pi
    signs = np.ones(6 + len(fingers))
    signs[perm] = sign
    for a in (pi, rows, signs):
        a.setflags(write=False)
    return pi, rows, signs


@functools.lru_cache(maxsize=64)
def _foreign_columns(m_k: int, s: int, fingers: tuple[int, ...]) -> NDArray[np.bool_]:
    """(W0, W0): where column c's image cannot lie, column c' outside the group c maps onto (read-only).

    The groups: the environment's m_k columns, then each finger's s; finger i's go onto finger ``fingers[i]``'s.
    """
    group = np.concatenate([np.full(m_k, -1), np.arange(len(fingers)).repeat(s)])  # -1: the environment's
    image = np.concatenate([[-1], np.array(fingers, dtype=np.int64)])[group + 1]  # the group a column's image lies in
    out = image[:, None] != group[None, :]
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def _vertex_map(l_bytes: bytes, shape: tuple[int, int], index: int) -> tuple[IntArray, IntArray] | None:
    """(N,): the vertex T l_j is, for the axis map ``index``, and its inverse (read-only).

    None where T does not map the vertices onto themselves.  T l_j: the sphere vertices' signs and axes
    permuted (exact in float), found by their sign patterns.
    """
    l = np.frombuffer(l_bytes).reshape(shape)
    _, _, perm_all, sign_all = _stacked()
    lm = l[:, perm_all[index]] * sign_all[index]
    vertices = _sign_lookup(l_bytes, shape)[(np.sign(lm).astype(np.int64) % 3) @ _DIGITS]
    if int(vertices.min()) < 0 or not np.array_equal(lm, l[vertices]):
        return None
    back = np.argsort(vertices)
    for a in (vertices, back):
        a.setflags(write=False)
    return vertices, back
