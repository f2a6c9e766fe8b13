"""The panel's actions of one browser: which handle does what (``Actions.wire``, the action table).

Each action reads its handle's value, parses it (``app.web.inputs``: the
error names the scenario key) and applies one edit of ``PlannerState``; the
session solves the new version (``app.web.wiring``).  An error becomes a
notification and the panel goes back to the state on screen.
"""

from __future__ import annotations

import functools
from typing import Any, Protocol

import numpy as np

from app.state.fingertips import surface_normal_hint
from app.state.planner_state import PlannerState
from app.web import fields
from app.web.camera import reset_view
from app.web.dialogs import Dialogs
from app.web.hosts import BrowserHost, HasAnalysis, HasUi
from app.web.in_flight import put
from app.web.inputs import number, numbers
from app.web.panel import LABEL_TO_MOTION, SENSES, SHAPES, Panel
from app.web.panel_writer import PanelWriter
from app.web.presets import Presets
from app.web.request import Request
from app.web.wiring import Wiring
from solver import ScenarioError
from solver.io.known_keys import skipped_keys_text
from solver.mechanics.geometry import MAX_COORDINATE


class ActionsHost(BrowserHost, HasUi, HasAnalysis, Protocol):
    """What the panel's actions use of their browser's session."""


class Actions:
    """What the panel's handles of one browser do (the table is ``wire``)."""

    def __init__(
        self, host: ActionsHost, panel: Panel, wiring: Wiring, writer: PanelWriter, presets: Presets, dialogs: Dialogs
    ) -> None:
        self.host = host
        self.panel = panel
        self.wiring = wiring
        self.writer = writer
        self.presets = presets
        self.dialogs = dialogs
        self._last_mesh: tuple[str, bytes] | None = None  # the last mesh uploaded (for Shape -> mesh)

    @property
    def state(self) -> PlannerState:
        """The browser's scenario being edited."""
        return self.host.state

    def wire(self) -> None:
        """Connect every panel handle to its action: the parse of its value, then the state's edit."""
        p, w, st = self.panel, self.wiring, self.state
        w.click(p.undo, lambda: self.presets.undo())
        w.click(p.redo, lambda: self.presets.undo(redo=True))
        w.click(p.help, self.dialogs.open_help)
        w.pick(p.preset, self.presets.choose)
        w.pick(p.shape, self._choose_shape)
        w.on(p.box, lambda: st.set_shape({"box": list(fields.BOX.check_all(p.box.value, 3))}))
        w.on(p.pyramid_base, self._set_pyramid)
        w.on(p.pyramid_height, self._set_pyramid)
        w.on(p.mass, lambda: st.set_mass(fields.MASS.check(p.mass.value)))
        w.on(p.tilt_axis, self._set_tilt)
        w.on(p.tilt_angle, self._set_tilt)
        for menu in (p.motion, p.edge, p.sense):
            w.pick(menu, functools.partial(self._set_motion, menu))
        for vec in (p.slide, p.linear, p.angular, p.about):
            w.on(vec, functools.partial(self._set_motion, vec))
        w.on(p.env_mu, lambda: st.set_env_mu(fields.ENV_MU.check(p.env_mu.value)))
        w.on(p.finger_mu, lambda: st.set_finger_defaults(mu=fields.FINGER_MU.check(p.finger_mu.value)))
        w.on(p.f_max, lambda: st.set_finger_defaults(f_max=fields.F_MAX.check(p.f_max.value)))
        w.on(p.cone_edges, lambda: st.set_model(cone_edges=int(fields.CONE_EDGES.check(p.cone_edges.value))))
        w.on(p.gravity, lambda: st.set_gravity(fields.GRAVITY.check(p.gravity.value)))
        w.pick(p.finger, self._select_finger)
        w.on(p.finger_point, self._type_finger_point)
        w.click(p.add_finger, self._add_finger)
        w.click(p.remove_finger, self._remove_finger)
        w.click(p.export_plan, lambda: self._download(*self.state.plan_file(self.host.plan_analysis)))
        w.click(p.save_scenario, lambda: self._download(*self.state.scenario_file()))
        w.click(p.reset_view, self._reset_view)
        w.upload(p.upload_scenario, self._upload_scenario)
        w.upload(p.upload_mesh, self._upload_mesh)

    def _choose_shape(self) -> int | None:
        good = self.state.good
        if good is None:
            return None
        kind = self.panel.shape.value
        if kind not in SHAPES:
            raise ScenarioError("object.shape", f"no shape {str(kind)[:60]!r} (choose one of {', '.join(SHAPES)})")
        size = np.ptp(good.scenario.body.vertices, axis=0)
        current = good.data["object"]["shape"]
        if kind == "box" and "box" not in current:
            return self.state.set_shape({"box": [round(float(v), 4) for v in size]})
        if kind == "pyramid" and "pyramid" not in current:
            base = [round(float(size[0]), 4), round(float(size[1]), 4)]
            return self.state.set_shape({"pyramid": {"base": base, "height": round(float(size[2]), 4)}})
        if kind == "mesh" and ("box" in current or "pyramid" in current):
            if self._last_mesh is None:
                raise ScenarioError("object.shape", "upload a mesh file first (STL, OBJ or PLY, button below)")
            return self.state.upload_mesh(*self._last_mesh)
        return None

    def _set_pyramid(self) -> int:
        p = self.panel
        base = list(fields.BASE.check_all(p.pyramid_base.value, 2))
        height = fields.HEIGHT.check(p.pyramid_height.value)
        return self.state.set_shape({"pyramid": {"base": base, "height": height}})

    def _set_tilt(self) -> int:
        p = self.panel
        x, y, z = numbers(p.tilt_axis.value, "pose.rotation.axis", 3)
        return self.state.set_tilt((x, y, z), number(p.tilt_angle.value, "pose.rotation.angle_deg"))

    def _motion_kind(self, source: Any) -> str:
        """Check the Motion tab's values (``source`` changed) and return the chosen kind of motion."""
        p = self.panel
        if source is not None and hasattr(source, "options") and source.value not in source.options:
            raise ScenarioError("motion", f"{str(source.value)[:60]!r} is not one of the menu's options")
        keys = {id(p.slide): "motion.linear", id(p.linear): "motion.linear", id(p.angular): "motion.angular"}
        keys[id(p.about)] = "motion.about"
        if id(source) in keys:  # checked even when hidden (not used by this kind of motion)
            numbers(source.value, keys[id(source)], 3)
        if p.motion.value not in LABEL_TO_MOTION:
            raise ScenarioError("motion", f"no motion {str(p.motion.value)[:60]!r}")
        if p.sense.value not in SENSES:
            raise ScenarioError("motion", f"no sense {str(p.sense.value)[:60]!r}")
        return LABEL_TO_MOTION[p.motion.value]

    def _set_motion(self, source: Any = None) -> int | None:
        p = self.panel
        kind = self._motion_kind(source)
        if source is p.motion:  # a custom twist that happens to be a slide stays "custom twist" on screen
            self.host.ui.custom_motion = kind == "custom"
        self.writer.show_motion_inputs(kind)
        if kind == "slide":
            x, y, z = numbers(p.slide.value, "motion.linear", 3)
            return self.state.set_slide((x, y, z))
        if kind == "still":
            return self.state.set_still()
        if kind == "tumble":
            return self._set_tumble(auto=source is not p.sense)
        return self.state.set_motion(
            np.array(numbers(p.linear.value, "motion.linear", 3)),
            np.array(numbers(p.angular.value, "motion.angular", 3)),
            np.array(numbers(p.about.value, "motion.about", 3)),
        )

    def _set_tumble(self, *, auto: bool) -> int:
        """Tumble about the Edge menu's floor edge; ``auto``: in the sense the solver accepts (a new edge or kind)."""
        p, edges = self.panel, self.host.ui.edges
        labels = [e.label for e in edges]
        if not labels:
            raise ScenarioError(
                "motion",
                "there is no floor edge to tumble about (the object touches the floor at fewer than two points)",
            )
        if p.edge.value not in labels:
            raise ScenarioError("motion", f"no floor edge {str(p.edge.value)[:80]!r}")
        edge = edges[labels.index(p.edge.value)]
        return self.state.set_tumble(edge, 1 if p.sense.value == SENSES[0] else -1, auto=auto)

    def _select_finger(self) -> None:
        value = str(self.panel.finger.value)
        n = len(self.state.data["fingers"])
        if not (value.isdecimal() and len(value) <= 3 and int(value) < n):
            raise ScenarioError("fingers", f"no finger {value[:20]!r} (there are {n})")
        ui = self.host.ui
        ui.selected = int(value)
        good = self.state.good
        if good is not None and ui.selected < good.scenario.n:
            put(self.panel.finger_point, tuple(round(float(v), 6) for v in good.scenario.fingers[ui.selected].point))

    def _type_finger_point(self) -> int:
        i = self.host.ui.selected
        point = np.array(numbers(self.panel.finger_point.value, f"fingers[{i}].point", 3))
        if float(np.max(np.abs(point))) > MAX_COORDINATE:
            raise ScenarioError(f"fingers[{i}].point", f"must be within {MAX_COORDINATE:g} m")
        good = self.state.good
        hint = surface_normal_hint(good.scenario, point) if good is not None else None
        return self.state.move_finger(i, point, None if hint is None else np.asarray(hint))

    def _add_finger(self) -> int:
        v = self.state.add_finger()
        self.host.ui.selected = len(self.state.data["fingers"]) - 1
        return v

    def _remove_finger(self) -> int:
        ui = self.host.ui
        v = self.state.remove_finger(ui.selected)
        ui.selected = max(0, ui.selected - 1)
        return v

    def _download(self, name: str, content: bytes) -> None:
        self.host.client.send_file_download(name, content, save_immediately=True)

    def _reset_view(self) -> None:
        if self.state.good is not None:
            reset_view(self.host.client.camera, self.state.good)

    def _upload_scenario(self) -> Request:
        f = self.panel.upload_scenario.value
        self.state.upload_scenario(str(f.name), bytes(f.content))  # size-checked before parsing
        self.host.ui.selected = 0
        self.host.ui.custom_motion = False
        name = str(f.name)[:80]
        skipped = self.state.skipped_keys
        if skipped:
            body = f"{name!r} opened; {skipped_keys_text(skipped)}"
            self.host.notify("Scenario uploaded, keys skipped", body, "yellow")
        else:
            self.host.notify("Scenario uploaded", f"{name!r} opened", "green")
        return Request("load", camera=True, preset_label=f"uploaded: {self.state.name}")

    def _upload_mesh(self) -> Request:
        f = self.panel.upload_mesh.value
        self.state.upload_mesh(str(f.name), bytes(f.content))  # size-checked before parsing
        self._last_mesh = (str(f.name), bytes(f.content))
        self.host.notify("Mesh uploaded", f"{str(f.name)[:80]!r} is the object now", "green")
        return Request("edit", camera=True)  # frame the new object (it may be far bigger or smaller)


__all__ = ["Actions", "ActionsHost"]
