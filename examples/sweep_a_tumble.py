"""Sweep a tumble and plot its mode schedule: Example 2's cuboid tipped about its lower edge from 0 to 60 degrees.

    python examples/sweep_a_tumble.py [OUT_DIR]

Every sample is solved, then the schedule with the fewest mode switches (and,
among those, the largest total z) is found by dynamic programming.  Writes
OUT_DIR/ex2-tumble.schedule.json and OUT_DIR/ex2-tumble.html, a plotly chart
of z against the angle (OUT_DIR: the argument, else $GRASPLESS_EXAMPLES_OUT,
else a new temporary folder).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import solver
from solver.studies import sweep_plot


def output_folder() -> Path:
    """Where this example writes: the first argument, else $GRASPLESS_EXAMPLES_OUT, else a temporary folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRASPLESS_EXAMPLES_OUT")
    folder = Path(given) if given else Path(tempfile.mkdtemp(prefix="graspless-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def main() -> None:
    """Run the tumble sweep, print and check its schedule, write the schedule file and the chart."""
    # A graspless-sweep/1 file: the base scenario (ex2-pinch) and what varies (pose.rotation.angle_deg).
    result = solver.sweep(solver.preset("ex2-tumble", kind="sweep"))
    angles = result.sweep.vary[0].values

    # Per sample: the best combination and its z; the schedule picks one combination per sample.
    for k in range(0, len(angles), 10):
        sample, chosen = result.samples[k], result.scheduled[k]
        z = "-" if sample.best.stability is None else f"{sample.best.stability:.3f}"
        modes = "gap" if chosen is None else "/".join(m.value for m in chosen.modes)
        print(f"  {angles[k]:5.1f} deg: best z {z:>6}   scheduled {modes}")
    print(f"{result.sweep.name}: {result.status}, {result.switches} switches")

    # Below 9 degrees nothing is stable (a gap); from there on one combination, F P, holds throughout.
    stable = [k for k, c in enumerate(result.scheduled) if c is not None]
    assert result.status == "gaps" and result.switches == 0
    assert stable == list(range(9, 61)) and angles[stable[0]] == 9.0
    assert {tuple(m.value for m in c.modes) for c in result.scheduled if c is not None} == {("force", "position")}

    out = output_folder()
    (out / "ex2-tumble.schedule.json").write_text(json.dumps(result.to_dict(), indent=1) + "\n")
    # The chart: z of every combination against the angle, the threshold band, the schedule and its gaps.
    fig = sweep_plot.figure(result)
    assert len(fig.data) >= 3
    fig.write_html(out / "ex2-tumble.html", include_plotlyjs=True)
    print(f"wrote {out / 'ex2-tumble.schedule.json'} and {out / 'ex2-tumble.html'}")


if __name__ == "__main__":
    main()
