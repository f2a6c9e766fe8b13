"""Execute a plan in the MuJoCo physics check and plot its simulated thresholds against the model's, per direction.

    python examples/physics_check.py [OUT_DIR]

The paper's pinch (Example 1: a cuboid slid along the floor by two fingers)
is planned, and the plan's best combination is executed in MuJoCo: half a
second of the desired slide, the force finger pressing with its f_com, the
position finger tracking its contact point.  Then the disturbance study:
constant external wrenches along 6 directions spread evenly in the norm of
eq. (6), each one's largest magnitude the plan still executes found by
bisection, beside the quasi-static model's own threshold in that direction,
z and the certified bracket on the true stability.  Writes
OUT_DIR/ex1-pinch.sim.json (graspless-simulation/1) and
OUT_DIR/ex1-pinch-thresholds.html, a plotly chart (OUT_DIR: the argument,
else $GRASPLESS_EXAMPLES_OUT, else a new temporary folder).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import plotly.graph_objects as go

import solver
from solver.sim.result import SimRun

#: A small study, so that the example runs in seconds: the CLI's default is 26 directions.
DIRECTIONS = 6
SECONDS = 0.5


def output_folder() -> Path:
    """Where this example writes: the first argument, else $GRASPLESS_EXAMPLES_OUT, else a temporary folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRASPLESS_EXAMPLES_OUT")
    folder = Path(given) if given else Path(tempfile.mkdtemp(prefix="graspless-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def thresholds_figure(run: SimRun) -> go.Figure:
    """Plot the simulated and the model's threshold per direction, with z and the bracket as lines."""
    d = run.disturbance
    assert d is not None
    labels = [f"e{j}" for j in range(len(d.thresholds))]
    fig = go.Figure()
    fig.add_bar(x=labels, y=d.thresholds, name="simulated (MuJoCo, bisection)", marker_color="#1f77b4")
    fig.add_scatter(
        x=labels, y=d.model, mode="markers", name="model (quasi-static)", marker={"size": 11, "color": "#ff7f0e"}
    )
    fig.add_hline(y=run.stability, line_dash="dash", annotation_text=f"z = {run.stability:.3g}")
    if run.bracket is not None:
        fig.add_hrect(y0=run.bracket[0], y1=run.bracket[1], line_width=0, fillcolor="#2ca02c", opacity=0.25)
    fig.update_layout(
        title="Example 1: the largest disturbance the plan still executes, per direction",
        xaxis_title="direction (evenly spread in the norm of eq. (6))",
        yaxis_title="threshold [N, norm of eq. (6)]",
    )
    return fig


def main() -> None:
    """Plan, execute with a small disturbance study, print and check the thresholds, write the file and chart."""
    scenario = solver.load_scenario(solver.preset("ex1-pinch"))
    plan = solver.plan(scenario)
    options = solver.SimOptions(disturbances=DIRECTIONS, seconds=SECONDS, compare=False, seed=0)
    # The plan file's best is executed (a plan of another scenario would be refused, naming the key).
    sim = solver.simulate(scenario, plan_file=plan.to_dict(), options=options)
    run = sim.executed
    assert run is not None and sim.status is solver.SimStatus.COMPLETE
    d = run.disturbance
    assert d is not None and run.stability is not None and run.bracket is not None

    modes = " ".join(m.value for m in run.modes)
    print(f"executed {modes} with f_com {run.f_com}: {'success' if run.success else 'failed'}")
    print(f"  pose error at most {1e3 * run.measures.displacement_max:.3g} mm ({sim.rule})")
    print(f"  z = {run.stability:.4g}, certified bracket [{run.bracket[0]:.4g}, {run.bracket[1]:.4g}]")
    for j, (sim_t, model_t) in enumerate(zip(d.thresholds, d.model, strict=True)):
        print(f"  direction e{j}: simulated {sim_t:7.3f} N   model {model_t:7.3f} N")
    print(f"  simulated minimum {d.minimum:.4g} N, median {d.median:.4g} N over {len(d.thresholds)} directions")

    # What the chart shows, checked: the plan executes; every direction holds some disturbance; the model's
    # threshold in each direction is at least the certified lower end of the true stability (z is a ball's
    # radius inside the set the model resists, the bracket its least radial value); the same seed gives the
    # same directions and the same thresholds.
    assert run.modes == plan.best.modes and run.success
    assert (d.thresholds > 0).all() and len(d.thresholds) == DIRECTIONS
    assert (d.model >= run.bracket[0] * (1 - 1e-6)).all()
    assert run.stability <= run.bracket[1] * (1 + 1e-6)
    again = solver.simulate(scenario, plan_file=plan.to_dict(), options=options).executed
    assert again is not None and again.disturbance is not None
    assert list(again.disturbance.thresholds) == list(d.thresholds)

    out = output_folder()
    (out / "ex1-pinch.sim.json").write_text(sim.to_json() + "\n")
    fig = thresholds_figure(run)
    assert len(fig.data) == 2
    fig.write_html(out / "ex1-pinch-thresholds.html", include_plotlyjs=True)
    print(f"wrote {out / 'ex1-pinch.sim.json'} and {out / 'ex1-pinch-thresholds.html'}")


if __name__ == "__main__":
    main()
