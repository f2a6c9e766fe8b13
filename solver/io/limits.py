"""Limits of scenario reading: the sizes and magnitudes a scenario may have, in one object.

A scenario must stay within limits that keep the numerics finite and a solve
bounded.  Each error names its limit in capitals (``MAX_FINGERS = 20``), as
the fields of ``ScenarioLimits`` below in lower case.  ``LIMITS`` is the one
instance the reader uses (tests replace it with ``dataclasses.replace``).
The module constants (``MAX_FILE_BYTES`` ...) are its values, for reading.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ScenarioLimits:
    """The limits and thresholds of reading a ``graspless-scenario/1`` file (each documented).

    Sizes
    -----
    max_file_bytes : largest scenario or mesh file read [bytes].
    max_fingers : most fingers (problem (8) is decided over the 2^n combinations from few LPs,
        ``exact.lattice``; problem (5) only for the frontier).
    max_contacts : most explicit environment contacts, and most floor contacts.
    max_cone_edges : largest number of friction-cone edges s.
    max_block_columns : most force coefficients per sphere vertex in problem (5) (static contacts
        x s + sliding contacts + fingers x s): bounds the LP size, so no scenario ties a server up.
    max_depth : deepest nesting of objects and lists.
    max_values : most values (numbers, strings, lists, objects): bounds the work of reading.
    max_vertices, max_faces : largest mesh.
    max_cached_shape_chars : largest shape (as JSON text) whose body is cached for reuse.

    Magnitudes
    ----------
    max_coordinate : largest magnitude of any coordinate or length [m].
    min_extent : smallest object, its largest bounding-box edge [m].
    max_gravity : largest g [m/s^2].
    max_force : largest force [N]: the weight M g, each force of ``external_wrench`` (and each of
        its moments divided by the object's size), f_max.
    max_force_ratio : largest ratio of a finger's f_max to the known force (the weight, or the
        external wrench's largest force or moment / size, when not zero): HiGHS failed on
        f_max = 1e12 N against a 1e-8 N weight.
    max_mu : largest friction coefficient.  Cone edges then lean within 0.6 degrees of the tangent
        plane; wider cones made the LPs ill-posed (HiGHS ended in "unknown" or "not set", or called
        z unbounded, for mu = 1e3 .. 1e6 on the paper's examples).
    min_mu : smallest positive friction coefficient: a narrower cone has edges so nearly parallel
        that the LPs lose their resolution (HiGHS "unknown" for mu = 1e-6 on the tumbling
        example).  A frictionless contact is mu = 0.
    max_speed : largest component of ``motion.linear`` [m/s] and ``motion.angular`` [rad/s].

    Thresholds (relative, dimensionless)
    ------------------------------------
    on_face : a fingertip lies on one face unless another face is within this distance of it,
        relative to the object's size.  It is the resolution of the closest-point computation
        (rounding ~1e-15), so a point 1e-6 m from an edge of a millimetre object still lies on
        its face; ``Tolerances.on_face`` can only make it tighter.
    inertia_symmetry_rtol, inertia_symmetry_atol : a given ``object.inertia`` is symmetric when
        J and J^T agree to this relative tolerance, and to this absolute one times max |J|.
    inertia_definiteness : J is positive definite when its smallest eigenvalue is more than this
        times its largest.
    inward_normal : a given fingertip normal points into the object when its component along a
        face's inward normal is more than this.
    distinct_normals : two unit face normals are the same when their dot product is more than
        1 minus this (a box face made of two triangles is one face).
    """

    max_file_bytes: int = 32 * 1024 * 1024
    max_fingers: int = 20
    max_contacts: int = 1000
    max_cone_edges: int = 128
    max_block_columns: int = 2048
    max_depth: int = 64
    max_values: int = 16 * 1024 * 1024
    max_vertices: int = 200_000
    max_faces: int = 400_000
    max_cached_shape_chars: int = 1_000_000
    max_coordinate: float = 1e6
    min_extent: float = 1e-6
    max_gravity: float = 1e6
    max_force: float = 1e12
    max_force_ratio: float = 1e12
    max_mu: float = 100.0
    min_mu: float = 1e-4
    max_speed: float = 1e6
    on_face: float = 1e-9
    inertia_symmetry_rtol: float = 1e-6
    inertia_symmetry_atol: float = 1e-12
    inertia_definiteness: float = 1e-9
    inward_normal: float = 1e-9
    distinct_normals: float = 1e-9


#: The limits in force.
LIMITS = ScenarioLimits()


def limits() -> ScenarioLimits:
    """Return the limits in force (read at each call, so a test may replace ``LIMITS``)."""
    return LIMITS


def limit_text(name: str, value: float, unit: str = "") -> str:
    """Return ``the limit MAX_X = v unit``: how an error names the field ``max_x``."""
    return f"the limit {name.upper()} = {value:g}{(' ' + unit) if unit else ''}"


MAX_FILE_BYTES = LIMITS.max_file_bytes
MAX_FINGERS = LIMITS.max_fingers
MAX_CONTACTS = LIMITS.max_contacts
MAX_CONE_EDGES = LIMITS.max_cone_edges
MAX_BLOCK_COLUMNS = LIMITS.max_block_columns
MAX_DEPTH = LIMITS.max_depth
MAX_VALUES = LIMITS.max_values
MAX_VERTICES = LIMITS.max_vertices
MAX_FACES = LIMITS.max_faces
MAX_COORDINATE = LIMITS.max_coordinate
MIN_EXTENT = LIMITS.min_extent
MAX_GRAVITY = LIMITS.max_gravity
MAX_FORCE = LIMITS.max_force
MAX_FORCE_RATIO = LIMITS.max_force_ratio
MAX_MU = LIMITS.max_mu
MIN_MU = LIMITS.min_mu
MAX_SPEED = LIMITS.max_speed
ON_FACE = LIMITS.on_face
