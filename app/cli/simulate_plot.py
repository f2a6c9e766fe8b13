"""A ``graspless-simulation/1`` file drawn with plotly: the run in 3D, its errors and forces over time, its study."""

from __future__ import annotations

from typing import Any

#: Colours of the fingers (as in the planner: position blue, force orange).
MODE_COLOUR = {"position": "#1f77b4", "force": "#ff7f0e"}
GREY = "#9a9a9a"


def _rotation(q: Any) -> Any:
    """(3, 3) rotation matrix of a unit quaternion (w, x, y, z)."""
    import numpy as np

    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _scene_traces(data: dict[str, Any], run: dict[str, Any]) -> list[Any]:
    """Draw the object at the start and at the end, the fingertips' paths, the contact forces at the end."""
    import numpy as np
    import plotly.graph_objects as go

    import solver

    body = solver.load_scenario(data["scenario_data"]).body
    ro = run["rollout"]
    traces = []
    for k, (colour, name, opacity) in ((0, ("#dddddd", "start", 0.2)), (-1, ("#8fbc8f", "end", 0.5))):
        R = _rotation(ro["object_quat"][k])
        v = body.vertices @ R.T + np.array(ro["object_pos"][k])
        f = body.faces
        traces.append(
            go.Mesh3d(
                x=v[:, 0], y=v[:, 1], z=v[:, 2], i=f[:, 0], j=f[:, 1], k=f[:, 2],
                color=colour, opacity=opacity, name=f"object ({name})", hoverinfo="skip", showlegend=True,
            )
        )  # fmt: skip
    if "floor" in data["scenario_data"]["environment"]:
        c, h = np.array(ro["object_pos"][0]), 0.8 * body.extent
        traces.append(
            go.Mesh3d(
                x=[c[0] - h, c[0] + h, c[0] + h, c[0] - h], y=[c[1] - h, c[1] - h, c[1] + h, c[1] + h],
                z=[0.0] * 4, i=[0, 0], j=[1, 2], k=[2, 3], color="#b0b0b0", opacity=0.35, name="floor",
                hoverinfo="skip",
            )
        )  # fmt: skip
    tips = np.array(ro["tips"], dtype=float).reshape(len(ro["times"]), -1, 3)
    for i, mode in enumerate(run["modes"]):
        path = tips[:, i]
        traces.append(
            go.Scatter3d(
                x=path[:, 0], y=path[:, 1], z=path[:, 2], mode="lines+markers",
                marker={"size": 2, "color": MODE_COLOUR[mode]}, line={"color": MODE_COLOUR[mode], "width": 4},
                name=f"finger {i} ({mode})",
            )
        )  # fmt: skip
    arrows = np.array(ro["arrows"][-1], dtype=float).reshape(-1, 6)
    if len(arrows):
        scale = 0.05 * body.extent / max(float(np.abs(arrows[:, 3:]).max()), 1e-12)
        xs, ys, zs = [], [], []
        for a in arrows:
            end = a[:3] + scale * a[3:]
            xs += [a[0], end[0], None]
            ys += [a[1], end[1], None]
            zs += [a[2], end[2], None]
        traces.append(
            go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line={"color": "#d62728", "width": 5}, name="contact forces")
        )
    return traces


def _time_traces(run: dict[str, Any], tolerance: float) -> tuple[list[Any], list[Any]]:
    """Draw over time the displacement with its tolerance, and each finger's normal force."""
    import numpy as np
    import plotly.graph_objects as go

    ro = run["rollout"]
    t = ro["times"]
    disp = [
        go.Scatter(x=t, y=np.array(ro["displacement"]) * 1e3, name="displacement [mm]", line={"color": "#2ca02c"}),
        go.Scatter(x=[t[0], t[-1]], y=[tolerance * 1e3] * 2, name="tolerance", line={"color": GREY, "dash": "dash"}),
    ]
    force = np.array(ro["normal_force"], dtype=float).reshape(len(t), -1)
    forces = [
        go.Scatter(x=t, y=force[:, i], name=f"N{i} ({mode}) [N]", line={"color": MODE_COLOUR[mode]})
        for i, mode in enumerate(run["modes"])
    ]
    return disp, forces


def _study_traces(run: dict[str, Any]) -> list[Any]:
    """Each direction's simulated threshold against the model's, with z and the bracket."""
    import plotly.graph_objects as go

    study = run["disturbance"]
    model = [m if m is not None else 0.0 for m in study["model_thresholds"]]
    sim = study["thresholds"]
    top = max([*model, *sim, run["stability"] or 0.0]) * 1.1 or 1.0
    traces = [
        go.Scatter(x=model, y=sim, mode="markers", name="directions", marker={"size": 7, "color": "#9467bd"}),
        go.Scatter(x=[0, top], y=[0, top], mode="lines", name="simulated = model", line={"color": GREY, "dash": "dot"}),
    ]
    if run["stability"] is not None:
        traces.append(go.Scatter(x=[0, top], y=[run["stability"]] * 2, name="z", line={"color": "#ff7f0e"}))
    if run["stability_bracket"] is not None:
        lo, hi = run["stability_bracket"]
        traces.append(
            go.Scatter(x=[0, top, top, 0], y=[lo, lo, hi, hi], fill="toself", name="bracket", line={"width": 0},
                       fillcolor="rgba(255,127,14,0.15)")
        )  # fmt: skip
    return traces


def _comparison_traces(data: dict[str, Any]) -> list[Any]:
    """Draw the other combinations' peak internal forces, coloured by success."""
    import plotly.graph_objects as go

    runs = data["runs"][1:]
    names = ["/".join(m[0].upper() for m in r["modes"]) for r in runs]
    colours = ["#2ca02c" if r["success"] else "#d62728" for r in runs]
    return [go.Bar(x=names, y=[r["peak_internal_force"] for r in runs], marker={"color": colours}, name="internal")]


def simulation_figure(data: dict[str, Any]) -> Any:
    """Draw a ``graspless-simulation/1`` dict (its first run) as a plotly figure."""
    from plotly.subplots import make_subplots

    run = data["runs"][0]
    study = run["disturbance"] is not None
    titles = (
        "the run (start grey, end green; contact forces red)",
        "the object's distance from the desired motion",
        "finger normal forces",
        "simulated threshold per direction vs the model's" if study else "other combinations: peak internal force [N]",
    )
    fig = make_subplots(
        rows=2, cols=2, specs=[[{"type": "scene"}, {"type": "xy"}], [{"type": "xy"}, {"type": "xy"}]],
        subplot_titles=titles, horizontal_spacing=0.08, vertical_spacing=0.12,
    )  # fmt: skip
    for tr in _scene_traces(data, run):
        fig.add_trace(tr, row=1, col=1)
    disp, forces = _time_traces(run, float(data["tolerance"]["displacement"]))
    for tr in disp:
        fig.add_trace(tr, row=1, col=2)
    for tr in forces:
        fig.add_trace(tr, row=2, col=1)
    for tr in _study_traces(run) if study else _comparison_traces(data):
        fig.add_trace(tr, row=2, col=2)
    verdict = "success" if run["success"] else ("followed" if run["followed"] else "failed")
    fig.update_layout(
        title=f"{data['scenario']}: {'/'.join(run['modes'])}, {verdict}",
        scene={"aspectmode": "data"},
        margin={"l": 10, "r": 10, "t": 70, "b": 10},
        legend={"font": {"size": 10}},
    )
    fig.update_xaxes(title_text="t [s]", row=1, col=2)
    fig.update_xaxes(title_text="t [s]", row=2, col=1)
    if study:
        fig.update_xaxes(title_text="model threshold [N]", row=2, col=2)
        fig.update_yaxes(title_text="simulated threshold [N]", row=2, col=2)
    return fig
