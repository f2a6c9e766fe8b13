"""What every cutting plane of one model shares: the all-position block, and the check it allows.

``prepared`` builds once per model the wrench-row scale, one vertex block's columns, the all-position
block ``P`` and its z = 0 right-hand side (``cutting_plane``); ``model_without_equilibrium`` asks whether
that block at z = 0 is refuted by a cut, in which case no mode mask of the model has a feasible z >= 0.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from solver.backends.nnls import nnls
from solver.exact.blocks import block_generators, block_rhs
from solver.formulation.stability import stability_block, wrench_row_scale
from solver.mechanics.model import GraspModel
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

#: ``LPResult.detail`` of every mask of a model that no contact forces hold in equilibrium even at z = 0.
NO_EQUILIBRIUM = "cutting planes: no equilibrium even at z = 0 (a cut of the all-position block)"


def no_equilibrium(P: FloatArray, c: FloatArray, tol: Tolerances) -> bool:
    """Tell whether ``P k = c, k >= 0`` is refuted by a cut with margin.

    ``P k = c`` is the all-position block at z = 0 (``Columns.P``, ``c_position``); the cut rho is the NNLS
    residual, scaled to max |rho_i| = 1, valid (P^T rho <= ``tol.cut`` max|P|) and broken by more than
    ``tol.infeasible_margin`` max(1, |c|).

    At z = 0 every vertex block is the same system, and a force finger's row (its command free in
    [0, f_max]) allows what a position finger's does (a slack): so no mask then has a feasible z >= 0.
    """
    if P.shape[1] == 0 or not (np.isfinite(P).all() and np.isfinite(c).all()):
        return False  # (the method hands such a model on: no regular basis)
    try:
        k, r = nnls(P, c, maxiter=50 * P.shape[1])
    except RuntimeError:
        return False
    big = max(float(np.abs(c).max(initial=0.0)), 1.0)
    if r <= tol.certificate * big:
        return False
    y = c - P @ k
    rho = y / float(np.abs(y).max())
    valid = float((P.T @ rho).max(initial=0.0)) <= tol.cut * max(float(np.abs(P).max(initial=0.0)), 1.0)
    return valid and float(rho @ c) > tol.infeasible_margin * big


class Prepared(NamedTuple):
    """What every mask's cutting planes of one model share.

    The wrench-row scale ``d`` (6,), the block's columns ``block``, the all-position block's columns ``P``
    (``Columns.P``) and its z = 0 right-hand side ``c_position`` (6 + n,).
    """

    d: FloatArray
    block: FloatArray
    P: FloatArray
    c_position: FloatArray


#: The first vertex block (every block's right-hand side is one at z = 0).
_FIRST = np.zeros(1, dtype=np.int64)
_FIRST.setflags(write=False)


def prepared(model: GraspModel) -> Prepared:
    """Return ``Prepared`` of ``model``, built once per model (kept while the model lives)."""
    known = _PREPARED.get(model)
    if known is None:
        d = wrench_row_scale(model)
        block = stability_block(model, d)
        position = np.zeros(model.n, dtype=bool)
        P = block_generators(model, position, d, block)
        c = block_rhs(model, position, 0.0, np.zeros(model.n), d, _FIRST)[0]
        for a in (d, block, P, c):
            a.setflags(write=False)  # shared by every cutting plane of the model
        known = _PREPARED[model] = Prepared(d, block, P, c)
    return known


def model_without_equilibrium(model: GraspModel, tol: Tolerances = DEFAULT) -> bool:
    """Tell whether ``no_equilibrium`` refutes every mode mask of ``model`` at once.

    Problem (5) is then infeasible for every combination, so no plan of the model has a stable mode.

    The check ``CuttingPlane.solve_many`` makes first, without the rest of its set-up (a stability map's
    finger where nothing holds the object: most points of a map).  Its verdict is kept with the model.
    """
    known = _EQUILIBRIUM.get(model)
    if known is not None and known[0] == tol:
        return known[1]
    prep = prepared(model)
    verdict = no_equilibrium(prep.P, prep.c_position, tol)
    _EQUILIBRIUM[model] = (tol, verdict)
    return verdict


#: ``prepared`` per model, and ``model_without_equilibrium``'s verdicts (with their tolerances): the model's
#: cutting planes reuse them.
_PREPARED: weakref.WeakKeyDictionary[GraspModel, Prepared] = weakref.WeakKeyDictionary()
_EQUILIBRIUM: weakref.WeakKeyDictionary[GraspModel, tuple[Tolerances, bool]] = weakref.WeakKeyDictionary()


__all__ = ["NO_EQUILIBRIUM", "Prepared", "model_without_equilibrium", "no_equilibrium", "prepared"]
