"""The control panel of one browser: every GUI handle of the planner's panel is created here.

``Panel`` only creates the handles, in the order the page shows them: the
title, the Undo / Redo / Help buttons, the preset menu, the plan, the tabs of
parameters (Object, Motion, Friction, Fingers, Files), the combinations table,
the message log and the legend.  What the handles do is the action table's
(``app.web.actions``); what they show is written by ``app.web.panel_writer``.
"""

from __future__ import annotations

import viser

from app.state.motion import MOTION_KINDS
from app.state.scenario_edits import MAX_FINGERS, MIN_FINGERS
from app.web.fields import keep_typed
from app.web.help import page_extras_html
from app.web.messages import log_html
from app.web.plan_html import COMBO_FILTERS, legend_html, title_markdown
from app.web.viser_adapter import element_id

MOTION_LABELS = {
    "slide": "slide along the floor",
    "tumble": "tumble about an edge",
    "still": "stay still",
    "custom": "custom twist",
}
LABEL_TO_MOTION = {v: k for k, v in MOTION_LABELS.items()}
SHAPES = ("box", "pyramid", "mesh")
SENSES = ("+ (a \N{RIGHTWARDS ARROW} b)", "\N{MINUS SIGN} (b \N{RIGHTWARDS ARROW} a)")
NO_EDGE = "(no edge: fewer than two contacts)"
#: Buttons at the top (their labels are what the page's Ctrl+Z / Ctrl+Shift+Z keys look for).
TOOLS = ("Undo", "Redo", "Help")


class Panel:
    """All GUI handles of one browser's planner panel."""

    def __init__(self, gui: viser.GuiApi, presets: list[str], initial_preset: str) -> None:
        self.gui = gui
        #: the preset menu's entries (assets/scenarios), before any "uploaded: ..." entry
        self.presets = list(presets)
        self.title = gui.add_markdown(title_markdown(initial_preset))
        extras = gui.add_html("")
        # buttons of their own, not a button group: a group cannot grey out one of its buttons, and Undo and
        # Redo are greyed out while there is nothing to undo or redo (``PanelWriter.show_history``); the
        # page's style puts the three on one row
        self.undo = gui.add_button(
            TOOLS[0], icon=viser.Icon.ARROW_BACK_UP, disabled=True, hint="Ctrl+Z: take back the last edit"
        )
        self.redo = gui.add_button(
            TOOLS[1], icon=viser.Icon.ARROW_FORWARD_UP, disabled=True, hint="Ctrl+Shift+Z or Ctrl+Y"
        )
        self.help = gui.add_button(TOOLS[2], icon=viser.Icon.HELP)
        ids = [element_id(b) for b in (self.undo, self.redo, self.help)]
        extras.content = page_extras_html(tuple(i for i in ids if i is not None) if None not in ids else ())
        options = self.presets + ([initial_preset] if initial_preset not in self.presets else [])
        self.preset = gui.add_dropdown(
            "Preset", options, initial_value=initial_preset, hint="the paper's examples (assets/scenarios)"
        )
        with gui.add_folder("Plan", expand_by_default=True):
            self.results = gui.add_html("<i>solving…</i>")
        self.tabs = gui.add_tab_group()
        with self.tabs.add_tab("Object"):
            self._object_tab(gui)
        with self.tabs.add_tab("Motion"):
            self._motion_tab(gui)
        with self.tabs.add_tab("Friction"):
            self._friction_tab(gui)
        with self.tabs.add_tab("Fingers"):
            self._fingers_tab(gui)
        with self.tabs.add_tab("Files"):
            self._files_tab(gui)
        self._lower_folders(gui)
        # the boxes keep what is typed; the limits are checked, in words, when a value is applied
        keep_typed(
            self.box,
            self.pyramid_base,
            self.pyramid_height,
            self.mass,
            self.tilt_axis,
            self.slide,
            self.linear,
            self.angular,
            self.about,
            self.env_mu,
            self.finger_mu,
            self.f_max,
            self.cone_edges,
            self.gravity,
            self.finger_point,
        )

    def _object_tab(self, gui: viser.GuiApi) -> None:
        self.shape = gui.add_dropdown("Shape", SHAPES, initial_value="box")
        self.box = gui.add_vector3("Box a, b, c [m]", (2.0, 2.0, 1.0), step=0.05)
        self.pyramid_base = gui.add_vector2("Base a, b [m]", (2.0, 2.0), step=0.05, visible=False)
        self.pyramid_height = gui.add_number("Height h [m]", 2.0, step=0.05, visible=False)
        self.mesh_info = gui.add_markdown("", visible=False)
        self.upload_mesh = gui.add_upload_button(
            "Upload mesh (STL, OBJ, PLY)", icon=viser.Icon.UPLOAD, mime_type=".stl,.obj,.ply"
        )
        self.mass = gui.add_number("Mass [kg]", 1.0, step=0.1)
        self.tilt_axis = gui.add_vector3(
            "Tilt axis", (0.0, 1.0, 0.0), step=0.1, hint="rotation of the object relative to the world"
        )
        self.tilt_angle = gui.add_slider("Tilt angle [deg]", min=-180.0, max=180.0, step=0.5, initial_value=0.0)

    def _motion_tab(self, gui: viser.GuiApi) -> None:
        self.motion = gui.add_dropdown(
            "Motion", [MOTION_LABELS[k] for k in MOTION_KINDS], initial_value=MOTION_LABELS["slide"]
        )
        self.slide = gui.add_vector3(
            "Direction (world)",
            (-1.0, 0.0, 0.0),
            step=0.1,
            hint="velocity of the object, world frame [m/s]; only its direction matters",
        )
        self.edge = gui.add_dropdown("Edge", [NO_EDGE], visible=False, hint="edges of the floor contacts, object frame")
        self.sense = gui.add_dropdown(
            "Sense",
            SENSES,
            visible=False,
            hint="rotation about the edge, right-handed along a \N{RIGHTWARDS ARROW} b or b \N{RIGHTWARDS ARROW} a",
        )
        self.linear = gui.add_vector3("Linear [m/s]", (0.0, 0.0, 0.0), step=0.1, visible=False, hint="object frame")
        self.angular = gui.add_vector3("Angular [rad/s]", (0.0, 0.0, 0.0), step=0.1, visible=False, hint="object frame")
        self.about = gui.add_vector3("About point [m]", (0.0, 0.0, 0.0), step=0.05, visible=False, hint="object frame")

    def _friction_tab(self, gui: viser.GuiApi) -> None:
        self.env_mu = gui.add_number("Environment \N{GREEK SMALL LETTER MU}", 0.2, step=0.05)
        self.finger_mu = gui.add_number(
            "Finger \N{GREEK SMALL LETTER MU}", 0.5, step=0.05, hint="applies to every finger"
        )
        self.f_max = gui.add_number(
            "Finger f_max [N]", 10.0, step=0.5, hint="upper limit of each finger's normal force"
        )
        # a number box, not a slider: viser's slider box clamps and mangles a number typed into it
        self.cone_edges = gui.add_number(
            "Cone edges s", 6, step=1, hint="edges of each polyhedral friction cone (3 to 128)"
        )
        self.gravity = gui.add_number("Gravity g [m/s²]", 9.8, step=0.1)

    def _fingers_tab(self, gui: viser.GuiApi) -> None:
        self.add_finger = gui.add_button(
            "Add finger", icon=viser.Icon.PLUS, hint=f"{MIN_FINGERS} to {MAX_FINGERS} fingers"
        )
        self.finger = gui.add_dropdown("Finger", ["0", "1"], initial_value="0")
        # step 0.001: the input shows 3 decimals, as the plan table does
        self.finger_point = gui.add_vector3(
            "Point [m] (object frame)",
            (0.0, 0.0, 0.0),
            step=0.001,
            hint="type a point on the surface, or drag the sphere",
        )
        self.remove_finger = gui.add_button("Remove selected finger", icon=viser.Icon.TRASH, color="red")

    def _files_tab(self, gui: viser.GuiApi) -> None:
        self.export_plan = gui.add_button(
            "Export plan", icon=viser.Icon.DOWNLOAD, hint="downloads NAME.plan.json (graspless-plan/1)"
        )
        self.save_scenario = gui.add_button(
            "Save scenario", icon=viser.Icon.DEVICE_FLOPPY, hint="downloads NAME.json as edited (graspless-scenario/1)"
        )
        self.upload_scenario = gui.add_upload_button(
            "Upload scenario (JSON)", icon=viser.Icon.UPLOAD, mime_type=".json,application/json"
        )
        self.reset_view = gui.add_button("Reset view", icon=viser.Icon.FOCUS_CENTERED)

    def _lower_folders(self, gui: viser.GuiApi) -> None:
        """Add the combinations table (filtered, paginated), the message log, the legend."""
        with gui.add_folder("Combinations", expand_by_default=True):
            self.combo_filter = gui.add_dropdown(
                "Show",
                COMBO_FILTERS,
                initial_value=COMBO_FILTERS[0],
                hint="which combinations the table lists (the best is always first)",
            )
            self.combo_page = gui.add_number("Page", 1, min=1, step=1)
            self.combinations = gui.add_html("")
        with gui.add_folder("Messages", expand_by_default=False):
            self.message_log = gui.add_html(log_html([]))
        with gui.add_folder("Legend", expand_by_default=False):
            gui.add_html(legend_html())


__all__ = ["LABEL_TO_MOTION", "MOTION_LABELS", "NO_EDGE", "SENSES", "SHAPES", "TOOLS", "Panel"]
