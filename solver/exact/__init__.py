"""The fast method: the paper's answers, many times faster, behind ``formulation.method.Method``.

- ``fast``: ``FastMethod``, the chain the search uses by default;
- ``lattice``: problem (8) over the whole lattice from few LPs (Berge's transversals of the witnesses);
- ``internal_force_certificates``: problem (8) settled by NNLS, a feasible point or a Farkas vector;
- ``blocks``: problem (5)'s vertex blocks one at a time (their systems, bounds and LP data);
- ``block_simplex``: a batched dual simplex that certifies each block feasible, or cuts it;
- ``cutting_plane``: problem (5) by cutting planes in (z, f_com), Kelley's method over the blocks' cuts;
- ``cutting_run``: one mode mask's run of the cutting planes (its cuts, probes and master point);
- ``shared_block``: what every cutting plane of a model shares, and the check that no mask has
  equilibrium;
- ``master``: the master problem of the cutting planes, the largest z the cuts allow;
- ``symmetry``: reflections and rotations of a grasp that map one mask's problem (5) onto another's;
- ``mirror``: a mask that a symmetry maps onto another takes its answer, mapped and checked;
- ``vertex_generation``: constraint generation over the sphere vertices, for masks the cuts cannot
  settle;
- ``certifier``: feasibility of vertex blocks without an LP (supports, NNLS, Farkas cuts);
- ``fixed_commands``: problem (5) around a known optimum (the analysis's band ends and limiting vertex);
- ``warm``: warm starts, what one search learnt, typed, to start a similar one from.

May import: ``solver.errors``, ``solver.tolerances``, ``solver.modes``, ``solver.mechanics``,
``solver.formulation`` (the LP data it accelerates, the ``Method`` protocol) and ``solver.backends``.
Never ``solver.methods``, ``analysis``, ``studies``, ``planning``, ``io`` or ``app``.
"""
