"""The paper's method as it is written: problems (8) and (5) as LP data, the search, the checks.

Read in this order:

- ``lp``: LP data (``LinearProgram``, ``DenseLP``, ``LPAppend``) and results (``LPResult``, ``LPStatus``),
  independent of any solver;
- ``internal_force``: problem (8), can excessive internal force build up?, in its feasibility form;
- ``stability``: problem (5), the stability value z with the commanded forces as variables, all N sphere
  vertex blocks of eq. (9) in one LP;
- ``equilibrium``: whether problem (5) has no equilibrium at all (a Farkas certificate, for when HiGHS
  cannot decide);
- ``checks``: the post-conditions of every solution (wrench balance, cones, f_max);
- ``admissibility``: problem (8) over the lattice of combinations, the frontier of minimal admissible
  sets, and the paper's walk in search order (``InOrder``);
- ``method``: the ``Method`` protocol, what the search asks of a method (problem (8) for one mask and
  over the lattice, problem (5) for several masks);
- ``reference``: the reference method, the paper's LPs built densely and solved directly;
- ``search``: the search of Section III-D with the two monotonicity properties.

May import: ``solver.errors``, ``solver.tolerances``, ``solver.modes``, ``solver.mechanics`` (the model
the LPs are built from) and, of ``solver.backends``, only the one LP interface ``backends.highs``.
Never ``solver.exact`` (the fast method lives there, behind ``Method``), nor ``solver.methods``,
``analysis``, ``studies``, ``planning``, ``io`` or ``app``.  ``tests/unit/test_import_rules.py`` pins it.
"""
