"""A stability map file drawn with plotly: the object's faces and the points coloured by z."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

#: Colour of the points where no combination is stable.
GREY = "#9a9a9a"


def map_figure(data: dict[str, Any]) -> Any:
    """Draw a ``graspless-map/1`` dict as a plotly 3D figure: a faint object, points by z, grey ones."""
    import numpy as np
    import plotly.graph_objects as go

    import solver

    scenario = solver.load_scenario(data["scenario"])
    v, f = scenario.body.vertices, scenario.body.faces
    pts = data["points"]
    xyz = np.array([p["point"] for p in pts]).reshape(-1, 3)
    z = np.array([np.nan if p["stability"] is None else p["stability"] for p in pts], dtype=float)
    ok = ~np.isnan(z)
    traces = [
        go.Mesh3d(
            x=v[:, 0],
            y=v[:, 1],
            z=v[:, 2],
            i=f[:, 0],
            j=f[:, 1],
            k=f[:, 2],
            color="#dddddd",
            opacity=0.25,
            hoverinfo="skip",
            name="object",
        ),
        go.Scatter3d(
            x=xyz[ok, 0],
            y=xyz[ok, 1],
            z=xyz[ok, 2],
            mode="markers",
            name="stable",
            marker={"size": 4, "color": z[ok], "colorscale": "Viridis", "colorbar": {"title": {"text": "stability z"}}},
            text=[f"z = {t:.3g}" for t in z[ok]],
        ),
        go.Scatter3d(
            x=xyz[~ok, 0],
            y=xyz[~ok, 1],
            z=xyz[~ok, 2],
            mode="markers",
            name="no stable mode",
            marker={"size": 3, "color": GREY},
        ),
    ]
    others = [fg["point"] for k, fg in enumerate(data["scenario"]["fingers"]) if k != data["finger"]]
    if others:
        o = np.array(others, dtype=float)
        traces.append(
            go.Scatter3d(
                x=o[:, 0],
                y=o[:, 1],
                z=o[:, 2],
                mode="markers",
                name="other fingers",
                marker={"size": 8, "color": "#d62728", "symbol": "diamond"},
            )
        )
    fig = go.Figure(traces)
    fig.update_layout(
        title=f"Stability map of finger {data['finger']}: {scenario.name}",
        scene={"aspectmode": "data"},
        legend={"x": 0.0, "y": 1.0},
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
    )
    return fig


def write_figure(fig: Any, path: Path) -> None:
    """HTML (self-contained) or PNG (kaleido; Chromium from ``BROWSER_PATH``, Debian's when unset)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".png":
        if not os.environ.get("BROWSER_PATH") and Path("/usr/bin/chromium").exists():
            os.environ["BROWSER_PATH"] = "/usr/bin/chromium"
        fig.write_image(str(path), width=1000, height=750)
    else:
        fig.write_html(str(path), include_plotlyjs=True)
