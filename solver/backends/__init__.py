"""The numerical solvers the method calls, each behind one module that maps its answers to ours.

- ``highs``: the one module that talks to HiGHS (``highspy``): one-off solves of ``LinearProgram`` and
  ``DenseLP``, loaded sessions with hot starts, every HiGHS status mapped to ``formulation.lp.LPStatus``;
- ``nnls``: non-negative least squares, scipy's compiled routine without its per-call checks;
- ``lapack``: the block simplex's QR routines, scipy's own, loaded without ``scipy.linalg``'s slow package;
- ``scipy_ext``: loads one of scipy's compiled modules from its file alone (for ``nnls`` and ``lapack``);
- ``blas``: one BLAS thread while the solver plans (threadpoolctl): its products are too small for more;
- ``nominal``: the nominal contact forces of a chosen combination, a least-squares QP solved with OSQP.

May import: ``solver.errors``, ``solver.tolerances``, ``solver.mechanics`` (the model a QP is built from)
and ``solver.formulation.lp`` (the LP data and results), nothing else above.
"""
