"""The picture of a planned manipulation: the object along the way in 3D, and z along the samples.

Top: the floor (the working area when the task has one), the object at the
start (grey), as wireframes at every third sample of a tumble or pivot and at
the end of every step (one colour per kind of step), at the end (filled), the
goal as a green dashed wireframe, the path of the object frame's origin, and
the fingertips at the drawn samples coloured by their scheduled mode (orange
force, blue position, as in the planner).  Bottom: the scheduled z of every
sample in order, one colour per kind of step, the least stability as a dashed
line, and a cross at each finger-mode switch.

    write(manipulation, "task.html")   # plotly.js embedded (works offline)
    write(manipulation, "task.png")    # through kaleido and Chromium
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from solver.mechanics.faces import faces_of
from solver.modes import Mode
from solver.studies.sweep_plot import FORCE_RGB, POSITION_RGB, save
from solver.task.floor import rotation_of, world_points
from solver.task.manipulation import Manipulation, Sample

KIND_COLOURS = {"slide": "#1f77b4", "tumble": "#d62728", "pivot": "#9467bd", "regrasp": "#7f7f7f"}
GOAL = "#2ca02c"


def _rgb(c: tuple[int, int, int]) -> str:
    return f"rgb({c[0]},{c[1]},{c[2]})"


def _mesh(go: Any, m: Manipulation, R: np.ndarray, position: tuple[float, float], colour: str, name: str) -> Any:
    body = m.task.body
    v = world_points(body, R, position, body.vertices)
    f = body.faces
    return go.Mesh3d(
        x=v[:, 0],
        y=v[:, 1],
        z=v[:, 2],
        i=f[:, 0],
        j=f[:, 1],
        k=f[:, 2],
        color=colour,
        opacity=0.3,
        flatshading=True,
        name=name,
        showlegend=False,
        hoverinfo="name",
    )


def _edges(m: Manipulation, poses: list[tuple[np.ndarray, tuple[float, float]]]) -> np.ndarray:
    """(k, 3) float: the faces' edges of the object at these poses, as polylines split by NaN rows."""
    body = m.task.body
    segments = np.concatenate([f.edges for f in faces_of(body)])  # (E, 2, 3), object frame
    out = []
    for R, position in poses:
        ends = world_points(body, R, position, segments.reshape(-1, 3)).reshape(-1, 2, 3)
        gap = np.full((len(ends), 1, 3), np.nan)
        out.append(np.concatenate([ends, gap], axis=1).reshape(-1, 3))
    return np.concatenate(out) if out else np.zeros((0, 3))


def _gaps(v: np.ndarray) -> list[float | None]:
    """Coordinates with None where ``v`` is NaN (plotly breaks a line at None)."""
    return [None if np.isnan(x) else float(x) for x in v]


def _lines(go: Any, xyz: np.ndarray, colour: str, name: str, dash: str = "solid") -> Any:
    return go.Scatter3d(
        x=_gaps(xyz[:, 0]),
        y=_gaps(xyz[:, 1]),
        z=_gaps(xyz[:, 2]),
        mode="lines",
        name=name,
        legendgroup=name,
        line={"color": colour, "width": 3, "dash": dash},
        hoverinfo="name",
        connectgaps=False,
    )


def _drawn(m: Manipulation) -> list[tuple[str, Sample]]:
    """Return the samples drawn in 3D, with their step's kind.

    Every third sample of a tumble or pivot, and every step's last one.
    """
    keep: list[tuple[str, Sample]] = []
    for st in m.steps:
        if st.kind in ("tumble", "pivot"):
            keep.extend((st.kind, s) for s in st.samples[1:-1:3])
        if st.kind != "regrasp":
            keep.append((st.kind, st.samples[-1]))
    return keep


def _fingers(go: Any, m: Manipulation, drawn: list[Sample]) -> list[Any]:
    """Return the fingertips at the drawn samples, one trace per mode."""
    pts: dict[Mode, list[np.ndarray]] = {Mode.FORCE: [], Mode.POSITION: []}
    for s in drawn:
        P = np.array([s.points[j] for j in s.fingers], dtype=float).reshape(-1, 3)
        W = world_points(m.task.body, s.rotation, s.position, P)
        for w, mode in zip(W, s.modes, strict=True):
            pts[mode].append(w)
    out = []
    for mode, colour in ((Mode.FORCE, FORCE_RGB), (Mode.POSITION, POSITION_RGB)):
        if pts[mode]:
            a = np.array(pts[mode])
            out.append(
                go.Scatter3d(
                    x=a[:, 0],
                    y=a[:, 1],
                    z=a[:, 2],
                    mode="markers",
                    name=f"finger, {mode.value} control",
                    marker={"size": 6, "color": _rgb(colour), "line": {"width": 1, "color": "#222"}},
                )
            )
    return out


def _floor(go: Any, m: Manipulation, xyz: np.ndarray) -> Any:
    """Return the floor under everything drawn (the working area when there is one)."""
    if m.task.area is not None:
        (x0, x1), (y0, y1) = m.task.area
    else:
        pad = 0.3 * m.task.body.extent
        x0, y0 = np.nanmin(xyz[:, 0]) - pad, np.nanmin(xyz[:, 1]) - pad
        x1, y1 = np.nanmax(xyz[:, 0]) + pad, np.nanmax(xyz[:, 1]) + pad
    return go.Mesh3d(
        x=[x0, x1, x1, x0],
        y=[y0, y0, y1, y1],
        z=[0, 0, 0, 0],
        i=[0, 0],
        j=[1, 2],
        k=[2, 3],
        color="#c8b99a",
        opacity=0.35,
        name="floor",
        showlegend=False,
        hoverinfo="name",
    )


def _scene(go: Any, m: Manipulation) -> list[Any]:
    drawn = _drawn(m)
    start, goal = m.task.start, m.task.goal
    traces = [_mesh(go, m, rotation_of(m.task.body, start), start.position, "#888", "start")]
    everything = [_edges(m, [(rotation_of(m.task.body, start), start.position)])]
    for kind in KIND_COLOURS:
        poses = [(s.rotation, s.position) for k, s in drawn if k == kind]
        if poses:
            xyz = _edges(m, poses)
            everything.append(xyz)
            traces.append(_lines(go, xyz, KIND_COLOURS[kind], kind))
    if drawn:
        last = drawn[-1][1]
        traces.append(_mesh(go, m, last.rotation, last.position, KIND_COLOURS.get(drawn[-1][0], "#555"), "end"))
    goal_xyz = _edges(m, [(rotation_of(m.task.body, goal), goal.position)])
    traces.append(_lines(go, goal_xyz, GOAL, "goal", dash="dash"))
    samples = m.samples()
    if samples:
        o = np.array([world_points(m.task.body, s.rotation, s.position, np.zeros((1, 3)))[0] for s in samples])
        traces.append(_lines(go, o, "#444", "path of the object's origin"))
    traces.extend(_fingers(go, m, [s for _k, s in drawn] + samples[:1]))
    traces.insert(0, _floor(go, m, np.concatenate([*everything, goal_xyz])))
    return traces


def _timeline(go: Any, m: Manipulation) -> list[Any]:
    """Return the scheduled z along the samples, per step; the least stability; the switches."""
    traces, k = [], 0
    shown: set[str] = set()
    prev: Sample | None = None
    switches: list[tuple[int, float]] = []
    for st in m.steps:
        xs = list(range(k, k + len(st.samples)))
        ys = [s.stability for s in st.samples]
        traces.append(
            go.Scatter(
                x=xs,
                y=ys,
                mode="lines+markers",
                name=st.kind,
                legendgroup=st.kind,
                showlegend=st.kind == "regrasp" and st.kind not in shown,
                line={"color": KIND_COLOURS.get(st.kind, "#333")},
                xaxis="x",
                yaxis="y",
            )
        )
        shown.add(st.kind)
        for j, s in enumerate(st.samples):
            if prev is not None and switched(prev, s):
                switches.append((k + j, s.stability))
            prev = s
        k += len(st.samples)
    traces.append(
        go.Scatter(
            x=[0, max(k - 1, 0)],
            y=[m.task.min_stability] * 2,
            mode="lines",
            name="least stability",
            line={"dash": "dash", "color": "#2ca02c"},
        )
    )
    if switches:
        a = np.array(switches)
        traces.append(
            go.Scatter(x=a[:, 0], y=a[:, 1], mode="markers", name="mode switch", marker={"symbol": "x", "size": 11})
        )
    return traces


def switched(a: Sample, b: Sample) -> bool:
    """Whether a finger touching the object at both samples changes its mode from ``a`` to ``b``."""
    ma = dict(zip(a.fingers, a.modes, strict=True))
    return any(ma.get(f, mode) is not mode for f, mode in zip(b.fingers, b.modes, strict=True))


def timeline(m: Manipulation) -> Any:
    """Return the timeline alone (2-D): z along the samples, each step shaded and named, the switches crossed.

    The planner's Task tab shows it next to its sample slider (the x axis is the slider's sample index).
    """
    import plotly.graph_objects as go

    fig = go.Figure(_timeline(go, m))
    k = 0
    for n, st in enumerate(m.steps):
        end = k + len(st.samples) - 1
        colour = KIND_COLOURS.get(st.kind, "#333")
        fig.add_vrect(
            x0=k - 0.45,
            x1=end + 0.45,
            fillcolor=colour,
            opacity=0.12,
            line_width=0,
            annotation_text=f"{n + 1} {st.kind}",
            annotation_position="top left",
            annotation_font={"size": 9, "color": colour},
        )
        k = end + 1
    fig.update_layout(
        template="plotly_white",
        margin={"l": 40, "r": 10, "t": 30, "b": 40},
        legend={"orientation": "h", "y": -0.3},
        xaxis={"title": {"text": "sample"}},
        yaxis={"title": {"text": "z"}},
    )
    return fig


def figure(m: Manipulation) -> Any:
    """Return the plotly figure of a manipulation (planned or not: then the start, the goal and the reason)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fig = make_subplots(
        rows=2,
        cols=1,
        row_heights=[0.68, 0.32],
        vertical_spacing=0.06,
        specs=[[{"type": "scene"}], [{"type": "xy"}]],
    )
    for tr in _scene(go, m):
        fig.add_trace(tr, row=1, col=1)
    for tr in _timeline(go, m):
        fig.add_trace(tr, row=2, col=1)
    name = m.task.name or "task"
    if m.totals is not None:
        t = m.totals
        counts = f"{t.primitives} primitives, {t.regrasps} regrasps, {t.switches} switches"
        head = f"{name}: {counts}, least z {t.least_stability:.3g}"
    else:
        head = f"{name}: {m.status}: {m.reason}"
    fig.update_layout(
        title={"text": head[:160]},
        template="plotly_white",
        margin={"l": 50, "r": 20, "t": 50, "b": 40},
        scene={"aspectmode": "data", "camera": {"eye": {"x": 0.4, "y": -2.0, "z": 0.7}}},
    )
    fig.update_xaxes(title_text="sample (in order)", row=2, col=1)
    fig.update_yaxes(title_text="stability z", row=2, col=1)
    return fig


def write(m: Manipulation, path: str | os.PathLike[str]) -> Path:
    """Write the picture: ``.html`` (plotly.js embedded) or ``.png`` (kaleido; BROWSER_PATH defaults to Chromium)."""
    fig = figure(m)
    fig.update_layout(width=1000, height=900)
    return save(fig, path, scale=1.0)


__all__ = ["figure", "switched", "timeline", "write"]
