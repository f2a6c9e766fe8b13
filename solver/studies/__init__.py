"""Studies built on the plan: sweeps and mode schedules, stability maps, placements, batches.

Each runs many plans; the executor spreads them over a Dask cluster.

- ``executor``: the one executor of studies (Dask: a local cluster, or an existing one by address; or
  processes forked from this one);
- ``where``: where a study runs by default, chosen from the size of the work;
- ``sweep``: sweeps (``graspless-sweep/1``), every sample planned with the exhaustive search;
- ``schedule``: the mode schedule with the fewest switches along a sweep (dynamic programming);
- ``sweep_plot``: the plot of a sweep (z along the path, the best, the schedule);
- ``stability_map``: the best stability with one finger at each of many points of the surface;
- ``surface_points``: points spread evenly by area over the object's faces, away from the edges;
- ``placement``: where to put some fingers for the largest best stability, within a budget of solves;
- ``cma_es``: a small CMA-ES (ask and tell) for the placement search;
- ``along``: placements along a sweep: a placement's least stability over a motion's samples;
- ``batch``: many scenario and sweep files solved on the executor, one result file each.

May import: everything in the solver below it (``io``, ``mechanics``, ``formulation``, ``backends``,
``exact``, ``methods``, ``analysis``, ``planning``, ``plan_writer``, and ``solver.errors``,
``solver.tolerances``, ``solver.modes``).  Never ``app``.
"""
