"""The tables, rank correlations and plot of the validation study (``validation_study.py report``).

Reads ``benchmarks/results/validation-VARIANT.jsonl`` and prints the markdown of docs/guide/validation.md's
tables; writes the plot (PNG through plotly and kaleido, Chromium from ``BROWSER_PATH``).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"


def load(variant: str) -> list[dict[str, Any]]:
    path = RESULTS / f"validation-{variant}.jsonl"
    if not path.exists():
        return []
    rows: dict[str, dict[str, Any]] = {}
    for line in path.read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            rows.setdefault(row["name"], row)  # the first run of a scenario (two runs may have raced)
    return list(rows.values())


def spearman(a: list[float], b: list[float]) -> tuple[float, float]:
    """Spearman's rank correlation and its p-value (scipy)."""
    from scipy.stats import spearmanr

    r = spearmanr(a, b)
    return float(r.statistic), float(r.pvalue)


def _f(x: Any, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def scenario_table(rows: list[dict[str, Any]]) -> str:
    head = (
        "| scenario | kind | n | modes | z | bracket | simulated min | median | model min (26) | min / z "
        "| limiting direction: simulated / model | success |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        modes = "".join(m[0].upper() for m in r["modes"])
        br = r["bracket"]
        bracket = "-" if br is None else f"[{_f(br[0])}, {_f(br[1])}]"
        ratio = None if not r["z"] or r["sim_min"] is None else r["sim_min"] / r["z"]
        capped = " (capped)" if r.get("capped") and any(r["capped"]) else ""
        lines.append(
            f"| {r['name']} | {r['kind']} | {r['fingers']} | {modes} | {_f(r['z'])} | {bracket} | "
            f"{_f(r['sim_min'])}{capped} | {_f(r['sim_median'])} | {_f(r['model_min'])} | {_f(ratio, 2)} | "
            f"{_f(r.get('limiting_threshold'))} / {_f(r.get('limiting_model'))} | {'yes' if r['success'] else 'no'} |"
        )
    return head + "\n".join(lines)


def correlations(rows: list[dict[str, Any]]) -> dict[str, tuple[float, float]]:
    ok = [r for r in rows if r["z"] is not None and r["sim_min"] is not None and r["bracket"] is not None]
    sim = [r["sim_min"] for r in ok]
    out = {
        "z": spearman([r["z"] for r in ok], sim),
        "bracket lower": spearman([r["bracket"][0] for r in ok], sim),
        "bracket upper": spearman([r["bracket"][1] for r in ok], sim),
        "model min over the 26 directions": spearman([r["model_min"] for r in ok], sim),
    }
    pairs = [
        (m, s)
        for r in ok
        for m, s, c in zip(r["model_thresholds"], r["thresholds"], r["capped"], strict=True)
        if m is not None and s is not None and not c
    ]
    out["per direction: model vs simulated"] = spearman([p[0] for p in pairs], [p[1] for p in pairs])
    lim = [r for r in ok if r.get("limiting_threshold") is not None]
    if len(lim) > 3:
        out["z vs the simulated threshold in the limiting direction"] = spearman(
            [r["z"] for r in lim], [r["limiting_threshold"] for r in lim]
        )
    return out


def others_table(rows: list[dict[str, Any]]) -> str:
    groups: dict[str, list[dict[str, Any]]] = {"rejected by (8)": [], "admissible": []}
    for r in rows:
        for o in r["others"]:
            groups["rejected by (8)" if o["internal_force"] else "admissible"].append(o | {"best": r})
    head = (
        "| combinations (1 mm offset) | runs | success | followed | peak internal force: median | max "
        "| share at a finger's f_max |\n|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for name, items in groups.items():
        if not items:
            continue
        internal = [o["peak_internal_force"] for o in items if o["peak_internal_force"] is not None]
        at_limit = [
            any(
                f is not None and f >= 0.99 * fm for f, fm in zip(o["peak_finger_force"], _fmax(o["best"]), strict=True)
            )
            for o in items
        ]
        lines.append(
            f"| {name} | {len(items)} | {sum(o['success'] for o in items)} | {sum(o['followed'] for o in items)} | "
            f"{statistics.median(internal):.3g} N | {max(internal):.3g} N | {sum(at_limit) / len(items):.0%} |"
        )
    best = [r["best_internal"] for r in rows if r["best_internal"] is not None]
    lines.append(
        f"| the best, no offset (runs[0]) | {len(rows)} | {sum(r['success'] for r in rows)} | "
        f"{sum(r['followed'] for r in rows)} | {statistics.median(best):.3g} N | {max(best):.3g} N | - |"
    )
    return head + "\n".join(lines)


def _fmax(row: dict[str, Any]) -> list[float]:
    d = row["scenario"]
    default = d.get("finger_defaults", {}).get("f_max", 10.0)
    return [f.get("f_max", default) for f in d["fingers"]]


def sensitivity_table(variants: dict[str, list[dict[str, Any]]]) -> str:
    names = [r["name"] for r in variants["base"] if r["kind"] == "paper"]
    cols = [v for v in ("base", "dt2", "stiff", "elliptic") if variants.get(v)]
    label = {"base": "base", "dt2": "half time step", "stiff": "stiffer contacts", "elliptic": "elliptic cones"}
    head = "| scenario | z | " + " | ".join(f"{label[c]}: min / median" for c in cols) + " |\n"
    head += "|---|---|" + "---|" * len(cols) + "\n"
    by = {v: {r["name"]: r for r in variants[v]} for v in cols}
    lines = []
    for n in names:
        cells = [f"{_f(by[c][n]['sim_min'])} / {_f(by[c][n]['sim_median'])}" if n in by[c] else "-" for c in cols]
        lines.append(f"| {n} | {_f(by['base'][n]['z'])} | " + " | ".join(cells) + " |")
    return head + "\n".join(lines)


def figure(rows: list[dict[str, Any]]) -> Any:
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    fig = make_subplots(
        rows=1,
        cols=2,
        subplot_titles=(
            "z and its bracket vs the simulated minimum",
            "per direction: model vs simulated threshold",
        ),
    )
    kinds = sorted({r["kind"] for r in rows})
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]
    top = 0.0
    for k, kind in enumerate(kinds):
        sel = [r for r in rows if r["kind"] == kind and r["sim_min"] is not None and r["z"] is not None]
        colour = palette[k % len(palette)]
        lo = [r["bracket"][0] if r["bracket"] else r["z"] for r in sel]
        hi = [r["bracket"][1] if r["bracket"] else r["z"] for r in sel]
        z = [r["z"] for r in sel]
        sim = [r["sim_min"] for r in sel]
        top = max([top, *hi, *sim])
        fig.add_trace(
            go.Scatter(x=z, y=sim, mode="markers", name=f"{kind}: z", marker={"color": colour, "size": 8},
                       text=[r["name"] for r in sel]),
            row=1, col=1,
        )  # fmt: skip
        fig.add_trace(
            go.Scatter(
                x=[(a + b) / 2 for a, b in zip(lo, hi, strict=True)], y=sim, mode="markers", showlegend=False,
                marker={"color": colour, "size": 1, "opacity": 0.0},
                error_x={"type": "data", "array": [(b - a) / 2 for a, b in zip(lo, hi, strict=True)], "color": colour},
            ),
            row=1, col=1,
        )  # fmt: skip
        model = [m for r in sel for m, c in zip(r["model_thresholds"], r["capped"], strict=True) if not c]
        simd = [s for r in sel for s, c in zip(r["thresholds"], r["capped"], strict=True) if not c]
        dots = {"color": colour, "size": 4, "opacity": 0.6}
        fig.add_trace(go.Scatter(x=model, y=simd, mode="markers", showlegend=False, marker=dots), row=1, col=2)
    for col, span in ((1, top * 1.05), (2, None)):
        end = span if span else max(max(r["model_thresholds"] + r["thresholds"]) for r in rows if r["thresholds"])
        line = {"color": "#9a9a9a", "dash": "dot"}
        fig.add_trace(go.Scatter(x=[0, end], y=[0, end], mode="lines", line=line, showlegend=False), row=1, col=col)
    fig.update_xaxes(title_text="z (dots) and the bracket on the true stability (bars) [N]", row=1, col=1)
    fig.update_yaxes(title_text="simulated minimum threshold over 26 directions [N]", row=1, col=1)
    fig.update_xaxes(title_text="model threshold [N]", type="log", row=1, col=2)
    fig.update_yaxes(title_text="simulated threshold [N]", type="log", row=1, col=2)
    fig.update_layout(margin={"l": 10, "r": 10, "t": 40, "b": 10}, legend={"font": {"size": 10}})
    return fig


def report(args: argparse.Namespace) -> int:
    variants = {v: load(v) for v in ("base", "dt2", "stiff", "elliptic")}
    rows = variants["base"]
    print(f"## Scenarios ({len(rows)})\n\n{scenario_table(rows)}\n")
    for name, rs in (("pyramidal (base)", rows), ("elliptic", variants["elliptic"])):
        if len(rs) > 3:
            print(f"## Rank correlations, {name}, {len(rs)} scenarios\n")
            for what, (rho, p) in correlations(rs).items():
                print(f"- {what}: Spearman {rho:.3f} (p = {p:.2g})")
            ratio = [r["sim_min"] / r["z"] for r in rs if r["z"] and r["sim_min"] is not None]
            print(f"- simulated min / z: median {np.median(ratio):.2f}, from {min(ratio):.2f} to {max(ratio):.2f}\n")
    print(f"## Other combinations\n\n{others_table(rows)}\n")
    print(f"## Sensitivity\n\n{sensitivity_table(variants)}\n")
    from app.cli.map_plot import write_figure

    if rows:
        write_figure(figure(rows), Path(args.plot))
        print(f"wrote {args.plot}")
    return 0
