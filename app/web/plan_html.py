"""What the panel shows of a plan, as HTML: the results, the table of combinations, the legend, the title.

Pure functions of frozen results (``Solved``); ``app.web.panel_writer`` puts
them into the panel's handles.  The ``data-testid`` attributes are what the
browser tests read.
"""

from __future__ import annotations

import html
import math
from typing import Any

from app.state.solving import Solved, no_stable_reason
from app.web import view as V
from solver import Mode, PlanStatus
from solver.mechanics.contacts import ContactState

#: Rows of the combinations table per page (the best one is always shown first, above the page).
ROWS_PER_PAGE = 16
#: The table's filters (the panel's "Show" menu).
COMBO_FILTERS = ("admissible", "all", "internal force", "pruned")
#: What the panel shows for "no value" (an en dash), and the times sign.
DASH = "\N{EN DASH}"
TIMES = "\N{MULTIPLICATION SIGN}"


def fmt_z(z: float | None) -> str:
    """Stability with 4 significant digits."""
    if z is None:
        return DASH
    if z == math.inf:
        return "unbounded"
    return f"{z + 0.0:.4g}"  # + 0.0: a z of -0.0 reads 0, not -0


def fmt_point(p: Any) -> str:
    """Return ``(x, y, z)`` with 3 decimals."""
    return "(" + ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in p) + ")"


def _chip(color: V.Color, shape: str = "circle") -> str:
    radius = "50%" if shape == "circle" else "2px"
    return (
        f'<span style="display:inline-block;width:0.8em;height:0.8em;border-radius:{radius};'
        f'background:{V.hex_color(color)};vertical-align:-0.08em;margin-right:0.3em"></span>'
    )


_TABLE = 'style="width:100%;border-collapse:collapse;font-size:0.82em;margin-top:0.3em"'
_TH = 'style="text-align:left;border-bottom:1px solid #ccd;padding:2px 4px;font-weight:600"'
_TD = 'style="padding:2px 4px;border-bottom:1px solid #eef"'
#: The plan's cells and lines never wrap: the box keeps its height while a drag changes the numbers.
_ONE_LINE = "white-space:nowrap;overflow:hidden;text-overflow:ellipsis"
_TDN = 'style="padding:2px 4px;border-bottom:1px solid #eef;white-space:nowrap"'
#: Lines the plan keeps for why there is no stable mode (or, for a stable plan, its equivalent combinations),
#: whether or not there is anything to say: the box, and the tabs below it, do not jump when a plan loses
#: its stable mode in the middle of a drag.  A longer reason is cut (its whole text is the tooltip).
DETAIL_LINES = 3
_DETAIL = (
    f"font-size:0.82em;line-height:1.35;height:{DETAIL_LINES * 1.35:g}em;margin-top:0.2em;overflow:hidden;"
    f"display:-webkit-box;-webkit-box-orient:vertical;-webkit-line-clamp:{DETAIL_LINES}"
)


def results_html(solved: Solved, note: str = "") -> str:
    """Status, stability, per-finger modes/forces, contacts and timing of a solved scenario."""
    plan = solved.plan
    if plan.status is PlanStatus.STABLE:
        badge, bg = "stable", "#2ca02c"
    elif plan.status is PlanStatus.TIME_LIMIT:
        badge, bg = "time limit", "#d69e00"
    else:
        badge, bg = "no stable mode", V.hex_color(V.UNSTABLE_COLOR)
    name = html.escape(solved.scenario.name or solved.name)
    parts = [
        '<div style="font-size:0.9em;line-height:1.35">',
        f'<div style="color:#556;margin-bottom:0.25em" data-testid="scenario-name">{name}</div>',
        '<div style="display:flex;align-items:baseline;gap:0.6em">',
        f'<span data-testid="status" data-status="{plan.status.value}" style="background:{bg};color:white;'
        f'border-radius:4px;padding:1px 7px;font-weight:600">{badge}</span>',
        f'<span>stability z = <b data-testid="stability" style="font-size:1.25em">{fmt_z(plan.best.stability)}</b>'
        "</span></div>",
    ]
    parts.append(_detail_html(solved))
    parts.append(
        f"<table {_TABLE}><tr><th {_TH}>finger</th><th {_TH}>mode</th><th {_TH}>f_com / f_max [N]</th>"
        f"<th {_TH}>point [m]</th></tr>"
    )
    for i, f in enumerate(plan.model.fingers):
        mode = plan.best.modes[i] if plan.stable else None
        color = V.UNSTABLE_COLOR if mode is None else (V.FORCE_COLOR if mode is Mode.FORCE else V.POSITION_COLOR)
        mode_text = DASH if mode is None else mode.value
        fc = plan.best.f_com[i] if plan.stable else None
        force = f"{fc:.3f} / {f.f_max:g}" if fc is not None else f"{DASH} / {f.f_max:g}"
        parts.append(
            f"<tr><td {_TDN}>{_chip(color)}{i}</td>"
            f'<td {_TDN}><span data-testid="mode-{i}">{mode_text}</span></td>'
            f'<td {_TDN}><span data-testid="fcom-{i}">{force}</span></td>'
            f'<td {_TDN}><span data-testid="point-{i}">{fmt_point(f.point)}</span></td></tr>'
        )
    parts.append("</table>")
    for u in plan.unreachable:  # the plan's numbers stand, but no hand gets a fingertip there
        parts.append(
            f'<div style="color:#a02;font-size:0.85em;margin-top:0.2em" data-testid="unreachable-{u.finger}">'
            f"{TIMES} finger {u.finger} unreachable: {html.escape(u.reason)}</div>"
        )
    parts.append(_footer_html(solved, note))
    return "".join(parts)


def _detail_html(solved: Solved) -> str:
    """Return the plan's ``DETAIL_LINES`` lines: why it has no stable mode, its equivalent combinations, or blank."""
    plan = solved.plan
    if not plan.stable:
        text = no_stable_reason(plan)
        inner = f'<span style="color:#a02" data-testid="reason">{html.escape(text)}</span>'
    elif plan.equivalent:
        text = "equivalent: " + "; ".join("/".join(m.value for m in e.modes) for e in plan.equivalent)
        inner = f'<span style="color:#556">{html.escape(text)}</span>'
    else:
        text = inner = ""
    return f'<div data-testid="plan-detail" title="{html.escape(text)}" style="{_DETAIL}">{inner}</div>'


def _footer_html(solved: Solved, note: str) -> str:
    """Return the plan's last three lines, one line each whatever they say (the note's line also when empty)."""
    plan = solved.plan
    counts = {s: sum(c.state is s for c in plan.model.env) for s in ContactState}
    env = ", ".join(f"{counts[s]} {s.value}" for s in ContactState if counts[s])
    st = plan.stats
    solve = (
        f'<span data-testid="solve-time">solve {st.seconds * 1e3:.1f} ms</span> '
        f"(problems decided: {st.lp8_solved} {TIMES} (8), {st.lp5_solved} {TIMES} (5); "
        f"load + plan {solved.seconds * 1e3:.1f} ms)"
    )
    lines = [f"environment contacts: {env or 'none'}", solve, html.escape(note) if note else "&nbsp;"]
    rows = "".join(f'<div style="{_ONE_LINE}">{line}</div>' for line in lines)
    return f'<div style="font-size:0.8em;color:#556;margin-top:0.35em" title="{html.escape(note)}">{rows}</div></div>'


def _combo_row(solved: Solved, k: int) -> str:
    plan = solved.plan
    c = plan.combinations[k]
    modes = (
        " ".join(
            f'<span style="color:{V.hex_color(V.FORCE_COLOR if m is Mode.FORCE else V.POSITION_COLOR)};'
            f'font-weight:600">{"F" if m is Mode.FORCE else "P"}</span>'
            for m in c.modes
        )
        or DASH
    )
    if c.pruned is not None:
        note = f"pruned (superset of #{c.pruned})"
    elif c.lp5_status is not None and c.lp5_status.value != "optimal":
        note = f"(5) {c.lp5_status.value}"
    else:
        note = ", ".join(f"{f:.3g}" for f in c.f_com if f is not None)
    best = k == plan.best_index
    style = ' style="background:#eef6ee;font-weight:600" data-testid="best-row"' if best else ""
    return (
        f"<tr{style}><td {_TD}>{k}{' ★' if best else ''}</td><td {_TD}>{modes}</td>"
        f"<td {_TD}>{'yes' if c.internal_force else 'no'}</td><td {_TD}>{fmt_z(c.stability)}</td>"
        f"<td {_TD}>{html.escape(note)}</td></tr>"
    )


def combo_rows(solved: Solved, which: str = "admissible") -> list[int]:
    """Return the indices of the combinations the filter ``which`` (``COMBO_FILTERS``) shows, best z first."""
    combos = solved.plan.combinations
    if which == "internal force":
        keep = [k for k, c in enumerate(combos) if c.internal_force]
    elif which == "pruned":
        keep = [k for k, c in enumerate(combos) if c.pruned is not None]
    elif which == "admissible":
        keep = [k for k, c in enumerate(combos) if not c.internal_force and c.pruned is None]
    else:
        keep = list(range(len(combos)))

    def order(k: int) -> tuple[float, int]:
        z = combos[k].stability
        return (-(z if z is not None else -math.inf), k)

    return sorted(keep, key=order)


def page_count(n_rows: int) -> int:
    """Return the pages of a table of ``n_rows`` rows (at least 1)."""
    return max(1, math.ceil(n_rows / ROWS_PER_PAGE))


def combinations_html(solved: Solved, which: str = "admissible", page: int = 1) -> str:
    """Write the combinations table: the best one first, then one page of those ``which`` selects."""
    plan = solved.plan
    rows = combo_rows(solved, which)
    pages = page_count(len(rows))
    page = min(max(int(page), 1), pages)
    shown = rows[(page - 1) * ROWS_PER_PAGE : page * ROWS_PER_PAGE]
    best = plan.best_index if plan.combinations and plan.best_index is not None else None
    out = [
        f'<table {_TABLE} data-testid="combinations" data-rows="{len(rows)}" data-page="{page}" '
        f'data-pages="{pages}">'
        f"<tr><th {_TH}>#</th><th {_TH}>modes</th><th {_TH}>internal force</th><th {_TH}>z</th>"
        f"<th {_TH}>f_com / note</th></tr>"
    ]
    if best is not None and 0 <= best < len(plan.combinations):
        out.append(_combo_row(solved, best))
    out += [_combo_row(solved, k) for k in shown if k != best]
    out.append("</table>")
    out.append(
        f'<div style="font-size:0.75em;color:#667;margin-top:0.2em">{len(plan.combinations)} combinations, '
        f"{len(rows)} {html.escape(which)} (page {page} of {pages}). P position, F force; ★ best, always "
        "shown first. Internal force: problem (8) — two position fingers could squeeze the object. "
        "Pruned: adds force fingers to an admissible combination, so it cannot be better.</div>"
    )
    return "".join(out)


def legend_html() -> str:
    """Return the legend of the scene's colours."""
    items = [
        (_chip(V.POSITION_COLOR), "fingertip, <b>position</b>-controlled"),
        (
            _chip(V.FORCE_COLOR),
            "fingertip, <b>force</b>-controlled; the thick arrow is f_com, the grey bar behind it f_max",
        ),
        (_chip(V.UNSTABLE_COLOR), "fingertip, <b>no stable combination</b>"),
        (f"<b>{TIMES}</b> ", "fingertip no hand can reach (on a face lying against the environment)"),
        (_chip(V.PREVIEW_COLOR), "previewed placement (Map folder): where the fingers would go"),
        (_chip(V.STATIC_COLOR, "square"), "static contact: friction cone"),
        (_chip(V.SLIDING_COLOR, "square"), "sliding contact: its single cone edge c\N{PRIME}"),
        (_chip(V.DROPPED_COLOR), "dropped contact (separates)"),
        (_chip(V.NOMINAL_COLOR, "square"), "nominal contact forces on the object"),
        (_chip(V.MOTION_COLOR, "square"), "desired motion (arrow: translation; line + arc: rotation axis)"),
        (_chip(V.GRAVITY_COLOR, "square"), "gravity at the centre of mass (black dot)"),
    ]
    body = "".join(f'<div style="margin:1px 0">{c}{t}</div>' for c, t in items)
    return (
        f'<div style="font-size:0.8em;line-height:1.3">{body}<div style="color:#667;margin-top:0.3em">'
        "Drag a fingertip sphere to slide it over the surface; it stays on its face and crosses an edge "
        "where the pointer leaves the face. The plan is re-solved as you drag. Cones and force arrows "
        "act on the object.</div></div>"
    )


def title_markdown(name: str, uploaded_mesh: tuple[str, int] | None = None) -> str:
    """Return the panel's title: the planner and the scenario on screen (and the mesh uploaded into it)."""
    shown = name.replace("*", "").replace("_", " ").replace("`", "")[:80]
    mesh = f" · mesh `{uploaded_mesh[0][:60]}`" if uploaded_mesh else ""
    return f"**graspless** — {shown}{mesh}"
