"""What the Simulate tab shows of a physics check, as HTML: the outcome, the thresholds beside z, the frame.

Pure functions of the frozen ``Simulation`` (and of a played ``Frame``); the
``data-testid`` attributes are what the tests read: ``sim-outcome`` (with
``data-success``), ``sim-study`` (``data-min``, ``data-z``), ``sim-others``,
``sim-frame`` (``data-t``).
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

from app.web import view as V
from app.web.plan_html import DASH, fmt_z
from solver import Mode

if TYPE_CHECKING:  # the physics check's types only: the planner loads solver.sim when a simulation runs
    from app.web.sim_playback import Frame
    from solver import Simulation
    from solver.sim.result import SimRun

_TABLE = 'style="width:100%;border-collapse:collapse;font-size:0.82em;margin-top:0.3em"'
_TH = 'style="text-align:left;border-bottom:1px solid #ccd;padding:2px 4px;font-weight:600"'
_TD = 'style="padding:2px 4px;border-bottom:1px solid #eef"'


def modes_label(run: SimRun) -> str:
    """Return the run's modes and commands: ``F0 force 3.6 N, F1 position``."""
    parts = []
    for i, (m, f) in enumerate(zip(run.modes, run.f_com, strict=True)):
        parts.append(f"F{i} force {f:.3g} N" if m is Mode.FORCE and f is not None else f"F{i} position")
    return ", ".join(parts)


def _short(run: SimRun) -> str:
    return " ".join("F" if m is Mode.FORCE else "P" for m in run.modes)


def _verdict(run: SimRun) -> str:
    ok = run.success
    color = "#2ca02c" if ok else V.hex_color(V.UNSTABLE_COLOR)
    word = "success" if ok else "failed"
    f = run.measures.failure
    why = "" if f is None else f": {html.escape(f.reason)} at t = {f.time:.3g} s"
    return (
        f'<div data-testid="sim-outcome" data-success="{str(ok).lower()}">'
        f'<span style="background:{color};color:white;border-radius:3px;padding:1px 6px;font-weight:600">'
        f"{word}</span>{why}</div>"
    )


def _measures(run: SimRun) -> str:
    m = run.measures
    peaks = ", ".join(f"F{i} {f:.3g} N" for i, f in enumerate(m.peak_finger_force))
    lost = [f"F{i}" for i, x in enumerate(m.lost_contact) if x]
    supports = ", ".join(f"{s.planned} {100 * s.agreement:.0f} %" for s in m.supports)
    return (
        f"pose error: at most {1e3 * m.displacement_max:.3g} mm (hull), {m.angle_max_deg:.3g}°; "
        f"peak normal forces: {peaks}; peak internal force {m.peak_internal_force:.3g} N; "
        f"lost contact: {', '.join(lost) or 'none'}; floor contacts in their planned state: {supports or DASH}"
    )


def _study(run: SimRun) -> str:
    d = run.disturbance
    if d is None:
        return ""
    bracket = DASH if run.bracket is None else f"[{run.bracket[0]:.4g}, {run.bracket[1]:.4g}]"
    capped = sum(d.capped)
    cap_note = f" ({capped} held up to the cap of {d.cap:.3g} N)" if capped else ""
    lim = ""
    if d.limiting_threshold is not None:
        lim = (
            f"<br>in the plan's limiting direction: simulated {d.limiting_threshold:.4g} N, "
            f"model {fmt_z(d.limiting_model)} N"
        )
    model_min = float(min(d.model)) if len(d.model) else float("nan")
    return (
        f'<div data-testid="sim-study" data-min="{d.minimum:.6g}" data-z="{fmt_z(run.stability)}" '
        f'style="margin-top:0.3em">disturbance study, {len(d.thresholds)} directions{cap_note}: '
        f"simulated threshold <b>min {d.minimum:.4g} N</b>, median {d.median:.4g} N "
        f"beside <b>z = {fmt_z(run.stability)}</b> (certified bracket {bracket}; the model's own minimum over "
        f"these directions {model_min:.4g} N){lim}</div>"
    )


def _others(sim: Simulation) -> str:
    others = sim.runs[1:]
    if not others:
        return ""
    rows = "".join(
        f"<tr><td {_TD}>{_short(r)}</td><td {_TD}>{'yes' if r.internal_force else 'no'}</td>"
        f"<td {_TD}>{fmt_z(r.stability)}</td><td {_TD}>{'yes' if r.success else 'no'}</td>"
        f"<td {_TD}>{r.measures.peak_internal_force:.3g}</td></tr>"
        for r in others
    )
    offset = 1e3 * others[0].offset
    return (
        f'<div data-testid="sim-others" style="margin-top:0.3em">every combination again, position fingers '
        f"{offset:.3g} mm off:<table {_TABLE}><tr><th {_TH}>modes</th><th {_TH}>(8) internal force</th>"
        f"<th {_TH}>z</th><th {_TH}>success</th><th {_TH}>peak internal [N]</th></tr>{rows}</table></div>"
    )


def frame_html(frame: Frame) -> str:
    """Return the played frame's line: its time, the pose error, the normal forces."""
    forces = ", ".join(f"F{i} {f:.3g} N" for i, f in enumerate(frame.normal_force))
    return (
        f'<div data-testid="sim-frame" data-t="{frame.time:.4g}" style="margin-top:0.3em;color:#556">'
        f"t = {frame.time:.3g} s: pose error {1e3 * frame.displacement:.3g} mm; normal forces {forces}</div>"
    )


def outcome_html(sim: Simulation) -> str:
    """Return the outcome of ``sim``'s executed run."""
    run = sim.executed
    if run is None:
        return "<i>no run</i>"
    head = (
        f'<div style="font-size:0.85em">{_verdict(run)}'
        f"<div>executed: {html.escape(modes_label(run))} (z = {fmt_z(run.stability)}), "
        f"{sim.seconds:g} s of motion at {1e3 * sim.speed:.3g} mm/s</div>"
        f'<div style="color:#556">{html.escape(_measures(run))}</div>'
    )
    return head + _study(run) + _others(sim) + "</div>"


__all__ = ["frame_html", "modes_label", "outcome_html"]
