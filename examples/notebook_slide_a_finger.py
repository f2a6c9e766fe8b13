# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Sliding a finger along a face: how the plan changes
#
# A notebook kept as a [jupytext](https://jupytext.readthedocs.io) script: open it in Jupyter
# ("Open as notebook"), or turn it into one with `jupytext --to ipynb notebook_slide_a_finger.py`.
#
# The paper's Example 1 pinch: finger 0 squeezes the sliding cuboid from the face y = 1, finger 1 from
# y = -1.  We slide finger 0 along x, re-solve at every step (warm-started, as the planner does while
# you drag) and plot the stability z and the modes.

# %%
"""Slide finger 0 of the pinch along its face and plot z and the control modes against its position."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import plotly.graph_objects as go

import solver

scenario = solver.load_scenario(solver.preset("ex1-pinch"))
plan = solver.plan(scenario)
plan.status, [m.value for m in plan.best.modes], plan.best.stability  # (the cell's output)

# %% [markdown]
# `with_finger` gives a new scenario with a finger moved (the normal comes from the face); a
# `WarmStart` carries each solve's optimum to the next, similar one.

# %%
xs = np.linspace(-0.9, 0.9, 37)
warm = solver.WarmStart()
rows = []
for x in xs:
    p = solver.plan(scenario.with_finger(0, np.array([x, 1.0, 0.0])), warm=warm)
    modes = "/".join(m.value for m in p.best.modes) if p.stable else "no stable mode"
    rows.append((round(float(x), 3), p.best.stability, modes))

# At the preset's own point the plan is the one above (warm or cold, to rounding); z falls away from
# the middle of the face, and near its edges nothing is stable.
z = {x: zx for x, zx, _ in rows}
middle, left, right = z[0.0], z[-0.5], z[0.5]
assert middle is not None and left is not None and right is not None and plan.best.stability is not None
assert abs(middle - plan.best.stability) < 1e-9
assert left < middle and right < middle
assert z[-0.9] is None and z[0.9] is None
rows[::6]  # (the cell's output)

# %% [markdown]
# Which finger is force-controlled flips with the side of the face finger 0 is on: finger 1 for
# x < 0, finger 0 for x > 0 (at x = 0 both tie, and the search reports F P).

# %%
fig = go.Figure()
for modes in dict.fromkeys(m for _, _, m in rows):
    pts = [(x, zx) for x, zx, m in rows if m == modes and zx is not None]
    if pts:
        fig.add_trace(go.Scatter(x=[p[0] for p in pts], y=[p[1] for p in pts], mode="markers+lines", name=modes))
fig.update_layout(title="ex1-pinch: finger 0 slid along x", xaxis_title="x of finger 0 [m]", yaxis_title="z")
assert {m for x, zx, m in rows if x < 0 and zx is not None} == {"position/force"}
assert {m for x, zx, m in rows if x >= 0 and zx is not None} == {"force/position"}

out = Path(os.environ.get("GRASPLESS_EXAMPLES_OUT") or tempfile.mkdtemp(prefix="graspless-example-"))
out.mkdir(parents=True, exist_ok=True)
fig.write_html(out / "ex1-pinch-slide.html", include_plotlyjs=True)
fig  # noqa: B018 (the cell's output: the chart)
