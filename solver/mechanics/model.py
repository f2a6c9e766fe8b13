"""The mechanical model of Section II-B: W_env, C_env, W_rob, C_rob, N_rob, Q_known, R.

Built once per scenario; the LP builders read it.  Shapes:

- ``W_env : (6, 3m)``, ``C_env : (3m, m_k)`` (m_k columns: s per static contact,
  1 per sliding contact), ``W_rob : (6, 3n)``, ``C_rob : (3n, n s)``,
  ``N_rob : (3n, n)``; their products ``G_env = W_env C_env : (6, m_k)`` and
  ``G_rob = W_rob C_rob : (6, n s)``.
- ``Q_known : (6,)`` [N, N m], gravity and the external wrench, object frame,
  moments about the centre of mass (eq. 3).
- ``R_half : (6, 6)``, R^(1/2) with ||Q||_R = ||R_half @ Q|| (eq. 6), R from
  eq. (7) (``inertia``) or I6 (``identity``).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.io.scenario import Finger, Scenario
from solver.kept import Kept
from solver.mechanics.contacts import EnvContact, FingerContact, env_contacts, finger_contact, finger_contacts
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]


def skew(p: FloatArray) -> FloatArray:
    """(3, 3) float: p x I3, the matrix of the cross product with ``p``."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


_EYE3 = np.eye(3)
_EYE3.setflags(write=False)


def wrench_matrix(points: FloatArray) -> FloatArray:
    """W : (6, 3m) float, [I3 ... I3; p_1 x I3 ... p_m x I3] (Section II-B)."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    m = len(P)
    S = np.zeros((m, 3, 3))  # skew(p_i) of every point at once
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -P[:, 2], P[:, 1], -P[:, 0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = P[:, 2], -P[:, 1], P[:, 0]
    W = np.zeros((6, 3 * m))
    W[:3].reshape(3, m, 3)[...] = _EYE3[:, None, :]  # I3 ... I3
    W[3:] = S.transpose(1, 0, 2).reshape(3, 3 * m)
    return W


def block_diag(blocks: list[FloatArray], rows: int = 3) -> FloatArray:
    """diag(B_1, ..., B_m) for blocks of ``rows`` rows and any number of columns."""
    cols = sum(b.shape[1] for b in blocks)
    out = np.zeros((rows * len(blocks), cols))
    c = 0
    for i, b in enumerate(blocks):
        out[rows * i : rows * i + rows, c : c + b.shape[1]] = b
        c += b.shape[1]
    return out


def scaling_half(scenario: Scenario) -> FloatArray:
    """R_half : (6, 6) float, the upper Cholesky factor R^(1/2) of R (eq. 6, 7).

    R = L L^T (L lower), so ||Q||_R^2 = Q^T R Q = ||L^T Q||^2 and R^(1/2) = L^T.
    """
    J = np.asarray(scenario.body.inertia, dtype=float)
    return _scaling_half(scenario.model.scaling, float(scenario.body.mass), J.tobytes())


@functools.lru_cache(maxsize=64)
def _scaling_half(scaling: str, M: float, J_bytes: bytes) -> FloatArray:
    """``scaling_half`` of one body (read-only, shared: a drag plans the same body again and again)."""
    if scaling == "identity":
        R_half = np.eye(6)
    else:
        J = np.frombuffer(J_bytes).reshape(3, 3)
        try:
            L = np.linalg.cholesky(M * np.linalg.inv(J))
        except np.linalg.LinAlgError:
            raise ScenarioError("object.inertia", "M J^-1 is not positive definite") from None
        R_half = np.eye(6)
        R_half[3:, 3:] = L.T
    R_half.setflags(write=False)
    return R_half


@functools.lru_cache(maxsize=4)
def _sphere_vertices(kind: str) -> FloatArray:
    if kind != "paper-76":
        raise ScenarioError("model.sphere", f"unknown sphere {kind!r}")
    k = 2.0 * np.sqrt(3.0 - np.sqrt(6.0))
    axes = np.vstack([np.eye(6), -np.eye(6)]) * k
    signs = ((np.arange(64)[:, None] >> np.arange(6)[None, ::-1]) & 1) * -2.0 + 1.0
    out = np.vstack([axes, signs * (k / np.sqrt(6.0))])
    out.setflags(write=False)
    return out


def sphere_vertices(kind: str = "paper-76") -> FloatArray:
    """Return the vertices l (N, 6) float of the polytope circumscribing the unit 6-sphere (eq. 9).

    ``paper-76``: the 12 points k e_i and the 64 points k/sqrt(6) (+-1, ..., +-1),
    k = 2 sqrt(3 - sqrt(6)).
    """
    return _sphere_vertices(kind)  # read-only, shared


@dataclass(frozen=True, eq=False)
class GraspModel:
    """Everything the LPs need, in the paper's names (see module docstring).

    ``rob_edges_normal : (n, s)``, the normal components n_i^T c_j of each
    finger's cone edges (the rows of N_rob^T C_rob); ``f_max : (n,)`` [N];
    ``l : (N, 6)`` sphere vertices; ``length : float`` [m], the object's extent,
    used to normalise moment rows.
    """

    env: tuple[EnvContact, ...]
    fingers: tuple[FingerContact, ...]
    W_env: FloatArray
    C_env: FloatArray
    W_rob: FloatArray
    C_rob: FloatArray
    N_rob: FloatArray
    G_env: FloatArray
    G_rob: FloatArray
    rob_edges_normal: FloatArray
    Q_known: FloatArray
    R_half: FloatArray
    f_max: FloatArray
    l: FloatArray
    s: int
    length: float

    @property
    def n(self) -> int:
        """Number of fingers."""
        return len(self.fingers)

    @property
    def m_k(self) -> int:
        """Number of environment force coefficients (columns of C_env)."""
        return int(self.C_env.shape[1])

    @functools.cached_property
    def R_half_G(self) -> FloatArray:
        """R^(1/2) [G_env, G_rob], (6, m_k + n s) float: each cone edge's wrench in the norm of eq. (6).

        ``weighted``; computed once, read-only; a model built from a base gets it with its arrays.
        """
        a = weighted_model(self.R_half, self.G_env, self.G_rob, self.s)
        a.flags.writeable = False
        return a

    def G_finger(self, i: int) -> FloatArray:
        """(6, s) float: W_rob_i C_rob_i, the wrench of finger i's cone edges."""
        return self.G_rob[:, i * self.s : (i + 1) * self.s]


def build_model(scenario: Scenario, tol: Tolerances = DEFAULT, base: GraspModel | None = None) -> GraspModel:
    """Assemble the model of eq. (3), (4), (6), (7) for a scenario.

    ``base``: the model of this scenario
    with some fingers elsewhere (a map's or a placement's other points): its environment's contacts and
    blocks, known wrench and scaling are taken as they are, and so is each finger contact it has at the
    same point with the same normal, mu and f_max.  Either way the model is the one built from scratch.
    """
    if base is not None:
        return model_with_fingers(scenario, base, scenario.fingers)
    env, env_blocks, Q_known = _environment(scenario, tol)
    fingers = finger_contacts(scenario)
    return _assemble(scenario, env, fingers, env_blocks, Q_known, scaling_half(scenario))


#: How many environments ``_environment`` keeps (their contacts, blocks and known wrench).
ENV_CACHE_SIZE = 32

_Environment = tuple[tuple[EnvContact, ...], tuple[FloatArray, FloatArray, FloatArray], FloatArray]
_ENVIRONMENTS: Kept[tuple[object, ...], _Environment] = Kept(ENV_CACHE_SIZE)


def _environment_key(scenario: Scenario, tol: Tolerances) -> tuple[object, ...]:
    """Everything the environment's part of the model is computed from, as bytes and numbers."""
    sc, body = scenario, scenario.body
    arrays = [sc.linear, sc.angular, sc.about, body.com, sc.rotation, sc.external_wrench]
    arrays += [a for c in sc.env for a in (c.point, c.normal)]
    numbers = (body.extent, body.mass, sc.gravity, tol.velocity, sc.model.cone_edges, sc.model.cone_phase_deg)
    return (b"".join(np.asarray(a, dtype=np.float64).tobytes() for a in arrays), numbers, tuple(c.mu for c in sc.env))


def _environment(scenario: Scenario, tol: Tolerances) -> _Environment:
    """Return the environment's contacts, (W_env, C_env, G_env) and Q_known (read-only, shared).

    Kept for the last ``ENV_CACHE_SIZE`` environments: a drag, a map or a placement moves only fingers, and
    plans the same environment again and again.
    """
    key = _environment_key(scenario, tol)
    known = _ENVIRONMENTS.get(key)
    if known is not None:
        return known
    env = env_contacts(scenario, tol)
    active = [c for c in env if c.edges.shape[1] > 0]
    com = scenario.body.com
    W_env = wrench_matrix(np.array([c.point - com for c in active]).reshape(-1, 3))
    C_env = block_diag([c.edges for c in active]) if active else np.zeros((0, 0))
    G_env = W_env @ C_env if active else np.zeros((6, 0))
    weight = scenario.rotation.T @ np.array([0.0, 0.0, -scenario.body.mass * scenario.gravity])
    Q_known = np.concatenate([weight, np.zeros(3)]) + scenario.external_wrench
    for a in (W_env, C_env, G_env, Q_known):
        a.setflags(write=False)
    return _ENVIRONMENTS.put(key, (env, (W_env, C_env, G_env), Q_known))


def model_with_fingers(scenario: Scenario, base: GraspModel, fingers: Sequence[Finger]) -> GraspModel:
    """``build_model(scenario with these fingers, base=base)`` without the scenario.

    A map's point whose plan may not be needed (nothing holds the object there) builds only its model.
    """
    if len(base.fingers) != len(fingers) or base.s != scenario.model.cone_edges:
        raise ScenarioError(
            "fingers",
            f"the base model has {len(base.fingers)} fingers of {base.s} cone edges, "
            f"the scenario {len(fingers)} of {scenario.model.cone_edges}",
        )
    s, phase = scenario.model.cone_edges, scenario.model.cone_phase_deg
    contacts = tuple(
        old
        if (
            old.mu == f.mu
            and old.f_max == f.f_max
            and old.point.tobytes() == f.point.tobytes()
            and old.normal.tobytes() == f.normal.tobytes()
        )
        else finger_contact(f, s, phase)
        for old, f in zip(base.fingers, fingers)
    )
    return _assemble(
        scenario, base.env, contacts, (base.W_env, base.C_env, base.G_env), base.Q_known, base.R_half, base
    )


def weighted(R_half: FloatArray, G: FloatArray) -> FloatArray:
    """Return R_half @ G, (6, k) float, one product per block of columns the model is built from.

    The blocks: the environment's, then each finger's s columns, so that a model built from a base has the very
    numbers of the model built from scratch (a product's rounding may depend on its shape).
    """
    return np.asarray(R_half @ np.ascontiguousarray(G))


def weighted_model(R_half: FloatArray, G_env: FloatArray, G_rob: FloatArray, s: int) -> FloatArray:
    """(6, m_k + n s) float: R^(1/2) [G_env, G_rob] by ``weighted`` blocks."""
    out = np.empty((6, G_env.shape[1] + G_rob.shape[1]))
    m_k = G_env.shape[1]
    out[:, :m_k] = weighted(R_half, G_env)
    for c in range(0, G_rob.shape[1], max(s, 1)):
        out[:, m_k + c : m_k + c + s] = weighted(R_half, G_rob[:, c : c + s])
    return out


def finger_terms(r_cross: FloatArray, f: FingerContact) -> tuple[FloatArray, FloatArray]:
    """Return (G_i (6, s), n_i^T C_rob_i (s,)) of finger contact ``f``, ``r_cross`` = skew(point - com).

    ``r_cross`` (3, 3).  The wrenches [c_j; r x c_j] of its cone edges and their normal components, finger by finger
    (each finger's numbers are the same whichever other fingers it is built with).
    """
    E = f.edges
    G = np.empty((6, E.shape[1]))
    G[:3] = E
    np.matmul(r_cross, E, out=G[3:])
    return G, np.asarray(f.normal @ E)


class _FingerPart(NamedTuple):
    """One finger's columns of the model: skew(p - com) (3, 3), G_i (6, s), n_i^T C_rob_i (s,), R^(1/2) G_i (6, s)."""

    r_cross: FloatArray
    G: FloatArray
    normal_parts: FloatArray
    RG: FloatArray


#: How many fingers' columns ``_finger_part`` keeps.
FINGER_PART_CACHE_SIZE = 256

_FINGER_PARTS: Kept[bytes, _FingerPart] = Kept(FINGER_PART_CACHE_SIZE)


def _finger_part(f: FingerContact, com: FloatArray, R_half: FloatArray) -> _FingerPart:
    """Return finger contact ``f``'s columns of the model (read-only, shared).

    Kept for the last ``FINGER_PART_CACHE_SIZE`` fingers by what they are computed from (contact point, normal and
    cone edges, centre of mass, R^(1/2)): a drag moves one finger and plans the others where they were.  The
    numbers are those of the model built finger by finger (``finger_terms``, ``weighted``).
    """
    key = b"".join(np.asarray(a, dtype=np.float64).tobytes() for a in (f.point, f.normal, f.edges, com, R_half))
    known = _FINGER_PARTS.get(key)
    if known is not None:
        return known
    r_cross = skew(f.point - com)
    G, normal_parts = finger_terms(r_cross, f)
    part = _FingerPart(r_cross, G, normal_parts, weighted(R_half, G))
    for a in part:
        a.setflags(write=False)
    return _FINGER_PARTS.put(key, part)


def _assemble(
    scenario: Scenario,
    env: tuple[EnvContact, ...],
    fingers: tuple[FingerContact, ...],
    env_blocks: tuple[FloatArray, FloatArray, FloatArray],
    Q_known: FloatArray,
    R_half: FloatArray,
    base: GraspModel | None = None,
) -> GraspModel:
    """Return the model from its contacts: the fingers' blocks built, the environment's (W_env, C_env, G_env) given.

    ``base``: a model of the same environment, R_half and cone edges whose finger contacts that are in
    ``fingers`` (the same objects) are reused with their blocks; only the others are built.
    """
    W_env, C_env, G_env = env_blocks
    com = scenario.body.com
    n, s, m_k = len(fingers), scenario.model.cone_edges, G_env.shape[1]
    if base is None:
        todo = list(range(n))
    else:
        todo = [i for i, (f, old) in enumerate(zip(fingers, base.fingers)) if f is not old]
    parts = [_finger_part(fingers[i], com, R_half) for i in todo]
    if base is None:
        W_rob = np.zeros((6, 3 * n))
        W_rob[:3].reshape(3, n, 3)[...] = _EYE3[:, None, :]  # I3 ... I3
        C_rob = block_diag([f.edges for f in fingers]) if fingers else np.zeros((0, 0))
        N_rob = block_diag([f.normal[:, None] for f in fingers]) if fingers else np.zeros((0, 0))
        G_rob = np.concatenate([p.G for p in parts], axis=1) if parts else np.empty((6, 0))
        normal_parts = np.array([p.normal_parts for p in parts]).reshape(n, s)
        RG = np.concatenate([weighted(R_half, G_env), *(p.RG for p in parts)], axis=1)
        for i, part in zip(todo, parts):
            W_rob[3:, 3 * i : 3 * i + 3] = part.r_cross
    else:
        W_rob, C_rob, N_rob = base.W_rob.copy(), base.C_rob.copy(), base.N_rob.copy()
        G_rob, normal_parts, RG = base.G_rob.copy(), base.rob_edges_normal.copy(), base.R_half_G.copy()
        for i, part in zip(todo, parts):
            f, cols = fingers[i], slice(i * s, (i + 1) * s)
            G_rob[:, cols], normal_parts[i] = part.G, part.normal_parts
            W_rob[3:, 3 * i : 3 * i + 3] = part.r_cross
            C_rob[3 * i : 3 * i + 3] = 0.0
            C_rob[3 * i : 3 * i + 3, cols] = f.edges
            N_rob[3 * i : 3 * i + 3, i] = f.normal
            RG[:, m_k + i * s : m_k + (i + 1) * s] = part.RG
    model = GraspModel(
        env=env,
        fingers=fingers,
        W_env=W_env,
        C_env=C_env,
        W_rob=W_rob,
        C_rob=C_rob,
        N_rob=N_rob,
        G_env=G_env,
        G_rob=G_rob,
        rob_edges_normal=normal_parts,
        Q_known=Q_known,
        R_half=R_half,
        f_max=np.array([f.f_max for f in fingers]),
        l=sphere_vertices(scenario.model.sphere),
        s=s,
        length=scenario.body.extent,
    )
    RG.flags.writeable = False
    model.__dict__["R_half_G"] = RG  # functools.cached_property's own slot: computed here with the blocks
    return model
