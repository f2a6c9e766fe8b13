"""The ``graspless`` command line (``app.cli.main:main``): one module per subcommand.

May import ``app.state``, ``app.web`` (``serve`` only) and ``solver``; heavy
imports (the solver's numerics, viser, Dask, plotly) happen inside each
subcommand's ``run``, so ``graspless --help`` stays light.  The subcommands
print their results and progress: that is their job.

Modules: ``main`` (the table of subcommands), ``solve``, ``serve``, ``sweep``,
``map`` (with ``map_plot``), ``place``, ``batch``, ``simulate`` (with
``simulate_plot``), ``task``; ``summary`` (a plan as text), ``study_options``
(what map and place share), ``common`` (atomic writes, result file names).
"""

from app.cli.main import main

__all__ = ["main"]
