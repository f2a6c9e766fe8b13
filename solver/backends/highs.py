"""The one module that talks to HiGHS (through ``highspy``).

``solve(lp)`` passes a ``LinearProgram`` to HiGHS and maps every model status
to ``LPStatus``.  HiGHS's "unbounded or infeasible" is never returned as an
answer: the LP is solved again without presolve, which tells the two apart.
"""

from __future__ import annotations

import enum
import functools
import os
import sys
import threading
import time
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from solver.errors import SolverError
from solver.formulation.lp import DenseLP, LinearProgram, LPAppend, LPResult, LPStatus
from solver.tolerances import DEFAULT, Tolerances

if TYPE_CHECKING:
    import highspy

    Basis = highspy.HighsBasis
    """An optimal basis HiGHS gives back, to start a later solve of an LP of the same shape from."""


class BasisStatus(enum.IntEnum):
    """Where a column or row of a basis is: on its lower or upper bound, basic, or nonbasic at zero."""

    LOWER = 0
    BASIC = 1
    UPPER = 2
    ZERO = 3
    NONBASIC = 4


@functools.cache
def _highspy() -> ModuleType:
    """Import ``highspy`` at the first LP (a plan that never reaches HiGHS never loads it) and check it.

    Its basis statuses are passed through as ``BasisStatus`` codes and bounds as they are, so
    ``BasisStatus`` must be its codes and +-inf its infinity.
    """
    import highspy

    bs = highspy.HighsBasisStatus
    if [int(bs.kLower), int(bs.kBasic), int(bs.kUpper), int(bs.kZero), int(bs.kNonbasic)] != list(BasisStatus):
        raise ImportError("highspy's basis statuses are not BasisStatus's codes")
    if highspy.kHighsInf != float("inf"):
        raise ImportError(f"highspy's infinity is {highspy.kHighsInf}, not IEEE inf")
    return highspy


@functools.cache
def _statuses() -> dict[object, LPStatus]:
    """HiGHS's model statuses that are answers, as ``LPStatus``."""
    ms = _highspy().HighsModelStatus
    return {
        ms.kOptimal: LPStatus.OPTIMAL,
        ms.kInfeasible: LPStatus.INFEASIBLE,
        ms.kUnbounded: LPStatus.UNBOUNDED,
        ms.kTimeLimit: LPStatus.TIME_LIMIT,
        ms.kIterationLimit: LPStatus.ITERATION_LIMIT,
        ms.kInterrupt: LPStatus.TIME_LIMIT,
    }


def _f64(a: np.ndarray) -> np.ndarray:
    """Return ``a`` as contiguous float64 (no copy when it already is)."""
    return np.ascontiguousarray(a, dtype=np.float64)


_banner_lock = threading.Lock()
_banner_done = False


def _quiet_highs() -> highspy.Highs:
    """``highspy.Highs()`` without the licence banner HiGHS prints to stdout.

    HiGHS writes the banner once per process, at the first construction and
    before any option can be set; the CLI writes plans to stdout, so that first
    construction runs with file descriptor 1 pointed at /dev/null.
    """
    global _banner_done
    with _banner_lock:
        if _banner_done:
            return _highspy().Highs()
        sys.stdout.flush()
        saved = os.dup(1)
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 1)
            h = _highspy().Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            os.close(devnull)
        _banner_done = True
        return h


_pool_lock = threading.Lock()
_pool: list[highspy.Highs] = []
#: Idle HiGHS instances kept for reuse (constructing one is slow next to a small LP; a search needs two).
POOL_SIZE = 16


def _release(h: highspy.Highs) -> None:
    """Give an instance back to the pool (its model cleared; options are set again when reused)."""
    try:
        h.clearModel()
    except Exception:
        return
    with _pool_lock:
        if len(_pool) < POOL_SIZE:
            _pool.append(h)


def new_highs(tol: Tolerances = DEFAULT) -> highspy.Highs:
    """Return a silent HiGHS instance with our options (a pooled one when available)."""
    with _pool_lock:
        h = _pool.pop() if _pool else None
    if h is None:
        h = _quiet_highs()
    else:
        h.resetOptions()  # a pooled instance: whatever its last session set goes
    h.setOptionValue("output_flag", False)
    h.setOptionValue("log_to_console", False)
    # time_limit is set before every run (``_run``): HiGHS compares it with the instance's cumulative run time
    # One thread: the same pivots, so the same answer, whatever else the machine is doing.
    h.setOptionValue("parallel", "off")
    h.setOptionValue("threads", 1)
    return h


class HighsSession:
    """One LP kept loaded in HiGHS so that later solves only change bounds.

    After a bound change HiGHS starts from the previous optimal basis (a hot
    start), which is how the search moves between combinations cheaply.
    The HiGHS instance goes back to a pool when the session is dropped.
    """

    def __init__(self, lp: LinearProgram, tol: Tolerances = DEFAULT, presolve: bool = False) -> None:
        self.lp = lp
        self.highs = new_highs(tol)
        self.time_limit = float(tol.lp_time_limit)
        self._released = False
        self.highs.setOptionValue("presolve", "on" if presolve else "off")
        _pass_model(self.highs, lp.cleaned() if lp.A.nnz else lp)
        self._col = (np.array(lp.col_lower, dtype=float), np.array(lp.col_upper, dtype=float))
        self._row = (np.array(lp.row_lower, dtype=float), np.array(lp.row_upper, dtype=float))
        self.shape = lp.shape
        self.solves = 0

    def set_option(self, name: str, value: bool | int | float | str) -> None:
        """Set a HiGHS option of this session's instance (reset when the instance is reused)."""
        self.highs.setOptionValue(name, value)

    def close(self) -> None:
        """Give the HiGHS instance back (the session cannot solve afterwards)."""
        if not self._released:
            self._released = True
            _release(self.highs)

    def __del__(self) -> None:
        """Give the HiGHS instance back to the pool when the session is dropped."""
        try:
            if not getattr(self, "_released", True):
                self.close()
        except Exception:
            pass

    def append(self, blocks: LPAppend) -> None:
        """Add rows, then columns (``LPAppend`` data); the basis is kept, so the next solve hot-starts."""
        if blocks.first_row != self.shape[0]:
            raise SolverError(f"blocks start at row {blocks.first_row}, the LP has {self.shape[0]} rows")
        h = self.highs
        status = h.addRows(
            blocks.n_rows,
            _f64(blocks.row_lower),
            _f64(blocks.row_upper),
            len(blocks.row_index),
            blocks.row_starts,
            blocks.row_index,
            blocks.row_value,
        )
        if status != _highspy().HighsStatus.kError:
            status = h.addCols(
                blocks.n_cols,
                np.zeros(blocks.n_cols),
                _f64(blocks.col_lower),
                _f64(blocks.col_upper),
                len(blocks.col_index),
                blocks.col_starts,
                blocks.col_index,
                blocks.col_value,
            )
        if status == _highspy().HighsStatus.kError:
            raise SolverError("HiGHS rejected the appended rows or columns")
        self._row = (np.concatenate([self._row[0], blocks.row_lower]), np.concatenate([self._row[1], blocks.row_upper]))
        self._col = (np.concatenate([self._col[0], blocks.col_lower]), np.concatenate([self._col[1], blocks.col_upper]))
        self.shape = (self.shape[0] + blocks.n_rows, self.shape[1] + blocks.n_cols)

    def change_bounds(
        self,
        cols: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
        rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Set the bounds of some columns and rows: ``(indices, lower, upper)`` each."""
        if cols is not None and len(cols[0]):
            idx = np.asarray(cols[0], dtype=np.int32)
            self.highs.changeColsBounds(len(idx), idx, _f64(cols[1]), _f64(cols[2]))
            self._col[0][idx], self._col[1][idx] = cols[1], cols[2]
        if rows is not None and len(rows[0]):
            idx = np.asarray(rows[0], dtype=np.int32)
            # highspy's stub (_core/__init__.pyi) lacks changeRowsBounds, which the extension has
            self.highs.changeRowsBounds(  # type: ignore[attr-defined]
                len(idx), idx, _f64(rows[1]), _f64(rows[2])
            )
            self._row[0][idx], self._row[1][idx] = rows[1], rows[2]

    def set_bounds(
        self,
        col_lower: np.ndarray,
        col_upper: np.ndarray,
        row_lower: np.ndarray | None = None,
        row_upper: np.ndarray | None = None,
    ) -> None:
        """Change the bounds that differ from the loaded ones (same shapes as the LP's)."""
        ci = np.flatnonzero((col_lower != self._col[0]) | (col_upper != self._col[1]))
        cols = (ci, col_lower[ci], col_upper[ci])
        rows = None
        if row_lower is not None and row_upper is not None:
            ri = np.flatnonzero((row_lower != self._row[0]) | (row_upper != self._row[1]))
            rows = (ri, row_lower[ri], row_upper[ri])
        self.change_bounds(cols, rows)

    def basis(self) -> Basis:
        """Return the current basis (after a solve: the optimal one)."""
        return self.highs.getBasis()

    def basis_status(self) -> tuple[np.ndarray, np.ndarray]:
        """(columns, rows) of the current basis as ``BasisStatus`` codes (int arrays)."""
        b = self.highs.getBasis()
        return (
            np.fromiter(map(int, b.col_status), dtype=np.int64, count=len(b.col_status)),
            np.fromiter(map(int, b.row_status), dtype=np.int64, count=len(b.row_status)),
        )

    def start_from(self, basis: Basis) -> None:
        """Start the next solve from ``basis`` (of an LP with the same shape)."""
        self.highs.setBasis(basis)

    def solve(self) -> LPResult:
        """Solve with the current bounds."""
        if self._released:
            raise SolverError("this HiGHS session is closed")
        self.solves += 1
        if self.shape[1] == 0:
            return _empty(self.lp, self._row)
        return _run(self.highs, self.shape, time.perf_counter(), self.time_limit)


def _pass_model(h: highspy.Highs, lp: LinearProgram) -> None:
    """Load ``lp`` into ``h`` through the array interface (no per-element conversion)."""
    import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

    A = lp.A if isinstance(lp.A, sp.csc_matrix) else sp.csc_matrix(lp.A)
    if not A.has_sorted_indices:
        A = A.sorted_indices()
    hs = _highspy()
    sense = hs.ObjSense.kMaximize if lp.maximize else hs.ObjSense.kMinimize
    status = h.passModel(
        int(A.shape[1]),
        int(A.shape[0]),
        int(A.nnz),
        int(hs.MatrixFormat.kColwise),
        int(sense),
        0.0,
        np.ascontiguousarray(lp.c, dtype=np.float64),
        _f64(lp.col_lower),
        _f64(lp.col_upper),
        _f64(lp.row_lower),
        _f64(lp.row_upper),
        A.indptr.astype(np.int32, copy=False),
        A.indices.astype(np.int32, copy=False),
        A.data.astype(np.float64, copy=False),
        np.zeros(A.shape[1], dtype=np.int32),
    )
    if status == hs.HighsStatus.kError:
        raise SolverError("HiGHS rejected the LP data")


def _empty(lp: LinearProgram, rows: tuple[np.ndarray, np.ndarray] | None = None) -> LPResult:
    """Solve an LP without columns (HiGHS would say "empty"): every row's activity is 0."""
    lo, hi = rows if rows is not None else (lp.row_lower, lp.row_upper)
    feasible = bool(np.all(lo <= 0.0) and np.all(hi >= 0.0))
    status = LPStatus.OPTIMAL if feasible else LPStatus.INFEASIBLE
    return LPResult(status, np.zeros(0), 0.0 if feasible else float("nan"), 0, 0.0, "no columns")


def solve(lp: LinearProgram, tol: Tolerances = DEFAULT, highs: highspy.Highs | None = None) -> LPResult:
    """Solve ``lp`` with HiGHS; never raises for infeasible or unbounded LPs."""
    if lp.shape[1] == 0:
        return _empty(lp)
    h = highs if highs is not None else new_highs(tol)
    t0 = time.perf_counter()
    _pass_model(h, lp.cleaned())
    out = _run(h, lp.shape, t0, float(tol.lp_time_limit))
    if highs is None:
        _release(h)
    return out


def _timed_run(h: highspy.Highs, seconds: float) -> None:
    """``h.run()`` with ``seconds`` for this run alone.

    HiGHS checks ``time_limit`` against the instance's *cumulative* run time
    (``getRunTime``), so a reused instance would otherwise run out of time
    for good once its solves add up to the limit.
    """
    h.setOptionValue("time_limit", h.getRunTime() + seconds)
    h.run()


def _run(h: highspy.Highs, shape: tuple[int, int], t0: float, seconds: float) -> LPResult:
    statuses, undecided = _statuses(), _highspy().HighsModelStatus.kUnboundedOrInfeasible
    _timed_run(h, seconds)
    ms = h.getModelStatus()
    if ms not in statuses and ms != undecided:
        # Numerical trouble ("unknown", a solve error): solve again from
        # scratch, with presolve, then with the interior-point solver (which
        # settles the nearly degenerate infeasible LPs simplex gives up on).
        # Last resorts, found on nearly coincident fingertips: the primal
        # simplex, and interior point without crossover.
        _, presolve = h.getOptionValue("presolve")
        attempts: tuple[dict[str, str | int], ...] = (
            {"presolve": str(presolve), "solver": "simplex"},
            {"presolve": "on", "solver": "simplex"},
            {"presolve": "choose", "solver": "ipm"},
            {"presolve": "off", "solver": "simplex", "simplex_strategy": 4},
            {"presolve": "choose", "solver": "ipm", "run_crossover": "off"},
        )
        defaults: dict[str, str | int | float] = {
            "presolve": str(presolve),
            "solver": "choose",
            "simplex_strategy": 1,
            "run_crossover": "on",
            "dual_simplex_cost_perturbation_multiplier": 1.0,
            "primal_simplex_bound_perturbation_multiplier": 1.0,
        }
        for options in attempts:
            for name, value in {**defaults, **options}.items():
                h.setOptionValue(name, value)
            h.clearSolver()
            _timed_run(h, seconds)
            ms = h.getModelStatus()
            if ms in statuses:
                break
        for name, value in defaults.items():
            h.setOptionValue(name, value)
    if ms == undecided:
        _, presolve = h.getOptionValue("presolve")
        h.setOptionValue("presolve", "off")
        h.clearSolver()
        _timed_run(h, seconds)
        h.setOptionValue("presolve", presolve)
        ms = h.getModelStatus()
    status = statuses.get(ms, LPStatus.ERROR)
    if ms == undecided:  # still undecided: say so, do not guess
        status = LPStatus.ERROR
    info = h.getInfo()
    seconds = time.perf_counter() - t0
    y = np.zeros(0)
    if status is LPStatus.OPTIMAL:
        sol = h.getSolution()
        x = np.asarray(sol.col_value, dtype=float)
        if sol.dual_valid:
            y = np.asarray(sol.row_dual, dtype=float)
        obj = float(info.objective_function_value)
    else:
        x = np.zeros(shape[1])
        obj = float("nan")
    return LPResult(
        status=status,
        x=x,
        objective=obj,
        iterations=int(info.simplex_iteration_count),
        seconds=seconds,
        detail=h.modelStatusToString(ms),
        row_dual=y,
    )


def solve_dense(lp: DenseLP, tol: Tolerances = DEFAULT) -> LPResult:
    """Solve a ``DenseLP`` directly with HiGHS through ``scipy.optimize.linprog`` (the reference method).

    A second way into HiGHS on purpose: the reference shares none of the loaded sessions, hot starts or
    retries of ``HighsSession``.  linprog's status 4 covers HiGHS's "unbounded or infeasible" and
    numerical trouble: ERROR, never a guess.  ``x`` (cols,) is meaningful only when OPTIMAL.
    """
    from scipy.optimize import linprog

    if lp.shape[1] == 0:  # no columns: every row's activity is 0
        feasible = bool(np.all(lp.b_eq == 0.0) and np.all(lp.b_ub >= 0.0))
        return LPResult(
            LPStatus.OPTIMAL if feasible else LPStatus.INFEASIBLE,
            np.zeros(0),
            0.0 if feasible else float("nan"),
            0,
            0.0,
            "no columns",
        )
    t0 = time.perf_counter()
    res = linprog(
        lp.c,
        A_ub=lp.A_ub if len(lp.b_ub) else None,
        b_ub=lp.b_ub if len(lp.b_ub) else None,
        A_eq=lp.A_eq if len(lp.b_eq) else None,
        b_eq=lp.b_eq if len(lp.b_eq) else None,
        bounds=np.column_stack([lp.lower, lp.upper]),
        method="highs",
        options={"time_limit": float(tol.lp_time_limit)},
    )
    status = {0: LPStatus.OPTIMAL, 2: LPStatus.INFEASIBLE, 3: LPStatus.UNBOUNDED}.get(res.status, LPStatus.ERROR)
    if res.status == 1:
        status = LPStatus.TIME_LIMIT if "time limit" in res.message.lower() else LPStatus.ITERATION_LIMIT
    ok = status is LPStatus.OPTIMAL
    return LPResult(
        status=status,
        x=np.asarray(res.x, dtype=float) if ok else np.zeros(lp.shape[1]),
        objective=float(res.fun) if ok else float("nan"),
        iterations=int(getattr(res, "nit", 0) or 0),
        seconds=time.perf_counter() - t0,
        detail=str(res.message),
    )
