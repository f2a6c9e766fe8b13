"""LP data and results, independent of any solver.

A ``LinearProgram`` is ``optimise c^T x  s.t.  row_lower <= A x <= row_upper,
col_lower <= x <= col_upper`` with ``A`` a ``scipy.sparse.csc_matrix``.
Builders (``internal_force``, ``stability``) return one; ``highs.solve``
solves it and returns an ``LPResult`` with our own ``LPStatus``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from solver.tolerances import DEFAULT

if TYPE_CHECKING:
    import scipy.sparse as sp

FloatArray = NDArray[np.float64]


class LPStatus(enum.StrEnum):
    """Outcome of one LP, whatever solver ran it."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    TIME_LIMIT = "time-limit"
    ITERATION_LIMIT = "iteration-limit"
    ERROR = "error"


@dataclass(frozen=True, eq=False)
class LinearProgram:
    """LP data.  ``A : (rows, cols)`` csc; bounds may be +-inf.

    ``maximize`` flips the sense of ``c``.
    """

    c: FloatArray
    A: sp.csc_matrix
    row_lower: FloatArray
    row_upper: FloatArray
    col_lower: FloatArray
    col_upper: FloatArray
    maximize: bool = False

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return (int(self.A.shape[0]), int(self.A.shape[1]))

    def cleaned(self, rel: float = DEFAULT.matrix_noise) -> LinearProgram:
        """Return the same LP without coefficients below ``rel`` times the largest one.

        Such entries are floating-point noise of the assembly (1e-17 from a
        cross product, a denormal sliding direction); HiGHS would drop them
        anyway, with a warning.
        """
        import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

        A = sp.csc_matrix(self.A, copy=True)
        if A.nnz:
            A.data[np.abs(A.data) <= rel * np.abs(A.data).max()] = 0.0
            A.eliminate_zeros()
        return LinearProgram(self.c, A, self.row_lower, self.row_upper, self.col_lower, self.col_upper, self.maximize)


@dataclass(frozen=True, eq=False)
class DenseLP:
    """A small LP written as the paper writes it, with dense numpy arrays (``reference``).

    minimise ``c^T x``  s.t.  ``A_ub x <= b_ub``, ``A_eq x = b_eq``, ``lower <= x <= upper``;
    ``c, lower, upper : (cols,)``, ``A_ub : (m_ub, cols)``, ``A_eq : (m_eq, cols)``; bounds may be +-inf.
    """

    c: FloatArray
    A_ub: FloatArray
    b_ub: FloatArray
    A_eq: FloatArray
    b_eq: FloatArray
    lower: FloatArray
    upper: FloatArray

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols): inequality and equality rows together."""
        return (len(self.b_ub) + len(self.b_eq), len(self.c))


@dataclass(frozen=True, eq=False)
class LPAppend:
    """Rows, then columns, to append to a loaded LP (plain arrays, no scipy.sparse: they go straight to the solver).

    The new rows have entries in the LP's existing columns (``row_*``: CSR
    arrays of a ``(n_rows, existing columns)`` matrix); the new columns have
    entries in every row, old and new (``col_*``: CSC arrays of a
    ``(first_row + n_rows, n_cols)`` matrix).  ``first_row``: the LP's row
    count before the append.
    """

    first_row: int
    row_lower: FloatArray
    row_upper: FloatArray
    row_starts: NDArray[np.int32]
    row_index: NDArray[np.int32]
    row_value: FloatArray
    col_lower: FloatArray
    col_upper: FloatArray
    col_starts: NDArray[np.int32]
    col_index: NDArray[np.int32]
    col_value: FloatArray

    @property
    def n_rows(self) -> int:
        """The number of rows appended."""
        return len(self.row_lower)

    @property
    def n_cols(self) -> int:
        """The number of columns appended."""
        return len(self.col_lower)

    def rows_matrix(self, n_existing: int) -> sp.csr_matrix:
        """(n_rows, n_existing) the new rows' entries in the existing columns."""
        import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

        starts = np.concatenate([self.row_starts, [len(self.row_index)]])
        return sp.csr_matrix((self.row_value, self.row_index, starts), shape=(self.n_rows, n_existing))

    def cols_matrix(self) -> sp.csc_matrix:
        """(first_row + n_rows, n_cols) the new columns."""
        import scipy.sparse as sp  # here: the default method never needs it, and its import is slow

        starts = np.concatenate([self.col_starts, [len(self.col_index)]])
        shape = (self.first_row + self.n_rows, self.n_cols)
        return sp.csc_matrix((self.col_value, self.col_index, starts), shape=shape)


@dataclass(frozen=True, eq=False)
class LPResult:
    """Solution of one LP.  ``x``, ``objective`` and ``row_dual`` are meaningful only when OPTIMAL.

    ``row_dual`` (rows,) are the solver's row duals (empty where not asked for).
    """

    status: LPStatus
    x: FloatArray
    objective: float
    iterations: int = 0
    seconds: float = 0.0
    detail: str = ""
    row_dual: FloatArray = field(default_factory=lambda: np.zeros(0))

    @property
    def ok(self) -> bool:
        """True when the status is OPTIMAL."""
        return self.status is LPStatus.OPTIMAL
