"""The plot of a sweep: z along the path for every admissible combination, the best, the schedule.

One line per combination (mode colours: blue for all fingers in position
control, orange for all in force control, in between by the share of force
fingers; the dash tells apart combinations with as many force fingers), the
per-sample best as dots, the schedule as a thick line with its switch points
marked, the area below the eligibility threshold shaded and the gaps shaded.

    fig = figure(result)
    write(result, "tumble.html")   # plotly.js embedded (works offline)
    write(result, "tumble.png")    # through kaleido and Chromium
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

from solver.modes import Mode
from solver.studies.sweep import SweepResult

POSITION_RGB = (31, 119, 180)
FORCE_RGB = (240, 128, 20)
MIXED = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#d62728")
DASHES = ("solid", "dash", "dot", "dashdot", "longdash", "longdashdot")
#: Chromium used by kaleido for PNG export when BROWSER_PATH is not set.
CHROMIUM = "/usr/bin/chromium"


def mode_label(modes: tuple[Mode, ...]) -> str:
    """``F P`` style label (F force, P position, per finger)."""
    return " ".join("F" if m is Mode.FORCE else "P" for m in modes) or "(no fingers)"


def mode_color(modes: tuple[Mode, ...]) -> str:
    """Blue for all position, orange for all force (the planner's colours); mixed ones from a palette."""
    nf = sum(m is Mode.FORCE for m in modes)
    if nf == 0 or nf == len(modes):
        rgb = POSITION_RGB if nf == 0 else FORCE_RGB
        return f"rgb({rgb[0]},{rgb[1]},{rgb[2]})"
    code = sum(1 << i for i, m in enumerate(modes) if m is Mode.FORCE)
    return MIXED[code % len(MIXED)]


#: Words (with units) for the keys a sweep varies, matched whole; ``{i}`` is a finger's or contact's index.
KEY_WORDS = (
    (r"pose\.rotation\.angle_deg", "tilt: rotation angle of the pose [deg]"),
    (r"fingers\[(\d+)\]\.mu", "finger {0} \N{GREEK SMALL LETTER MU}"),
    (r"fingers\[(\d+)\]\.f_max", "finger {0} f_max [N]"),
    (r"finger_defaults\.mu", "finger \N{GREEK SMALL LETTER MU}"),
    (r"finger_defaults\.f_max", "finger f_max [N]"),
    (r"gravity", "gravity g [m/s\N{SUPERSCRIPT TWO}]"),
    (r"environment\.floor\.mu", "floor \N{GREEK SMALL LETTER MU}"),
    (r"environment\.contacts\[(\d+)\]\.mu", "contact {0} \N{GREEK SMALL LETTER MU}"),
    (r"object\.mass", "mass [kg]"),
)


def key_words(key: str) -> str:
    """Return a varied key in words with its unit (``fingers[0].mu`` -> ``finger 0 μ``); others as they are."""
    for pattern, words in KEY_WORDS:
        m = re.fullmatch(pattern, key)
        if m is not None:
            return words.format(*m.groups())
    return key


def x_axis(result: SweepResult) -> tuple[list[float], str]:
    """Return the first varied key when it is a number (the tilt angle, mu, ...), in words, else t."""
    v = result.sweep.vary[0]
    if all(isinstance(x, float) for x in v.values):
        return [float(x) for x in v.values], key_words(v.key)
    return [result.sweep.t(k) for k in range(result.sweep.samples)], "t (along the path, 0 to 1)"


def _z(z: float | None) -> float | None:
    return z if z is not None and math.isfinite(z) else None


def _threshold_traces(go: Any, xs: list[float], thresholds: list[float | None]) -> list[Any]:
    """Return the grey band below each sample's threshold (a zero line and a fill up to the threshold)."""
    floor = go.Scatter(
        x=xs,
        y=[0.0 if t is not None else None for t in thresholds],
        mode="lines",
        line={"width": 0},
        showlegend=False,
        hoverinfo="skip",
    )
    band = go.Scatter(
        x=xs,
        y=thresholds,
        mode="lines",
        fill="tonexty",
        fillcolor="rgba(150,150,150,0.25)",
        line={"width": 1, "color": "rgba(120,120,120,0.8)"},
        name="below threshold",
    )
    return [floor, band]


def _combination_traces(go: Any, result: SweepResult, xs: list[float]) -> list[Any]:
    """One line per admissible combination over the samples, and the per-sample best as markers."""
    combos: dict[tuple[Mode, ...], list[float | None]] = {}
    for k, s in enumerate(result.samples):
        for a in s.admissible:
            combos.setdefault(a.modes, [None] * len(xs))[k] = _z(a.stability)
    traces = []
    for j, (modes, ys) in enumerate(combos.items()):
        dash = DASHES[(j // len(MIXED)) % len(DASHES)]
        line = {"color": mode_color(modes), "width": 2, "dash": dash}
        traces.append(go.Scatter(x=xs, y=ys, mode="lines", name=mode_label(modes), line=line))
    best = [_z(s.best.stability) for s in result.samples]
    marker = {"size": 5, "color": "black", "symbol": "circle-open"}
    traces.append(go.Scatter(x=xs, y=best, mode="markers", name="per-sample best", marker=marker))
    return traces


def _schedule_traces(go: Any, result: SweepResult, xs: list[float], sched: list[float | None]) -> list[Any]:
    """Return the scheduled z as a thick line, and a cross at every mode switch."""
    traces = [
        go.Scatter(
            x=xs,
            y=sched,
            mode="lines",
            name=f"schedule ({result.switches} switches)",
            line={"color": "rgba(20,20,20,0.45)", "width": 7},
            text=[None if c is None else mode_label(c.modes) for c in result.scheduled],
            hovertemplate="%{text}: z = %{y:.4g}<extra></extra>",
        )
    ]
    sw = result.switch_points()
    if sw:
        labels = []
        for k in sw:
            before, after = result.scheduled[k - 1], result.scheduled[k]
            assert before is not None and after is not None  # a switch joins two scheduled samples
            labels.append(f"{mode_label(before.modes)} -> {mode_label(after.modes)}")
        traces.append(
            go.Scatter(
                x=[xs[k] for k in sw],
                y=[sched[k] for k in sw],
                mode="markers",
                name="switch",
                marker={"size": 13, "symbol": "x", "color": "crimson", "line": {"width": 1}},
                text=labels,
                hovertemplate="%{text}<extra></extra>",
            )
        )
    return traces


def _shade_gaps(fig: Any, result: SweepResult, xs: list[float]) -> None:
    """Return a red band over every run of samples without a scheduled combination."""
    half = abs(xs[1] - xs[0]) / 2 if len(xs) > 1 else 0.0
    k = 0
    while k < len(xs):
        if result.scheduled[k] is not None:
            k += 1
            continue
        first = k
        while k + 1 < len(xs) and result.scheduled[k + 1] is None:
            k += 1
        lo, hi = sorted((xs[first], xs[k]))
        fig.add_vrect(x0=lo - half, x1=hi + half, fillcolor="rgba(200,30,45,0.08)", line_width=0)
        k += 1


def figure(result: SweepResult, x: tuple[list[float], str] | None = None) -> Any:
    """Return the plotly figure of a solved sweep; ``x``: the x values (one per sample) and axis title to use."""
    import plotly.graph_objects as go

    xs, xlabel = x_axis(result) if x is None else x
    if len(xs) != len(result.samples):
        raise ValueError(f"x: one value per sample ({len(result.samples)}), got {len(xs)}")
    fig = go.Figure()
    sched = [None if c is None else _z(c.stability) for c in result.scheduled]
    # drawing order: the threshold band, the schedule under the combinations, then the switches
    threshold, schedule = _threshold_traces(go, xs, list(result.thresholds)), _schedule_traces(go, result, xs, sched)
    for trace in [*threshold, schedule[0], *_combination_traces(go, result, xs), *schedule[1:]]:
        fig.add_trace(trace)
    _shade_gaps(fig, result, xs)
    title = result.sweep.name or "sweep"
    fig.update_layout(
        title=f"{title}: {result.status}, {result.switches} switches (per-sample best: {result.best_switches})",
        xaxis_title=xlabel,
        yaxis_title="stability z",
        template="plotly_white",
        legend={"orientation": "v"},
        margin={"l": 60, "r": 20, "t": 60, "b": 50},
    )
    return fig


def write(result: SweepResult, path: str | os.PathLike[str]) -> Path:
    """Write the plot: ``.html`` (plotly.js embedded) or ``.png`` (kaleido; BROWSER_PATH defaults to Chromium)."""
    fig = figure(result)
    fig.update_layout(width=900, height=500)
    return save(fig, path)


def save(fig: Any, path: str | os.PathLike[str], scale: float = 1.5) -> Path:
    """Write a plotly figure: ``.html`` (plotly.js embedded) or ``.png``.

    A PNG goes through kaleido at ``scale`` (BROWSER_PATH defaults to Chromium); another suffix is a
    ValueError.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".html":
        fig.write_html(str(p), include_plotlyjs=True, full_html=True)
    elif suffix == ".png":
        if "BROWSER_PATH" not in os.environ and Path(CHROMIUM).exists():
            os.environ["BROWSER_PATH"] = CHROMIUM
        fig.write_image(str(p), format="png", scale=scale)
    else:
        raise ValueError(f"--plot: the file must end in .html or .png, got {p.name!r}")
    return p
