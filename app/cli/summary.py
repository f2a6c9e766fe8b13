"""A plain-text summary of a plan for people (the CLI prints it)."""

from __future__ import annotations

import math

from solver import Plan


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "-"
    if x == math.inf:
        return "unbounded"
    text = f"{x:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text  # no "-0.000"


def _point(p: object) -> str:
    return "(" + ", ".join(f"{v:g}" for v in p) + ")"  # type: ignore[attr-defined]


def _analysis_lines(plan: Plan) -> list[str]:
    """Write the plan analysis (``--analyse``) and the objective as text; nothing when absent."""
    out = []
    if plan.objective.kind == "min-force":
        total = sum(f for f in plan.best.f_com if f is not None)
        out.append(
            f"  objective: least commanded force at z >= {plan.objective.min_stability:g}   total {_fmt(total)} N"
        )
    a = plan.analysis
    if a is None:
        return out
    if a.f_com_band is not None:
        for i, band in enumerate(a.f_com_band):
            if band is not None:
                out.append(
                    f"  finger {i} command band (z >= {1 - a.band_fraction:g} z*): {_fmt(band[0])} to {_fmt(band[1])} N"
                )
    if a.bracket is not None:
        b = a.bracket
        out.append(
            f"  true stability in [{_fmt(b.lower, 4)}, {_fmt(b.upper, 4)}]   "
            f"({b.directions} directions, {b.status.value})"
        )
    if a.limiting_disturbance is not None:
        out.append(
            "  limiting disturbance (force N, moment N m): " + ", ".join(_fmt(float(v)) for v in a.limiting_disturbance)
        )
    for i, w in a.witnesses:
        out.append(
            f"  combination #{i} squeezes: environment contacts {list(w.environment)}, fingers {list(w.fingers)}"
        )
    return out


def summary(plan: Plan, label: str = "") -> str:
    """Modes, forces, stability and the table of combinations, as text."""
    lines = []
    title = plan.scenario.name or "(unnamed scenario)"
    lines.append(f"{title}{f'  [{label}]' if label else ''}")
    st = plan.stats
    lines.append(
        f"status: {plan.status.value}   stability z = {_fmt(plan.best.stability, 4)}   "
        f"problems decided: {st.lp8_solved} x (8), {st.lp5_solved} x (5)   {st.seconds * 1e3:.1f} ms"
        f"   search: {'exhaustive' if plan.exhaustive else 'pruned'}"
    )
    lines.append(f"  {'finger':<7}{'point':<24}{'mode':<10}{'f_com [N]':>10}{'f_max [N]':>10}")
    for i, f in enumerate(plan.model.fingers):
        lines.append(
            f"  {i:<7}{_point(f.point):<24}{plan.best.modes[i].value:<10}{_fmt(plan.best.f_com[i]):>10}{f.f_max:>10.3g}"
        )
    for u in plan.unreachable:
        lines.append(f"  finger {u.finger} unreachable: {u.reason} (no fingertip gets under the table)")
    lines.extend(_analysis_lines(plan))
    for e in plan.equivalent:
        lines.append(
            "  equivalent: " + "/".join(m.value for m in e.modes) + "  f_com " + ", ".join(_fmt(f) for f in e.f_com)
        )
    if plan.summary is not None:
        sm = plan.summary
        lines.append(
            f"  {sm.total} combinations: {sm.admissible} admissible ({sm.pruned} pruned), "
            f"{sm.internal_force} with internal force ({sm.internal_force - sm.internal_force_decided} "
            f"by {len(sm.witnesses)} witnesses); {sm.listed} listed (--all-combinations lists every one)"
        )
    lines.append("  combinations:")
    width = 9 * max(1, plan.model.n) + 2
    lines.append(f"    {'#':<4}{'modes':<{width}}{'internal force':<16}{'stability':>10}  f_com / note")
    for i, c in enumerate(plan.combinations):
        modes = "/".join(m.value for m in c.modes) or "(no fingers)"
        note = (
            f"pruned (adds force fingers to #{c.pruned})"
            if c.pruned is not None
            else ", ".join(_fmt(f) for f in c.f_com if f is not None)
        )
        if c.lp5_status is not None and c.lp5_status.value != "optimal":
            note = f"problem (5) {c.lp5_status.value}"
        mark = "*" if i == plan.best_index else " "
        lines.append(
            f"   {mark}{i:<4}{modes:<{width}}{'yes' if c.internal_force else 'no':<16}{_fmt(c.stability):>10}  {note}"
        )
    return "\n".join(lines)
