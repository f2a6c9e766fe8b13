"""Read a plan's analysis: the command band, the true stability, the limiting disturbance, the witnesses.

How precisely the force finger must hit its command, how far eq. (9)'s z is
from the true stability, the disturbance that limits it, and why a
combination fails (problem (8)'s squeeze).

    python examples/read_the_analysis.py [OUT_DIR]

Writes OUT_DIR/ex1-pinch.analysed.plan.json (OUT_DIR: the argument, else
$GRASPLESS_EXAMPLES_OUT, else a new temporary folder).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

import solver
from solver.analysis.settings import AnalysisSettings


def output_folder() -> Path:
    """Where this example writes: the first argument, else $GRASPLESS_EXAMPLES_OUT, else a temporary folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRASPLESS_EXAMPLES_OUT")
    folder = Path(given) if given else Path(tempfile.mkdtemp(prefix="graspless-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def main() -> None:
    """Analyse the pinch's plan and check what it says."""
    scenario = solver.load_scenario(solver.preset("ex1-pinch"))
    # The band keeps z >= 0.9 z*; the bracket on the true stability gets at most 2 s.
    settings = AnalysisSettings(band_fraction=0.1, bracket_seconds=2.0)
    plan = solver.plan(scenario, analyse=True, settings=settings)
    a, z, f_com = plan.analysis, plan.best.stability, plan.best.f_com[0]
    # (each part of the analysis is None when it does not apply: no stable mode, no force finger, ...)
    assert a is not None and z is not None and f_com is not None
    assert a.f_com_band is not None and a.bracket is not None and a.limiting_disturbance is not None

    # 1. The command band: finger 0 (force) may miss its 6.48 N by about +-0.4 N before z drops by 10 %.
    band = a.f_com_band[0]
    assert band is not None
    low, high = band
    print(f"finger 0 command {f_com:.3f} N, band (z >= 0.9 z*): {low:.3f} to {high:.3f} N")
    assert low < f_com < high and high - low > 0.5
    assert a.f_com_band[1] is None  # finger 1 is position-controlled: no command

    # 2. The bracket: eq. (9)'s z uses 76 directions and is a lower bound; the true radius lies in [lower, upper].
    b = a.bracket
    print(f"eq. (9): z = {z:.4f}; true stability in [{b.lower:.4f}, {b.upper:.4f}] ({b.status.value})")
    assert z <= b.lower + 1e-9 <= b.upper + 1e-9 and b.upper < 1.05 * 3.034

    # 3. The limiting disturbance: the wrench (force N, moment N m) at which z is reached, a push along y.
    w = np.asarray(a.limiting_disturbance)
    print("limiting disturbance:", np.array2string(w, precision=3, suppress_small=True))
    assert abs(w[1]) > 3.0 and np.allclose(w[[0, 2, 3, 4, 5]], 0.0, atol=1e-6)

    # 4. Witnesses: both fingers position-controlled (#0) could squeeze the object (problem (8)).
    for index, witness in a.witnesses:
        print(f"combination #{index} squeezes: environment contacts {witness.environment}, fingers {witness.fingers}")
    assert [(i, w.fingers) for i, w in a.witnesses] == [(0, (0, 1))]

    out = output_folder() / "ex1-pinch.analysed.plan.json"
    out.write_text(json.dumps(plan.to_dict(), indent=1) + "\n")
    assert {"f_com_band", "stability_bracket", "limiting_disturbance"} <= set(json.loads(out.read_text())["best"])
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
