"""graspless app: the command line and the viser web planner.

The app holds no mechanics: it reads scenarios, calls ``solver``, and shows or
writes the frozen results.
"""

import os

# The solver's matrices are a few dozen rows wide: OpenBLAS's threads cost more than they give, on every
# thread that plans (docs/dev/performance.md, "One BLAS thread").  Set before numpy loads OpenBLAS, so the
# command, the planner's solver threads and the worker processes it starts all run with one; a value the
# user set wins.
for _name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
del _name
