"""Contacts, their states under the desired motion, and friction cones (eq. 1, 2).

Cone convention (spec, "Polyhedral cones"): with inward unit normal n, the
reference axis is x = (1, 0, 0) of the object frame, or y when |n . x| >= 0.9;
t1 = normalise(ref - (ref . n) n), t2 = n x t1; edge j is
normalise(n + mu (cos a_j t1 + sin a_j t2)), a_j = phase + 2 pi j / s.
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from solver.errors import ScenarioError
from solver.kept import Kept
from solver.mechanics.geometry import cross3, robust_norm
from solver.tolerances import DEFAULT, Tolerances

if TYPE_CHECKING:
    from solver.io.scenario import Finger, Scenario

FloatArray = NDArray[np.float64]


class ContactState(enum.StrEnum):
    """State of an environment contact under the desired twist."""

    STATIC = "static"
    SLIDING = "sliding"
    DROPPED = "dropped"


def tangent_basis(n: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(t1, t2) of the spec's cone convention for inward unit normal ``n`` (3,)."""
    axis = 0 if abs(float(n[0])) < 0.9 else 1
    t1 = -float(n[axis]) * n  # ref - (ref . n) n, ref the unit vector of ``axis`` (ref . n = n[axis] exactly)
    t1[axis] += 1.0
    t1 /= math.sqrt(float(t1.dot(t1)))  # what np.linalg.norm computes
    t2 = cross3(n, t1)
    return t1, t2


def _toward(n: FloatArray, mu: float, d: FloatArray) -> FloatArray:
    """normalise(n + mu d) for unit n and unit columns d ⟂ n, without overflow for huge mu.

    For mu > 1 it is computed as normalise(n / mu + d), the same direction.
    """
    v = n[:, None] + mu * d if mu <= 1.0 else n[:, None] / mu + d
    return v / np.sqrt(np.add.reduce(v * v, axis=0, keepdims=True))  # np.linalg.norm(v, axis=0), without its overhead


def cone_edges(n: FloatArray, mu: float, s: int, phase_deg: float = 0.0) -> FloatArray:
    """C_i : (3, s) float, unit edge vectors of the polyhedral friction cone (eq. 1).

    The phase is taken modulo 360 degrees first, so that a huge phase does not
    swamp the 2 pi j / s steps between the edges.
    """
    t1, t2 = tangent_basis(n)
    cos, sin = _cos_sin(int(s), float(phase_deg))
    return _toward(n, mu, cos[None, :] * t1[:, None] + sin[None, :] * t2[:, None])


@functools.lru_cache(maxsize=64)
def _cos_sin(s: int, phase_deg: float) -> tuple[FloatArray, FloatArray]:
    """Return cos a_j, sin a_j (s,) of the cone edges' angles a_j = phase + 2 pi j / s (read-only, shared)."""
    a = math.radians(math.fmod(phase_deg, 360.0)) + 2.0 * math.pi * np.arange(s) / s
    cos, sin = np.cos(a), np.sin(a)
    cos.setflags(write=False)
    sin.setflags(write=False)
    return cos, sin


def sliding_edge(n: FloatArray, mu: float, t: FloatArray) -> FloatArray:
    """Return the cone edge c' (3, 1) float opposite the unit sliding direction ``t`` (eq. 1)."""
    return _toward(n, mu, -t[:, None])


@dataclass(frozen=True, eq=False)
class EnvContact:
    """An environment contact with its state and force generators.

    point : (3,) float [m, object frame]; normal : (3,) inward unit;
    velocity : (3,) float [m/s]; edges : (3, s) static, (3, 1) sliding, (3, 0) dropped.
    """

    point: FloatArray
    normal: FloatArray
    mu: float
    state: ContactState
    velocity: FloatArray
    edges: FloatArray


@dataclass(frozen=True, eq=False)
class FingerContact:
    """A fingertip contact: point, inward normal, mu, f_max [N], edges C_rob_i : (3, s)."""

    point: FloatArray
    normal: FloatArray
    mu: float
    f_max: float
    edges: FloatArray


def velocity_at(scenario: Scenario, p: FloatArray) -> FloatArray:
    """Velocity (3,) [m/s] of object point ``p`` under the scenario's twist."""
    return scenario.linear + cross3(scenario.angular, p - scenario.about)


def env_contacts(scenario: Scenario, tol: Tolerances = DEFAULT) -> tuple[EnvContact, ...]:
    """Classify every environment contact as static, sliding or dropped.

    Raises ``ScenarioError`` (key ``motion``) when the motion pushes into the
    environment.  The last ``ENV_CACHE_SIZE`` answers are kept (read-only, shared) by what they are computed
    from: reading a scenario classifies its contacts (``io.scenario``), and its plan asks again; a drag
    or a map moves only fingers.
    """
    sc = scenario
    arrays = (sc.linear, sc.angular, sc.about, *(a for c in sc.env for a in (c.point, c.normal)))
    key = (
        b"".join(np.asarray(a, dtype=np.float64).tobytes() for a in arrays),
        (sc.body.extent, tol.velocity, sc.model.cone_edges, sc.model.cone_phase_deg),
        tuple(c.mu for c in sc.env),
    )
    known = _ENV.get(key)
    if known is not None:
        return known
    # the kept contacts hold copies of their points and normals: the caller's arrays may change later
    found = tuple(
        EnvContact(_frozen(c.point), _frozen(c.normal), c.mu, c.state, _frozen(c.velocity), _frozen(c.edges))
        for c in _classified(scenario, tol)
    )
    return _ENV.put(key, found)


def _frozen(a: FloatArray) -> FloatArray:
    """Return a read-only copy of ``a``."""
    out = np.array(a)
    out.setflags(write=False)
    return out


#: How many environments' contacts ``env_contacts`` keeps.
ENV_CACHE_SIZE = 32

_ENV: Kept[tuple[object, ...], tuple[EnvContact, ...]] = Kept(ENV_CACHE_SIZE)


def _classified(scenario: Scenario, tol: Tolerances) -> tuple[EnvContact, ...]:
    """``env_contacts`` computed."""
    s, phase = scenario.model.cone_edges, scenario.model.cone_phase_deg
    scale = robust_norm(scenario.linear) + robust_norm(scenario.angular) * scenario.body.extent
    eps = tol.velocity * scale
    out = []
    for i, c in enumerate(scenario.env):
        v = velocity_at(scenario, c.point)
        vn = float(v @ c.normal)
        vt = v - vn * c.normal
        if vn < -eps:
            raise ScenarioError(
                "motion",
                f"pushes into the environment at contact {i} {np.round(c.point, 6).tolist()} "
                f"(normal velocity {vn:.3g} m/s)",
            )
        speed_t = robust_norm(vt)
        if vn > eps:
            state, edges = ContactState.DROPPED, np.zeros((3, 0))
        elif speed_t > eps:
            state = ContactState.SLIDING
            t = vt / float(np.maximum.reduce(np.abs(vt)))
            edges = sliding_edge(c.normal, c.mu, t / math.sqrt(float(t @ t)))  # np.linalg.norm(t), without its wrapper
        else:
            state, edges = ContactState.STATIC, cone_edges(c.normal, c.mu, s, phase)
        out.append(EnvContact(c.point, c.normal, c.mu, state, v, edges))
    return tuple(out)


def finger_contacts(scenario: Scenario) -> tuple[FingerContact, ...]:
    """Return the fingertip contacts with their friction cones (eq. 2)."""
    s, phase = scenario.model.cone_edges, scenario.model.cone_phase_deg
    return tuple(finger_contact(f, s, phase) for f in scenario.fingers)


def finger_contact(f: Finger, s: int, phase_deg: float) -> FingerContact:
    """One fingertip's contact: its friction cone of ``s`` edges (eq. 2).

    The last ``FINGER_CACHE_SIZE`` contacts are kept (read-only, shared) by what they are computed from: a
    drag moves one finger and plans the others where they were.
    """
    key = (f.point.tobytes() + f.normal.tobytes(), f.mu, type(f.mu), f.f_max, type(f.f_max), s, phase_deg)
    known = _FINGERS.get(key)
    if known is not None:
        return known
    # the kept contact holds copies of the point and normal: the caller's arrays may change later
    edges = cone_edges(f.normal, f.mu, s, phase_deg)
    edges.setflags(write=False)
    contact = FingerContact(_frozen(f.point), _frozen(f.normal), f.mu, f.f_max, edges)
    return _FINGERS.put(key, contact)


#: How many finger contacts ``finger_contact`` keeps.
FINGER_CACHE_SIZE = 256

_FINGERS: Kept[tuple[object, ...], FingerContact] = Kept(FINGER_CACHE_SIZE)
