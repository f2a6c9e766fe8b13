"""The panel's actions of one browser: which handle does what (``Actions.wire``, the action table).

Each action reads its handle's value, parses it (``app.web.inputs``: the
error names the scenario key) and applies one edit of ``PlannerState``; the
session solves the new version.  An error becomes a notification and the
panel goes back to the state on screen (``resync``).
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from app.state.planner_state import classify_motion, surface_normal_hint
from app.web.inputs import number, numbers, whole
from app.web.panel import LABEL_TO_MOTION, SENSES, SHAPES, TYPING_GRACE, put
from app.web.presets import PresetsAndHistory
from app.web.request import Request
from solver import GrasplessError, ScenarioError
from solver.mechanics.geometry import MAX_COORDINATE

if TYPE_CHECKING:
    from app.web.session import ClientSession

log = logging.getLogger(__name__)


class Actions(PresetsAndHistory):
    """What the panel's handles of one browser do (the table is ``wire``)."""

    def __init__(self, session: ClientSession) -> None:
        self.session = session
        self._last_mesh: tuple[str, bytes] | None = None  # the last mesh uploaded (for Shape -> mesh)

    # the session's parts the actions use (``state`` and ``panel`` come from PresetsAndHistory)
    @property
    def selected(self) -> int:
        return self.session.selected

    @selected.setter
    def selected(self, i: int) -> None:
        self.session.selected = i

    def notify(self, title: str, body: str, color: str = "red") -> None:
        self.session.notify(title, body, color)  # type: ignore[arg-type]

    def request(self, req: Request) -> None:
        self.session.request(req)

    def wire(self) -> None:
        """The action table: every panel handle -> the parse of its value -> the state's edit."""
        p = self.panel
        on = functools.partial(self._on, debounce=True)  # typed values: applied once the typing stops
        pick, click = self._on, self._click  # menus and buttons: applied at once
        pick(p.preset, self._choose_preset)
        pick(p.shape, self._choose_shape)
        on(p.box, lambda: self.state.set_shape({"box": list(numbers(p.box.value, "object.shape.box", 3))}))
        on(p.pyramid_base, self._set_pyramid)
        on(p.pyramid_height, self._set_pyramid)
        on(p.mass, lambda: self.state.set_mass(number(p.mass.value, "object.mass")))
        on(p.tilt_axis, self._set_tilt)
        on(p.tilt_angle, self._set_tilt)
        for menu in (p.motion, p.edge, p.sense):
            pick(menu, functools.partial(self._set_motion, menu))
        for vec in (p.slide, p.linear, p.angular, p.about):
            on(vec, functools.partial(self._set_motion, vec))
        on(p.env_mu, lambda: self.state.set_env_mu(number(p.env_mu.value, "environment.floor.mu")))
        on(p.finger_mu, lambda: self.state.set_finger_defaults(mu=number(p.finger_mu.value, "finger_defaults.mu")))
        on(p.f_max, lambda: self.state.set_finger_defaults(f_max=number(p.f_max.value, "finger_defaults.f_max")))
        on(p.cone_edges, lambda: self.state.set_model(cone_edges=whole(p.cone_edges.value, "model.cone_edges")))
        on(p.gravity, lambda: self.state.set_gravity(number(p.gravity.value, "gravity")))
        pick(p.finger, self._select_finger)
        on(p.finger_point, self._type_finger_point)
        click(p.add_finger, self._add_finger)
        click(p.remove_finger, self._remove_finger)
        click(p.export_plan, self._export_plan)
        click(p.save_scenario, self._save_scenario)
        click(p.reset_view, self._reset_view)
        p.on_undo = lambda: self._safe(self._undo)
        p.on_redo = lambda: self._safe(functools.partial(self._undo, redo=True))
        p.upload_scenario.on_upload(self._guard(self._upload_scenario))
        p.upload_mesh.on_upload(self._guard(self._upload_mesh))

    def _guard(
        self, action: Callable[[], Any], handle: viser.GuiInputHandle[Any] | None = None
    ) -> Callable[[Any], None]:
        def cb(event: Any) -> None:
            if getattr(event, "client", None) is None or self.session.closed:
                return  # set by the program (panel sync), not by the user
            self._safe(action, handle)

        return cb

    def _click(self, handle: viser.GuiButtonHandle, action: Callable[[], Any]) -> None:
        handle.on_click(self._guard(action))

    def _on(self, handle: viser.GuiInputHandle[Any], action: Callable[[], Any], *, debounce: bool = False) -> None:
        if debounce:

            async def typed(event: Any) -> None:
                # On the event loop: hold the input (panel syncs keep off it) until its value is applied.
                if getattr(event, "client", None) is None or self.session.closed:
                    return
                self.panel.hold(handle)
                self.panel.typing(handle)
                if not self.session.inputs.touch(id(handle), lambda: self._safe(action, handle)):
                    self.panel.release(handle)  # held once already, by the value it replaces

            handle.on_update(typed)
            return

        async def hold(event: Any) -> None:
            # On the event loop, right after viser stored the browser's value and before it hands the
            # callback below to a thread: until that callback has read the value, panel syncs keep off.
            if getattr(event, "client", None) is not None and not self.session.closed:
                self.panel.hold(handle)

        handle.on_update(hold)
        handle.on_update(self._guard(action, handle))

    def _safe(self, action: Callable[[], Any], handle: viser.GuiInputHandle[Any] | None = None) -> None:
        """Run a panel action; an edit (returns a version) is solved; errors become notifications."""
        held = handle is not None and id(handle) in self.panel.held
        try:
            out = action()
            if held:
                held = False
                self.panel.release(handle)
            if isinstance(out, Request):
                self.request(out)
            elif isinstance(out, int) and not isinstance(out, bool):
                self.request(Request("edit"))
        except GrasplessError as exc:
            if held:
                held = False
                self.panel.release(handle)
            self.notify("Cannot apply this change", str(exc), "red")
            self.resync()
            self.resync_later()
        except Exception as exc:
            if held:
                held = False
                self.panel.release(handle)
            log.exception("panel action failed")
            self.notify("Something went wrong", f"{type(exc).__name__}: {exc}", "red")
            self.resync()
        finally:
            if held:
                self.panel.release(handle)

    def resync_later(self) -> None:
        """``resync`` once the typing grace is over (a field typed in just now is left alone until then)."""
        loop = self.session.planner.server._event_loop

        def later() -> None:
            if not self.session.closed:
                self.session.planner.pointer_executor.submit(self.resync)

        try:
            loop.call_soon_threadsafe(loop.call_later, TYPING_GRACE + 0.1, later)
        except RuntimeError:  # the server is stopping
            pass

    def resync(self) -> None:
        if self.session.closed:
            return
        good = self.state.good
        if good is None:
            return
        try:
            with self.session.client.atomic():
                self.panel.sync(
                    good,
                    self.session.edges,
                    classify_motion(good.scenario, good.pose, self.session.edges),
                    self.selected,
                )
        except Exception:
            log.exception("panel sync failed")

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
            return self.state.set_shape(
                {
                    "pyramid": {
                        "base": [round(float(size[0]), 4), round(float(size[1]), 4)],
                        "height": round(float(size[2]), 4),
                    }
                }
            )
        if kind == "mesh" and ("box" in current or "pyramid" in current):
            if self._last_mesh is None:
                raise ScenarioError("object.shape", "upload a mesh file first (STL, OBJ or PLY, button below)")
            return self.state.upload_mesh(*self._last_mesh)
        return None

    def _set_pyramid(self) -> int:
        p = self.panel
        return self.state.set_shape(
            {
                "pyramid": {
                    "base": list(numbers(p.pyramid_base.value, "object.shape.pyramid.base", 2)),
                    "height": number(p.pyramid_height.value, "object.shape.pyramid.height"),
                }
            }
        )

    def _set_tilt(self) -> int:
        p = self.panel
        return self.state.set_tilt(
            numbers(p.tilt_axis.value, "pose.rotation.axis", 3),  # type: ignore[arg-type]
            number(p.tilt_angle.value, "pose.rotation.angle_deg"),
        )

    def _set_motion(self, source: Any = None) -> int | None:
        p = self.panel
        if source is not None and hasattr(source, "options") and source.value not in source.options:
            raise ScenarioError("motion", f"{str(source.value)[:60]!r} is not one of the menu's options")
        inputs = {
            id(p.slide): "motion.linear",
            id(p.linear): "motion.linear",
            id(p.angular): "motion.angular",
            id(p.about): "motion.about",
        }
        if id(source) in inputs:  # checked even when hidden (not used by this kind of motion)
            numbers(source.value, inputs[id(source)], 3)
        if p.motion.value not in LABEL_TO_MOTION:
            raise ScenarioError("motion", f"no motion {str(p.motion.value)[:60]!r}")
        if p.sense.value not in SENSES:
            raise ScenarioError("motion", f"no sense {str(p.sense.value)[:60]!r}")
        kind = LABEL_TO_MOTION[p.motion.value]
        if source is p.motion:  # a custom twist that happens to be a slide stays "custom twist" on screen
            p.custom_motion = kind == "custom"
        p.show_motion_inputs(kind)
        if kind == "slide":
            return self.state.set_slide(numbers(p.slide.value, "motion.linear", 3))  # type: ignore[arg-type]
        if kind == "still":
            return self.state.set_still()
        if kind == "tumble":
            labels = [e.label for e in self.session.edges]
            if not labels:
                raise ScenarioError(
                    "motion",
                    "there is no floor edge to tumble about (the object touches the floor at fewer than two points)",
                )
            if p.edge.value not in labels:
                raise ScenarioError("motion", f"no floor edge {str(p.edge.value)[:80]!r}")
            edge = self.session.edges[labels.index(p.edge.value)]
            # a new edge or kind: take the sense the solver accepts; the sense menu itself is obeyed
            return self.state.set_tumble(edge, 1 if p.sense.value == SENSES[0] else -1, auto=source is not p.sense)
        return self.state.set_motion(
            np.array(numbers(p.linear.value, "motion.linear", 3)),
            np.array(numbers(p.angular.value, "motion.angular", 3)),
            np.array(numbers(p.about.value, "motion.about", 3)),
        )

    def _select_finger(self) -> None:
        value = str(self.panel.finger.value)
        n = len(self.state.data["fingers"])
        if not (value.isdecimal() and len(value) <= 3 and int(value) < n):
            raise ScenarioError("fingers", f"no finger {value[:20]!r} (there are {n})")
        self.selected = int(value)
        good = self.state.good
        if good is not None and self.selected < good.scenario.n:
            put(self.panel.finger_point, tuple(round(float(v), 6) for v in good.scenario.fingers[self.selected].point))

    def _type_finger_point(self) -> int:
        point = np.array(numbers(self.panel.finger_point.value, f"fingers[{self.selected}].point", 3))
        if float(np.max(np.abs(point))) > MAX_COORDINATE:
            raise ScenarioError(f"fingers[{self.selected}].point", f"must be within {MAX_COORDINATE:g} m")
        good = self.state.good
        hint = surface_normal_hint(good.scenario, point) if good is not None else None
        return self.state.move_finger(self.selected, point, None if hint is None else np.asarray(hint))

    def _add_finger(self) -> int:
        v = self.state.add_finger()
        self.selected = len(self.state.data["fingers"]) - 1
        return v

    def _remove_finger(self) -> int:
        v = self.state.remove_finger(self.selected)
        self.selected = max(0, self.selected - 1)
        return v

    def _export_plan(self) -> None:
        name, content = self.state.plan_file()
        self.session.client.send_file_download(name, content, save_immediately=True)

    def _save_scenario(self) -> None:
        name, content = self.state.scenario_file()
        self.session.client.send_file_download(name, content, save_immediately=True)

    def _reset_view(self) -> None:
        if self.state.good is not None:
            self.session.view.set_camera(self.state.good)

    def _upload_scenario(self) -> Request:
        f = self.panel.upload_scenario.value
        self.state.upload_scenario(str(f.name), bytes(f.content))  # size-checked before parsing
        self.selected = 0
        self.panel.custom_motion = False
        self.notify("Scenario uploaded", f"{str(f.name)[:80]!r} opened", "green")
        return Request("load", camera=True, preset_label=f"uploaded: {self.state.name}")

    def _upload_mesh(self) -> Request:
        f = self.panel.upload_mesh.value
        self.state.upload_mesh(str(f.name), bytes(f.content))  # size-checked before parsing
        self._last_mesh = (str(f.name), bytes(f.content))
        self.notify("Mesh uploaded", f"{str(f.name)[:80]!r} is the object now", "green")
        return Request("edit", camera=True)  # frame the new object (it may be far bigger or smaller)
