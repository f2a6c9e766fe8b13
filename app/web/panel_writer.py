"""What one browser's panel shows, written from frozen results: the plan, its table, the scenario's inputs.

``PanelWriter.show`` writes the plan (results, the combinations table, the
title); ``PanelWriter.sync`` writes a solved scenario's parameters back into
the inputs, through ``InputsInFlight.put`` so that an input the user is
changing is left alone.  Values set here reach the callbacks with
``event.client is None``: they start no action.
"""

from __future__ import annotations

import html
import threading
from typing import Any

from app.state.motion import FloorEdge, MotionView
from app.state.scenario_edits import MAX_FINGERS, MIN_FINGERS
from app.state.solving import Solved
from app.web.in_flight import InputsInFlight, put
from app.web.panel import MOTION_LABELS, NO_EDGE, SENSES, Panel
from app.web.plan_html import COMBO_FILTERS, combinations_html, combo_rows, page_count, results_html, title_markdown


def shape_kind(shape: dict[str, Any]) -> str:
    """Return the Shape menu's entry for a scenario's ``object.shape``."""
    return "box" if "box" in shape else "pyramid" if "pyramid" in shape else "mesh"


def caption_html(caption: str) -> str:
    """Return the Plan box's line saying what it shows when that is not the plan being edited ("" for none)."""
    if not caption:
        return ""
    return (
        '<div data-testid="plan-caption" style="font-size:0.85em;background:#fff3bf;border-radius:4px;'
        f'padding:2px 6px;margin-bottom:0.3em">{html.escape(caption)}</div>'
    )


class PanelWriter:
    """Writes the panel of one browser (thread-safe: the table is redrawn from the last plan shown)."""

    def __init__(self, panel: Panel, in_flight: InputsInFlight) -> None:
        self.panel = panel
        self.in_flight = in_flight
        self._last: Solved | None = None
        self._lock = threading.RLock()
        # the table's filter and page only redraw the table (they change no scenario)
        panel.combo_filter.on_update(self._table_changed)
        panel.combo_page.on_update(self._table_changed)

    # ---- the plan

    def show(self, solved: Solved, note: str = "", caption: str = "") -> None:
        """Write the plan of ``solved``: results, the table (for a new plan), the title.

        ``caption``: a line above the results saying what they are when they are not the
        plan of the scenario being edited (a sweep's sample).
        """
        p = self.panel
        with self._lock:
            new_plan = self._last is None or self._last.plan is not solved.plan
            self._last = solved
            p.results.content = caption_html(caption) + results_html(solved, note)
            if new_plan:
                self._show_table(solved)
        p.title.content = title_markdown(solved.scenario.name or solved.name, solved.uploaded_mesh)

    def _table_changed(self, event: Any) -> None:
        if getattr(event, "client", None) is None:
            return
        with self._lock:
            if self._last is not None:
                self._show_table(self._last)

    def _show_table(self, solved: Solved) -> None:
        p = self.panel
        which = p.combo_filter.value if p.combo_filter.value in COMBO_FILTERS else COMBO_FILTERS[0]
        pages = page_count(len(combo_rows(solved, which)))
        try:
            page = int(p.combo_page.value)
        except (TypeError, ValueError, OverflowError):
            page = 1
        page = min(max(page, 1), pages)
        if p.combo_page.max != pages:
            p.combo_page.max = pages
        if p.combo_page.value != page:
            put(p.combo_page, page)
        p.combinations.content = combinations_html(solved, which, page)

    def show_history(self, can_undo: bool, can_redo: bool) -> None:
        """Grey out Undo / Redo when there is nothing to undo / redo."""
        p = self.panel
        if p.undo.disabled == can_undo:
            p.undo.disabled = not can_undo
        if p.redo.disabled == can_redo:
            p.redo.disabled = not can_redo

    def set_preset_label(self, label: str) -> None:
        """Show ``label`` in the preset menu (an "uploaded: NAME" entry is added when needed)."""
        p = self.panel
        opts = p.presets + ([label] if label not in p.presets else [])
        if tuple(p.preset.options) != tuple(opts):
            p.preset.options = opts
        self.in_flight.put(p.preset, label)

    # ---- the inputs

    def sync(self, solved: Solved, edges: list[FloorEdge], motion: MotionView, selected: int, custom: bool) -> None:
        """Write the solved scenario's parameters into the inputs (fires no actions: client is None).

        ``custom``: the Motion menu shows "custom twist" whatever the motion is.
        """
        self._sync_object(solved)
        self._sync_motion(edges, motion, custom)
        self._sync_parameters(solved)
        self._sync_fingers(solved, selected)

    def _sync_object(self, solved: Solved) -> None:
        p, put_ = self.panel, self.in_flight.put
        d, sc = solved.data, solved.scenario
        shape = d["object"]["shape"]
        kind = shape_kind(shape)
        put_(p.shape, kind)
        p.box.visible = kind == "box"
        p.pyramid_base.visible = p.pyramid_height.visible = kind == "pyramid"
        p.mesh_info.visible = kind == "mesh"
        if kind == "box":
            put_(p.box, tuple(float(v) for v in shape["box"]))
        elif kind == "pyramid":
            put_(p.pyramid_base, tuple(float(v) for v in shape["pyramid"]["base"]))
            put_(p.pyramid_height, float(shape["pyramid"]["height"]))
        else:
            src = shape.get("mesh") or "vertices/faces in the scenario"
            p.mesh_info.content = f"mesh: `{src}`, {len(sc.body.faces)} triangles, extent {sc.body.extent:.3g} m"
        put_(p.mass, float(sc.body.mass))
        rot = d.get("pose", {}).get("rotation", {})
        put_(p.tilt_axis, tuple(float(v) for v in rot.get("axis", (0.0, 1.0, 0.0))))
        put_(p.tilt_angle, float(max(-180.0, min(180.0, rot.get("angle_deg", 0.0)))))

    def _sync_motion(self, edges: list[FloorEdge], motion: MotionView, custom: bool) -> None:
        p, put_ = self.panel, self.in_flight.put
        kind = "custom" if custom else motion.kind
        put_(p.motion, MOTION_LABELS[kind])
        put_(p.slide, motion.slide_world)
        labels = [e.label for e in edges] or [NO_EDGE]
        if tuple(p.edge.options) != tuple(labels):
            p.edge.options = labels
        put_(p.edge, labels[motion.edge] if 0 <= motion.edge < len(labels) else labels[0])
        put_(p.sense, SENSES[0] if motion.sense >= 0 else SENSES[1])
        put_(p.linear, motion.linear)
        put_(p.angular, motion.angular)
        put_(p.about, motion.about)
        self.show_motion_inputs(kind)

    def _sync_parameters(self, solved: Solved) -> None:
        p, put_ = self.panel, self.in_flight.put
        d, sc = solved.data, solved.scenario
        env = d["environment"]
        mu_env = env["floor"]["mu"] if "floor" in env else (env["contacts"][0]["mu"] if env.get("contacts") else 0.0)
        put_(p.env_mu, float(mu_env))
        fd = d.get("finger_defaults", {})
        put_(p.finger_mu, float(fd.get("mu", 0.5)))
        put_(p.f_max, float(fd.get("f_max", 10.0)))
        put_(p.cone_edges, int(sc.model.cone_edges))
        put_(p.gravity, float(sc.gravity))

    def _sync_fingers(self, solved: Solved, selected: int) -> None:
        p, put_ = self.panel, self.in_flight.put
        sc = solved.scenario
        n = sc.n
        opts = [str(i) for i in range(n)] or ["0"]
        if tuple(p.finger.options) != tuple(opts):
            p.finger.options = opts
        sel = min(max(selected, 0), max(n - 1, 0))
        put_(p.finger, str(sel))
        if n:
            put_(p.finger_point, tuple(round(float(v), 6) for v in sc.fingers[sel].point))
        p.add_finger.disabled = n >= MAX_FINGERS
        p.remove_finger.disabled = n <= MIN_FINGERS

    def show_motion_inputs(self, kind: str) -> None:
        """Show the Motion tab's inputs of one kind of motion (slide, tumble, still, custom)."""
        p = self.panel
        p.slide.visible = kind == "slide"
        p.edge.visible = p.sense.visible = kind == "tumble"
        p.linear.visible = p.angular.visible = p.about.visible = kind == "custom"


__all__ = ["PanelWriter", "caption_html", "shape_kind"]
