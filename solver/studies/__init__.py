"""Studies built on the plan: sweeps and mode schedules, stability maps, placements, batches.

Each runs many plans; the executor (``solver.studies.executor``) spreads them
over a Dask cluster (a local one by default, an existing one by address).
"""
