"""The one tolerance object of the solver.

Every numerical threshold used in ``solver/`` lives here (iteration budgets
such as ``cutting_plane.ROUNDS`` are not thresholds and stay with their method), so that a test or a
batch study can tighten or loosen them in one place.  ``strict`` switches on
post-condition checks (wrench balance, cone membership) after every LP; the
test-suite runs with it on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any


@dataclass(frozen=True)
class Tolerances:
    """Numerical thresholds.

    Attributes
    ----------
    on_surface : float
        A fingertip may lie this far off the surface, relative to the object's
        largest extent (spec: 1e-3).
    on_face : float
        Relative distance under which a point counts as lying on a face (used
        to tell a face point from an edge or vertex point).
    floor_height : float
        Hull vertices within this height of the lowest one, relative to the
        largest extent, are floor contacts.
    against_face : float
        An environment contact presses a face flat (the face lies against the
        environment, ``mechanics.reach``) when its normal is opposite the
        face's outward normal to this (1 - cos of the angle between them) and
        the face's corners lie within ``on_surface`` of the contact's plane.
    velocity : float
        A contact velocity component below this, relative to the motion's
        scale (|linear| + |angular| * extent), counts as zero.
    unit_normal : float
        A given normal may differ from unit length by this much.
    tie : float
        Stabilities within this relative distance of the maximum tie (spec:
        1e-6).
    residual : float
        Largest allowed wrench-balance residual of an LP solution, in newtons
        (or newton-metres), relative to max(1, |Q_known|).
    cone : float
        Largest allowed negative cone coefficient or f_max excess of a
        solution, relative to max(1, f_max).
    degenerate : float
        Relative size under which a vector or volume counts as zero.
    stable_z : float
        A combination is stable when its z exceeds this.  z is measured in the
        norm of eq. (6): newtons for the force part (so it scales with forces).
    certificate : float
        A vertex block of problem (5) counts as feasible when its least-squares
        residual is below this, relative to max(1, |b_j|) (vertex_generation).
    support : float
        Coefficients above this count as part of a solution's support.
    farkas : float
        Problem (8) is infeasible without an LP when a Farkas vector y shows
        a gap y^T e - max(A^T y, 0) above farkas * |y|_1 (a margin far above
        HiGHS's feasibility tolerance); see ``exact.internal_force_certificates.decide_by_certificate``.
    cut : float
        A Farkas vector rho counts as a cut of the vertex blocks when
        B^T rho <= cut * max|B|, and flags a block b when rho^T b > cut *
        max(1, |b|).  Cuts only choose which vertices the constraint
        generation takes in; no answer rests on them.
    master : float
        HiGHS's primal and dual feasibility tolerance for the cutting planes'
        master LP (several free commands; HiGHS's smallest).  Its default
        1e-7 lets a new cut stay broken by up to that, which can be much of a
        small z; the master's vertex is then solved for exactly
        (``master.master_vertex``).
    rounding : float
        What float64 rounding leaves of a small system solved for exactly:
        the master's vertex keeps every row and bound to this, relative to
        max(1, |r|, |u|), and its duals are >= -rounding max(1, |lambda|)
        (``master``).
    regular : float
        A basis matrix counts as numerically regular when its computed inverse
        times it differs from the identity by at most this, entrywise (the
        cutting planes' block bases, ``block_simplex``; NaN: singular).
    rank : float
        A start basis is completed by pivoted QR; a diagonal entry of R below
        rank * max(1, max|B|) means B has no full row rank there
        (``block_simplex.initial_basis``).
    symmetry : float
        Entries of problem (5)'s block rows that agree to this, relative to
        the largest one, count as equal when a reflection of the grasp is
        tested as a symmetry (``symmetry``); the mirrored answer is checked
        again as a certificate, so a false symmetry cannot give a wrong one.
    peak : float
        Lines of the one-command master within peak * (its data's scale) of
        the minimum count as attaining it (``master.master_peak``): the
        rounding of c + s f, far below any cut's own error.
    check_margin : float
        The post-conditions (``checks``) allow ``check_margin`` times
        ``residual`` and ``cone``: those are the LP solvers' own feasibility
        tolerances in their scaled rows, and unscaling the rows (and summing a
        block's columns) can multiply the error by a few.
    normalisation : float
        A problem (8) point must keep b^T k = 1 to this (``checks``).
    matrix_noise : float
        LP coefficients below this, relative to the largest one, are dropped.
    infeasible_margin : float
        Cutting planes call problem (5) infeasible themselves only when their cuts exclude
        every z >= 0 even with each right-hand side loosened by this, relative (else the
        combination goes to constraint generation).
    binding : float
        A vertex block binds at commands f when it is infeasible at z (1 + binding),
        z the stability there (the limiting disturbance of ``exact.fixed_commands``).
    qp_eps : float
        OSQP's absolute and relative tolerance for the nominal forces.
    qp_regularisation : float
        eps of the nominal-force objective's eps ||k||^2 (makes it strictly convex).
    lp_time_limit : float
        Wall-clock limit of one LP, in seconds.
    strict : bool
        Check post-conditions after every solve and raise
        ``PostConditionError`` when one fails.
    """

    on_surface: float = 1e-3
    on_face: float = 1e-6
    floor_height: float = 1e-6
    against_face: float = 1e-6
    velocity: float = 1e-9
    unit_normal: float = 1e-3
    tie: float = 1e-6
    residual: float = 1e-7
    cone: float = 1e-7
    degenerate: float = 1e-9
    stable_z: float = 1e-9
    certificate: float = 1e-10
    support: float = 1e-12
    farkas: float = 1e-6
    cut: float = 1e-9
    master: float = 1e-10
    rounding: float = 1e-12
    regular: float = 1e-9
    rank: float = 1e-9
    symmetry: float = 1e-12
    peak: float = 1e-13
    check_margin: float = 10.0
    normalisation: float = 1e-6
    matrix_noise: float = 1e-12
    binding: float = 1e-7
    infeasible_margin: float = 1e-6
    qp_eps: float = 1e-9
    qp_regularisation: float = 1e-9
    lp_time_limit: float = 10.0
    strict: bool = False

    def with_(self, **changes: Any) -> Tolerances:
        """Return a copy with some fields changed (``TypeError`` for a name that is no field)."""
        return replace(self, **changes)


DEFAULT = Tolerances()
"""The tolerances every function uses unless given others (post-condition checks off)."""
