"""The panel's small things (issue 29, item 7), in-process: what z = 0 reads, Undo / Redo greyed out, the
Objective's selected state, the ghosts' colour, the units of points, the help, an upload error naming its file.

The layout ones (the Plan box keeps its height when a plan loses its stable mode, the world-axes label inside
a 1024 x 700 window) are browser tests: ``tests/browser/test_ui.py``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import viser

import solver
from app.state.analysis_state import AnalysisView, Goal
from app.state.planner_state import PlannerState
from app.state.solving import no_stable_reason
from app.web import fields
from app.web import view as V
from app.web.analysis_view import GOAL_LABELS, bracket_text
from app.web.help import HELP_MARKDOWN
from app.web.placements import GHOST_COLOR
from app.web.plan_html import DETAIL_LINES, fmt_z, legend_html, results_html
from tests.app_harness import PINCH, connect, drag_on_loop, fire, on_screen, running_planner, type_value
from tests.helpers import ROOT

# ---- "z = -0"


def test_a_z_of_minus_zero_reads_0_everywhere():
    assert fmt_z(-0.0) == "0" and fmt_z(0.0) == "0" and fmt_z(-1.5) == "-1.5"
    view = AnalysisView(None, None, None, False, None, Goal())
    assert bracket_text(-0.0, view) == "z = 0"
    combo = SimpleNamespace(internal_force=False, stability=-0.0)
    plan = SimpleNamespace(combinations=[combo], status=solver.PlanStatus.NO_STABLE_MODE)
    reason = no_stable_reason(plan)  # type: ignore[arg-type]
    assert "z = 0 <= 0" in reason and "-0" not in reason


# ---- Undo / Redo greyed out


def test_undo_and_redo_are_greyed_out_while_there_is_nothing_to_undo_or_redo():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        p = s.panel
        assert isinstance(p.undo, viser.GuiButtonHandle) and isinstance(p.redo, viser.GuiButtonHandle)
        assert p.undo.disabled and p.redo.disabled, "a fresh load has nothing to undo or redo"
        fire(s, p.gravity, 9.5)
        assert s.wait_idle(60) and on_screen(s).scenario.gravity == 9.5
        assert not p.undo.disabled and p.redo.disabled
        fire(s, p.undo)
        assert s.wait_idle(60) and on_screen(s).scenario.gravity == 9.8
        assert p.undo.disabled and not p.redo.disabled
        # a value being typed can be taken back (Ctrl+Z in the field clicks Undo): Undo is on meanwhile
        with s.inputs.held():
            type_value(s, p.finger_mu, 0.8)
            assert not p.undo.disabled, "Undo greyed out while a typed value could be taken back"
            fire(s, p.undo)  # the typing is taken back, nothing else
        assert s.wait_idle(60) and on_screen(s).scenario.fingers[0].mu == 0.5
        assert p.undo.disabled and not p.redo.disabled
        fire(s, p.redo)
        assert s.wait_idle(60) and on_screen(s).scenario.gravity == 9.5
        assert not p.undo.disabled and p.redo.disabled
        # a whole drag is one step: greyed out Redo stays so during it, Undo is on after it
        good = on_screen(s)
        drag_on_loop(planner, s, 1, "start", good.pose.to_world(np.array([0.0, -1.0, 0.0])))
        drag_on_loop(planner, s, 1, "update", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        drag_on_loop(planner, s, 1, "end", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        assert s.wait_idle(60)
        assert not p.undo.disabled and p.redo.disabled
        c.close()


# ---- the Objective's selected state


def test_the_objective_shows_which_one_is_in_force():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        goal = s.analysis.panel.goal
        # a menu shows its value (a button group shows none of its buttons as chosen)
        assert isinstance(goal, viser.GuiDropdownHandle)
        assert goal.value == GOAL_LABELS["max-stability"] and tuple(goal.options) == tuple(GOAL_LABELS.values())
        fire(s, goal, GOAL_LABELS["min-force"])
        assert s.wait_idle(60) and on_screen(s).plan.objective.kind == "min-force"
        assert goal.value == GOAL_LABELS["min-force"]
        fire(s, goal, GOAL_LABELS["max-stability"])
        assert s.wait_idle(60) and on_screen(s).plan.objective.kind == "max-stability"
        assert goal.value == GOAL_LABELS["max-stability"]
        c.close()


# ---- the previewed placement's colour


def _distance(a: V.Color, b: V.Color) -> float:
    return math.dist(a, b)


def test_previewed_fingertips_have_a_colour_of_their_own():
    """Not the force mode's orange (nor another colour of the legend): a ghost is no finger's mode."""
    legend = {
        "position": V.POSITION_COLOR,
        "force": V.FORCE_COLOR,
        "no stable combination": V.UNSTABLE_COLOR,
        "static contact": V.STATIC_COLOR,
        "sliding contact": V.SLIDING_COLOR,
        "dropped contact": V.DROPPED_COLOR,
    }
    near = {k: round(_distance(GHOST_COLOR, c)) for k, c in legend.items() if _distance(GHOST_COLOR, c) < 100}
    assert not near, f"the preview ghosts' colour {GHOST_COLOR} is close to {near}"
    assert V.hex_color(GHOST_COLOR) in legend_html(), "the legend does not name the preview's colour"


# ---- units of points


def test_points_are_given_with_their_unit(tmp_path: Path):
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    good = st.solve_now()
    assert "point [m]" in results_html(good)
    assert "[m]" in fields.POINT.label
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        assert "[m]" in s.panel.finger_point.label
        good = on_screen(s)
        drag_on_loop(planner, s, 1, "start", good.pose.to_world(np.array([0.0, -1.0, 0.0])))
        drag_on_loop(planner, s, 1, "update", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        assert s.wait_idle(60)
        assert s.view.retained.nodes["/object/drag_point"].values["text"].endswith(" m")
        drag_on_loop(planner, s, 1, "end", good.pose.to_world(np.array([0.3, -1.0, 0.1])))
        assert s.wait_idle(60)
        c.close()


# ---- the Plan box's fixed lines


def test_the_plan_keeps_its_lines_whether_or_not_there_is_a_stable_mode(tmp_path: Path):
    """The reason of "no stable mode" goes into lines kept for it in every plan (the browser test measures)."""
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    stable = results_html(st.solve_now())
    st.edit(lambda d: d.update(fingers=[{"point": [x, 1, z]} for x in (-0.6, 0.6) for z in (-0.2, 0.2)]))
    bad = st.solve_now()
    assert not bad.plan.stable
    unstable = results_html(bad)
    height = f"height:{DETAIL_LINES * 1.35:g}em"
    for html in (stable, unstable):
        assert html.count('data-testid="plan-detail"') == 1 and height in html
    assert 'data-testid="reason"' in unstable and no_stable_reason(bad.plan) in unstable
    # the note's line is there also without a note
    assert stable.count("white-space:nowrap;overflow:hidden") == unstable.count("white-space:nowrap;overflow:hidden")


# ---- the help


def _words(text: str) -> str:
    return " ".join(text.split())


def test_the_help_names_the_readmes_paper_and_every_part_of_the_planner():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"Maeda & Arai, \*([^*]+)\*", readme)
    assert m is not None, "the README names no paper"
    assert f"*{_words(m.group(1))}*" in _words(HELP_MARKDOWN), "the help names another paper than the README"
    for part in ("Reading the plan", "Sweep", "Map", "limiting disturbance", "Objective"):
        assert part in _words(HELP_MARKDOWN), f"the help does not mention {part}"


# ---- an upload error names the file


@pytest.mark.parametrize(
    ("name", "content"),
    [("notes.txt", b"hello, not JSON"), ("broken.json", b"{nope"), ("list.json", b"[1, 2]")],
)
def test_a_refused_upload_names_the_file(tmp_path: Path, name: str, content: bytes):
    st = PlannerState.from_file(PINCH, upload_dir=tmp_path)
    st.solve_now()
    with pytest.raises(solver.ScenarioError) as exc:
        st.upload_scenario(name, content)
    assert exc.value.key == "file" and repr(name) in str(exc.value), str(exc.value)


def test_the_session_says_which_upload_it_refused():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        fire(s, s.panel.upload_scenario, viser.UploadedFile("holiday.png", b"\x89PNG\r\n\x1a\n"))
        assert s.wait_idle(60)
        title, body = s.notifications[-1]
        assert title == "Cannot apply this change" and "'holiday.png'" in body and "not valid JSON" in body, body
        c.close()
