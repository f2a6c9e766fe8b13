"""Map where one finger works, then search where to put two: the paper's Example 1 pinch.

    python examples/map_and_place.py [OUT_DIR]

``stability_map`` solves finger 0 at points spread evenly by area over the
faces (finger 1 where it is); ``place`` searches placements of both fingers
within a budget of solves (samples on every pair of faces, then CMA-ES on the
faces).  Writes OUT_DIR/ex1-pinch.map.json, ex1-pinch.place.json and
ex1-pinch.map.html (OUT_DIR: the argument, else $GRASPLESS_EXAMPLES_OUT, else
a new temporary folder).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import plotly.graph_objects as go

import solver


def output_folder() -> Path:
    """Where this example writes: the first argument, else $GRASPLESS_EXAMPLES_OUT, else a temporary folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRASPLESS_EXAMPLES_OUT")
    folder = Path(given) if given else Path(tempfile.mkdtemp(prefix="graspless-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def main() -> None:
    """Map finger 0, place both fingers, re-check the best placement and write the files and a 3D chart."""
    scenario = solver.load_scenario(solver.preset("ex1-pinch"))
    z0 = solver.plan(scenario).best.stability
    assert z0 is not None
    out = output_folder()

    # The map: 200 points; z is NaN where no combination is stable.
    m = solver.stability_map(scenario, finger=0, samples=200, seed=0)
    z = m.stability
    best = m.best()
    assert best is not None
    print(f"map of finger 0: {np.count_nonzero(~np.isnan(z))} of {len(z)} points stable, best z {z[best]:.3f}")
    print(f"  at {np.round(m.surface.points[best], 3)} (face {int(m.surface.face[best])}); the preset has z {z0:.3f}")
    assert z[best] > z0  # somewhere on the faces finger 0 does better than at (0, 1, 0)
    (out / "ex1-pinch.map.json").write_text(json.dumps(m.to_dict(), indent=1) + "\n")

    # A 3D chart of the map, coloured by z.
    pts = m.surface.points
    fig = go.Figure(go.Scatter3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="markers", marker={"color": z}))
    fig.update_layout(title="ex1-pinch: stability z of finger 0", scene={"aspectmode": "data"})
    fig.write_html(out / "ex1-pinch.map.html", include_plotlyjs=True)

    # The placement of both fingers: at most 150 solves, a seed gives one result.
    placement = solver.place(scenario, fingers=[0, 1], budget=150, seed=0)
    top = placement.best
    assert top is not None and placement.solves <= 150
    print(f"placement: best z {top.z:.3f} with fingers at {np.round(top.points, 3).tolist()}")
    # Every reported placement is exactly the plan of the scenario with the fingers moved there.
    moved = scenario
    for finger, point, normal in zip(placement.fingers, top.points, top.normals, strict=True):
        moved = moved.with_finger(finger, np.array(point), np.array(normal))
    assert solver.plan(moved).best.stability == top.z and top.z > z0
    (out / "ex1-pinch.place.json").write_text(json.dumps(placement.to_dict(), indent=1) + "\n")
    print(f"wrote {out}/ex1-pinch.map.json, ex1-pinch.place.json and ex1-pinch.map.html")


if __name__ == "__main__":
    main()
