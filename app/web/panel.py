"""The control panel of one browser: every GUI handle is created here, in ``Panel.__init__``.

The panel shows the plan (status, stability, modes and commanded forces,
the table of combinations, solve time), the parameters of the scenario, and
the file buttons.  Wiring the handles to actions is the session's job
(``app.server``); ``Panel.sync`` writes a solved scenario back into the
inputs, ``Panel.show`` writes the results.
"""

from __future__ import annotations

import html
import math
import threading
import time
from typing import Any

import viser

from app.state.planner_state import (
    MAX_FINGERS,
    MIN_FINGERS,
    MOTION_KINDS,
    FloorEdge,
    MotionView,
    Solved,
    no_stable_reason,
)
from app.web import view as V
from app.web.help import HELP_MARKDOWN, page_extras_html
from app.web.messages import MessageLog
from solver import Mode, PlanStatus
from solver.mechanics.contacts import ContactState

MOTION_LABELS = {
    "slide": "slide along the floor",
    "tumble": "tumble about an edge",
    "still": "stay still",
    "custom": "custom twist",
}
LABEL_TO_MOTION = {v: k for k, v in MOTION_LABELS.items()}
SHAPES = ("box", "pyramid", "mesh")
SENSES = ("+ (a → b)", "− (b → a)")
NO_EDGE = "(no edge: fewer than two contacts)"
#: Rows of the combinations table per page (the best one is always shown first, above the page).
ROWS_PER_PAGE = 16
#: Seconds after its last keystroke during which the program does not write into a field (the user may
#: still be typing: a refused intermediate value must not be replaced under the cursor, "1" -> "6" + "2").
TYPING_GRACE = 2.0
COMBO_FILTERS = ("admissible", "all", "internal force", "pruned")
#: Buttons of the top row (their labels are what the page's Ctrl+Z / Ctrl+Shift+Z keys look for).
TOOLS = ("Undo", "Redo", "Help")


def fmt_z(z: float | None) -> str:
    """Stability with 4 significant digits."""
    if z is None:
        return "–"
    if z == math.inf:
        return "unbounded"
    return f"{z:.4g}"


def fmt_num(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "–"
    return f"{x:.{digits}g}"


def fmt_point(p: Any) -> str:
    return "(" + ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in p) + ")"


def _chip(color: V.Color, shape: str = "circle") -> str:
    radius = "50%" if shape == "circle" else "2px"
    return (f'<span style="display:inline-block;width:0.8em;height:0.8em;border-radius:{radius};'
            f'background:{V.hex_color(color)};vertical-align:-0.08em;margin-right:0.3em"></span>')


_TABLE = 'style="width:100%;border-collapse:collapse;font-size:0.82em;margin-top:0.3em"'
_TH = 'style="text-align:left;border-bottom:1px solid #ccd;padding:2px 4px;font-weight:600"'
_TD = 'style="padding:2px 4px;border-bottom:1px solid #eef"'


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
    if not plan.stable:
        parts.append(f'<div style="color:#a02;margin-top:0.3em" data-testid="reason">'
                     f"{html.escape(no_stable_reason(plan))}</div>")
    parts.append(f"<table {_TABLE}><tr><th {_TH}>finger</th><th {_TH}>mode</th><th {_TH}>f_com / f_max [N]</th>"
                 f"<th {_TH}>point</th></tr>")
    for i, f in enumerate(plan.model.fingers):
        mode = plan.best.modes[i] if plan.stable else None
        color = V.UNSTABLE_COLOR if mode is None else (V.FORCE_COLOR if mode is Mode.FORCE else V.POSITION_COLOR)
        mode_text = "–" if mode is None else mode.value
        fc = plan.best.f_com[i] if plan.stable else None
        force = f"{fc:.3f} / {f.f_max:g}" if fc is not None else f"– / {f.f_max:g}"
        parts.append(
            f"<tr><td {_TD}>{_chip(color)}{i}</td>"
            f'<td {_TD}><span data-testid="mode-{i}">{mode_text}</span></td>'
            f'<td {_TD}><span data-testid="fcom-{i}">{force}</span></td>'
            f'<td {_TD}><span data-testid="point-{i}">{fmt_point(f.point)}</span></td></tr>'
        )
    parts.append("</table>")
    if plan.equivalent:
        eq = "; ".join("/".join(m.value for m in e.modes) for e in plan.equivalent)
        parts.append(f'<div style="font-size:0.82em;color:#556;margin-top:0.2em">equivalent: {html.escape(eq)}</div>')
    counts = {s: sum(c.state is s for c in plan.model.env) for s in ContactState}
    env = ", ".join(f"{counts[s]} {s.value}" for s in ContactState if counts[s])
    st = plan.stats
    parts.append(
        f'<div style="font-size:0.8em;color:#556;margin-top:0.35em">environment contacts: {env or "none"}<br>'
        f'<span data-testid="solve-time">solve {st.seconds * 1e3:.1f} ms</span> '
        f"(problems decided: {st.lp8_solved} × (8), {st.lp5_solved} × (5); load + plan {solved.seconds * 1e3:.1f} ms)"
        f"{'<br>' + html.escape(note) if note else ''}</div></div>"
    )
    return "".join(parts)


def _combo_row(solved: Solved, k: int) -> str:
    plan = solved.plan
    c = plan.combinations[k]
    modes = " ".join(
        f'<span style="color:{V.hex_color(V.FORCE_COLOR if m is Mode.FORCE else V.POSITION_COLOR)};'
        f'font-weight:600">{"F" if m is Mode.FORCE else "P"}</span>' for m in c.modes) or "–"
    if c.pruned is not None:
        note = f"pruned (superset of #{c.pruned})"
    elif c.lp5_status is not None and c.lp5_status.value != "optimal":
        note = f"(5) {c.lp5_status.value}"
    else:
        note = ", ".join(f"{f:.3g}" for f in c.f_com if f is not None)
    best = k == plan.best_index
    style = ' style="background:#eef6ee;font-weight:600" data-testid="best-row"' if best else ""
    return (f"<tr{style}><td {_TD}>{k}{' ★' if best else ''}</td><td {_TD}>{modes}</td>"
            f"<td {_TD}>{'yes' if c.internal_force else 'no'}</td><td {_TD}>{fmt_z(c.stability)}</td>"
            f"<td {_TD}>{html.escape(note)}</td></tr>")


def combo_rows(solved: Solved, which: str = "admissible") -> list[int]:
    """Indices of the combinations the filter ``which`` (one of ``COMBO_FILTERS``) shows, best z first."""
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
    return max(1, math.ceil(n_rows / ROWS_PER_PAGE))


def combinations_html(solved: Solved, which: str = "admissible", page: int = 1) -> str:
    """The combinations table: the best one first, then one page of those ``which`` selects (best z first)."""
    plan = solved.plan
    rows = combo_rows(solved, which)
    pages = page_count(len(rows))
    page = min(max(int(page), 1), pages)
    shown = rows[(page - 1) * ROWS_PER_PAGE: page * ROWS_PER_PAGE]
    best = plan.best_index if plan.combinations and plan.best_index is not None else None
    out = [f'<table {_TABLE} data-testid="combinations" data-rows="{len(rows)}" data-page="{page}" '
           f'data-pages="{pages}">'
           f"<tr><th {_TH}>#</th><th {_TH}>modes</th><th {_TH}>internal force</th><th {_TH}>z</th>"
           f"<th {_TH}>f_com / note</th></tr>"]
    if best is not None and 0 <= best < len(plan.combinations):
        out.append(_combo_row(solved, best))
    out += [_combo_row(solved, k) for k in shown if k != best]
    out.append("</table>")
    out.append(f'<div style="font-size:0.75em;color:#667;margin-top:0.2em">{len(plan.combinations)} combinations, '
               f"{len(rows)} {html.escape(which)} (page {page} of {pages}). P position, F force; ★ best, always "
               "shown first. Internal force: problem (8) — two position fingers could squeeze the object. "
               "Pruned: adds force fingers to an admissible combination, so it cannot be better.</div>")
    return "".join(out)


def legend_html() -> str:
    items = [
        (_chip(V.POSITION_COLOR), "fingertip, <b>position</b>-controlled"),
        (_chip(V.FORCE_COLOR), "fingertip, <b>force</b>-controlled; the thick arrow is f_com, "
                               "the grey bar behind it f_max"),
        (_chip(V.UNSTABLE_COLOR), "fingertip, <b>no stable combination</b>"),
        (_chip(V.STATIC_COLOR, "square"), "static contact: friction cone"),
        (_chip(V.SLIDING_COLOR, "square"), "sliding contact: its single cone edge c′"),
        (_chip(V.DROPPED_COLOR), "dropped contact (separates)"),
        (_chip(V.NOMINAL_COLOR, "square"), "nominal contact forces on the object"),
        (_chip(V.MOTION_COLOR, "square"), "desired motion (arrow: translation; line + arc: rotation axis)"),
        (_chip(V.GRAVITY_COLOR, "square"), "gravity at the centre of mass (black dot)"),
    ]
    body = "".join(f'<div style="margin:1px 0">{c}{t}</div>' for c, t in items)
    return (f'<div style="font-size:0.8em;line-height:1.3">{body}<div style="color:#667;margin-top:0.3em">'
            "Drag a fingertip sphere to slide it over the surface; it stays on its face and crosses an edge "
            "where the pointer leaves the face. The plan is re-solved as you drag. Cones and force arrows "
            "act on the object.</div></div>")


class Panel:
    """All GUI handles of one browser."""

    def __init__(self, gui: viser.GuiApi, presets: list[str], initial_preset: str) -> None:
        self.gui = gui
        #: inputs the browser has just changed, whose callbacks have not run yet (id -> count): ``sync``
        #: leaves them alone, or a re-solve finishing meanwhile would overwrite the user's new value
        #: before the callback reads it
        self.held: dict[int, int] = {}
        self._held_lock = threading.Lock()
        #: id -> time.monotonic() of the input's last keystroke (see ``TYPING_GRACE``)
        self.typed_at: dict[int, float] = {}
        self.presets = list(presets)
        #: the user chose "custom twist": keep showing its inputs even while the twist is a plain slide
        self.custom_motion = False
        self.messages = MessageLog()
        self._last: Solved | None = None
        self._lock = threading.RLock()
        self.title = gui.add_markdown(title_markdown(initial_preset))
        gui.add_html(page_extras_html())
        self.tools = gui.add_button_group("Edit", TOOLS, hint="Ctrl+Z / Ctrl+Shift+Z undo and redo")
        options = self.presets + ([initial_preset] if initial_preset not in self.presets else [])
        self.preset = gui.add_dropdown("Preset", options, initial_value=initial_preset,
                                       hint="the paper's examples (assets/scenarios)")
        with gui.add_folder("Plan", expand_by_default=True):
            self.results = gui.add_html("<i>solving…</i>")

        tabs = self.tabs = gui.add_tab_group()
        with tabs.add_tab("Object"):
            self.shape = gui.add_dropdown("Shape", SHAPES, initial_value="box")
            self.box = gui.add_vector3("Box a, b, c [m]", (2.0, 2.0, 1.0), min=(1e-3, 1e-3, 1e-3), step=0.05)
            self.pyramid_base = gui.add_vector2("Base a, b [m]", (2.0, 2.0), min=(1e-3, 1e-3), step=0.05,
                                                visible=False)
            self.pyramid_height = gui.add_number("Height h [m]", 2.0, min=1e-3, step=0.05, visible=False)
            self.mesh_info = gui.add_markdown("", visible=False)
            self.upload_mesh = gui.add_upload_button("Upload mesh (STL, OBJ, PLY)", icon=viser.Icon.UPLOAD,
                                                     mime_type=".stl,.obj,.ply")
            self.mass = gui.add_number("Mass [kg]", 1.0, min=1e-6, step=0.1)
            self.tilt_axis = gui.add_vector3("Tilt axis", (0.0, 1.0, 0.0), step=0.1,
                                             hint="rotation of the object relative to the world")
            self.tilt_angle = gui.add_slider("Tilt angle [deg]", min=-180.0, max=180.0, step=0.5, initial_value=0.0)
        with tabs.add_tab("Motion"):
            self.motion = gui.add_dropdown("Motion", [MOTION_LABELS[k] for k in MOTION_KINDS],
                                           initial_value=MOTION_LABELS["slide"])
            self.slide = gui.add_vector3("Direction (world)", (-1.0, 0.0, 0.0), step=0.1,
                                         hint="velocity of the object, world frame [m/s]; only its direction matters")
            self.edge = gui.add_dropdown("Edge", [NO_EDGE], visible=False,
                                         hint="edges of the floor contacts, object frame")
            self.sense = gui.add_dropdown("Sense", SENSES, visible=False,
                                          hint="rotation about the edge, right-handed along a → b or b → a")
            self.linear = gui.add_vector3("Linear [m/s]", (0.0, 0.0, 0.0), step=0.1, visible=False,
                                          hint="object frame")
            self.angular = gui.add_vector3("Angular [rad/s]", (0.0, 0.0, 0.0), step=0.1, visible=False,
                                           hint="object frame")
            self.about = gui.add_vector3("About point [m]", (0.0, 0.0, 0.0), step=0.05, visible=False,
                                         hint="object frame")
        with tabs.add_tab("Friction"):
            self.env_mu = gui.add_number("Environment μ", 0.2, min=0.0, step=0.05)
            self.finger_mu = gui.add_number("Finger μ", 0.5, min=0.0, step=0.05, hint="applies to every finger")
            self.f_max = gui.add_number("Finger f_max [N]", 10.0, min=1e-3, step=0.5,
                                        hint="upper limit of each finger's normal force")
            # a number box, not a slider: viser's slider box clamps and mangles a number typed into it
            self.cone_edges = gui.add_number("Cone edges s", 6, min=3, max=128, step=1,
                                             hint="edges of each polyhedral friction cone (3 to 128)")
            self.gravity = gui.add_number("Gravity g [m/s²]", 9.8, min=0.0, step=0.1)
        with tabs.add_tab("Fingers"):
            self.add_finger = gui.add_button("Add finger", icon=viser.Icon.PLUS,
                                             hint=f"{MIN_FINGERS} to {MAX_FINGERS} fingers")
            self.finger = gui.add_dropdown("Finger", ["0", "1"], initial_value="0")
            # step 0.001: the input shows 3 decimals, as the plan table does
            self.finger_point = gui.add_vector3("Point (object frame)", (0.0, 0.0, 0.0), step=0.001,
                                                hint="type a point on the surface, or drag the sphere")
            self.remove_finger = gui.add_button("Remove selected finger", icon=viser.Icon.TRASH, color="red")
        with tabs.add_tab("Files"):
            self.export_plan = gui.add_button("Export plan", icon=viser.Icon.DOWNLOAD,
                                              hint="downloads NAME.plan.json (graspless-plan/1)")
            self.save_scenario = gui.add_button("Save scenario", icon=viser.Icon.DEVICE_FLOPPY,
                                                hint="downloads NAME.json as edited (graspless-scenario/1)")
            self.upload_scenario = gui.add_upload_button("Upload scenario (JSON)", icon=viser.Icon.UPLOAD,
                                                         mime_type=".json,application/json")
            self.reset_view = gui.add_button("Reset view", icon=viser.Icon.FOCUS_CENTERED)
        self._add_lower_folders(gui)

    def _add_lower_folders(self, gui: viser.GuiApi) -> None:
        """The combinations table (filtered, paginated), the message log, the legend; and the top row."""
        with gui.add_folder("Combinations", expand_by_default=True):
            self.combo_filter = gui.add_dropdown("Show", COMBO_FILTERS, initial_value=COMBO_FILTERS[0],
                                                 hint="which combinations the table lists (the best is always first)")
            self.combo_page = gui.add_number("Page", 1, min=1, step=1)
            self.combinations = gui.add_html("")
        with gui.add_folder("Messages", expand_by_default=False):
            self.message_log = gui.add_html(self.messages.html())
        with gui.add_folder("Legend", expand_by_default=False):
            gui.add_html(legend_html())
        self.combo_filter.on_update(self._table_changed)
        self.combo_page.on_update(self._table_changed)
        self.tools.on_click(self._tool)
        #: what the Undo / Redo buttons do (set by the session)
        self.on_undo: Any = None
        self.on_redo: Any = None
        self.help_modals = 0
        #: the question on screen: its "yes" (tests press it with ``pending_confirm()``)
        self.pending_confirm: Any = None

    # ---- the top row: undo, redo, help

    def _tool(self, event: Any) -> None:
        if getattr(event, "client", None) is None:
            return
        value = self.tools.value
        if value == "Help":
            self.open_help()
        elif value == "Undo" and self.on_undo is not None:
            self.on_undo()
        elif value == "Redo" and self.on_redo is not None:
            self.on_redo()

    def open_help(self) -> None:
        with self.gui.add_modal("Help") as modal:
            self.gui.add_markdown(HELP_MARKDOWN)
            self.gui.add_html(legend_html())
            self.gui.add_button("Close").on_click(lambda _: modal.close())
        self.help_modals += 1

    def confirm(self, title: str, text: str, ok: str, on_ok: Any) -> None:
        """A modal asking ``text``; ``on_ok()`` runs (on a thread) if the user presses ``ok``."""
        with self.gui.add_modal(title) as modal:
            self.gui.add_markdown(text)
            yes = self.gui.add_button(ok, color="red")
            no = self.gui.add_button("Cancel")

            def accept(_: Any = None) -> None:
                self.pending_confirm = None
                modal.close()
                on_ok()

            def cancel(_: Any = None) -> None:
                self.pending_confirm = None
                modal.close()

            yes.on_click(accept)
            no.on_click(cancel)
        self.pending_confirm = accept

    # ---- messages

    def log_message(self, title: str, body: str, color: str) -> None:
        self.messages.add(title, body, color)
        self.message_log.content = self.messages.html()

    # ---- the combinations table

    def _table_changed(self, event: Any) -> None:
        if getattr(event, "client", None) is None:
            return
        with self._lock:
            if self._last is not None:
                self._show_table(self._last)

    def _show_table(self, solved: Solved) -> None:
        which = self.combo_filter.value if self.combo_filter.value in COMBO_FILTERS else COMBO_FILTERS[0]
        rows = combo_rows(solved, which)
        pages = page_count(len(rows))
        try:
            page = int(self.combo_page.value)
        except (TypeError, ValueError, OverflowError):
            page = 1
        page = min(max(page, 1), pages)
        if self.combo_page.max != pages:
            self.combo_page.max = pages
        if self.combo_page.value != page:
            put(self.combo_page, page)
        self.combinations.content = combinations_html(solved, which, page)

    # ---- writing results

    def show(self, solved: Solved, note: str = "") -> None:
        with self._lock:
            new_plan = self._last is None or self._last.plan is not solved.plan
            self._last = solved
            self.results.content = results_html(solved, note)
            if new_plan:
                self._show_table(solved)
        self.title.content = title_markdown(solved.scenario.name or solved.name, solved.uploaded_mesh)

    def set_preset_label(self, label: str) -> None:
        opts = self.presets + ([label] if label not in self.presets else [])
        if tuple(self.preset.options) != tuple(opts):
            self.preset.options = opts
        self.put(self.preset, label)

    # ---- inputs in flight

    def hold(self, handle: Any) -> None:
        with self._held_lock:
            self.held[id(handle)] = self.held.get(id(handle), 0) + 1

    def release(self, handle: Any) -> None:
        with self._held_lock:
            n = self.held.get(id(handle), 0) - 1
            if n > 0:
                self.held[id(handle)] = n
            else:
                self.held.pop(id(handle), None)

    def typing(self, handle: Any) -> None:
        """The browser changed ``handle`` just now (a keystroke)."""
        with self._held_lock:
            self.typed_at[id(handle)] = time.monotonic()

    def forget_typing(self) -> None:
        """The program takes over every field (undo, redo, a load; an Enter in the test harness)."""
        with self._held_lock:
            self.typed_at.clear()

    def put(self, handle: Any, value: Any) -> None:
        """``put``, unless the browser's own new value of ``handle`` is still waiting for its callback,
        or the user typed into it less than ``TYPING_GRACE`` s ago."""
        with self._held_lock:
            t = self.typed_at.get(id(handle))
            busy = id(handle) in self.held or (t is not None and time.monotonic() - t < TYPING_GRACE)
        if not busy:
            put(handle, value)

    # ---- writing parameters

    def sync(self, solved: Solved, edges: list[FloorEdge], motion: MotionView, selected: int) -> None:
        """Write the solved scenario's parameters into the inputs (fires no actions: client is None)."""
        d = solved.data
        sc = solved.scenario
        shape = d["object"]["shape"]
        kind = "box" if "box" in shape else "pyramid" if "pyramid" in shape else "mesh"
        self.put(self.shape, kind)
        self.box.visible = kind == "box"
        self.pyramid_base.visible = self.pyramid_height.visible = kind == "pyramid"
        self.mesh_info.visible = kind == "mesh"
        if kind == "box":
            self.put(self.box, tuple(float(v) for v in shape["box"]))
        elif kind == "pyramid":
            self.put(self.pyramid_base, tuple(float(v) for v in shape["pyramid"]["base"]))
            self.put(self.pyramid_height, float(shape["pyramid"]["height"]))
        else:
            src = shape.get("mesh") or "vertices/faces in the scenario"
            self.mesh_info.content = (f"mesh: `{src}`, {len(sc.body.faces)} triangles, "
                                      f"extent {sc.body.extent:.3g} m")
        self.put(self.mass, float(sc.body.mass))
        rot = d.get("pose", {}).get("rotation", {})
        self.put(self.tilt_axis, tuple(float(v) for v in rot.get("axis", (0.0, 1.0, 0.0))))
        self.put(self.tilt_angle, float(max(-180.0, min(180.0, rot.get("angle_deg", 0.0)))))

        self.put(self.motion, MOTION_LABELS["custom" if self.custom_motion else motion.kind])
        self.put(self.slide, motion.slide_world)
        labels = [e.label for e in edges] or [NO_EDGE]
        if tuple(self.edge.options) != tuple(labels):
            self.edge.options = labels
        self.put(self.edge, labels[motion.edge] if 0 <= motion.edge < len(labels) else labels[0])
        self.put(self.sense, SENSES[0] if motion.sense >= 0 else SENSES[1])
        self.put(self.linear, motion.linear)
        self.put(self.angular, motion.angular)
        self.put(self.about, motion.about)
        self.show_motion_inputs("custom" if self.custom_motion else motion.kind)

        env = d["environment"]
        mu_env = env["floor"]["mu"] if "floor" in env else (env["contacts"][0]["mu"] if env.get("contacts") else 0.0)
        self.put(self.env_mu, float(mu_env))
        fd = d.get("finger_defaults", {})
        self.put(self.finger_mu, float(fd.get("mu", 0.5)))
        self.put(self.f_max, float(fd.get("f_max", 10.0)))
        self.put(self.cone_edges, int(sc.model.cone_edges))
        self.put(self.gravity, float(sc.gravity))

        n = sc.n
        opts = [str(i) for i in range(n)] or ["0"]
        if tuple(self.finger.options) != tuple(opts):
            self.finger.options = opts
        sel = min(max(selected, 0), max(n - 1, 0))
        self.put(self.finger, str(sel))
        if n:
            self.put(self.finger_point, tuple(round(float(v), 6) for v in sc.fingers[sel].point))
        self.add_finger.disabled = n >= MAX_FINGERS
        self.remove_finger.disabled = n <= MIN_FINGERS

    def show_motion_inputs(self, kind: str) -> None:
        self.slide.visible = kind == "slide"
        self.edge.visible = self.sense.visible = kind == "tumble"
        self.linear.visible = self.angular.visible = self.about.visible = kind == "custom"


def title_markdown(name: str, uploaded_mesh: tuple[str, int] | None = None) -> str:
    """The panel's title: the planner and the scenario on screen (and the mesh uploaded into it)."""
    shown = name.replace("*", "").replace("_", " ").replace("`", "")[:80]
    mesh = f" · mesh `{uploaded_mesh[0][:60]}`" if uploaded_mesh else ""
    return f"**graspless** — {shown}{mesh}"


def put(handle: Any, value: Any) -> None:
    """Set a GUI input's value from the program (its callbacks see ``event.client is None``)."""
    handle.value = value
