"""The Map folder's faces: "Faces allowed" limits the map and Place, "Name faces" labels the faces, and a
fingertip on the face lying on the floor is drawn unreachable.  In-process, with a fake browser
(tests/browser/test_map.py: the labels and the cross in a real Chromium)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from app.web.face_choice import face_centres, parse_faces
from app.web.plan_html import results_html
from app.web.request import Request
from solver import ScenarioError
from tests.app_harness import PINCH, connect, fire, on_screen, running_planner
from tests.helpers import wait_until

FLOOR_FACE = 2  # ex1-pinch's face on the floor


def test_faces_typed_are_read_or_refused_in_words() -> None:
    assert parse_faces("all", 6) is None and parse_faces("  ", 6) is None
    assert parse_faces("5, 0;3 3", 6) == (0, 3, 5)
    with pytest.raises(ScenarioError, match="Faces allowed: face 9 does not exist: the object has faces 0 to 5"):
        parse_faces("1, 9", 6)
    with pytest.raises(ScenarioError, match="Faces allowed: 'all' or face numbers"):
        parse_faces("top", 6)
    with pytest.raises(ScenarioError, match="Faces allowed"):
        parse_faces("-1", 6)


def test_map_and_place_keep_to_the_faces_allowed_and_never_the_floor() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer: Any = s.map_layer
        fire(s, layer.samples, 50)
        fire(s, s.faces.text, "2, 3, 4")
        assert s.faces.allowed == (2, 3, 4)
        fire(s, layer.show, True)
        wait_until(lambda: layer.maps_drawn >= 1, 120, "the map")
        assert set(layer.map.surface.face.tolist()) == {3, 4}  # face 2 lies on the floor: never offered
        # another choice: the map follows it
        fire(s, s.faces.text, "1")
        wait_until(lambda: layer.maps_drawn >= 2, 120, "the map of face 1")
        assert set(layer.map.surface.face.tolist()) == {1}
        # a face that does not exist: refused in words, the field shows the faces in use again
        fire(s, s.faces.text, "12")
        refused = "Faces allowed: face 12 does not exist: the object has faces 0 to 5"
        assert s.notifications[-1] == ("Faces allowed", refused)
        assert s.faces.allowed == (1,) and s.faces.text.value == "1"
        fire(s, s.faces.text, "1, 3, 4")
        places: Any = s.placements
        fire(s, places.budget, 30)
        fire(s, places.place)
        wait_until(lambda: places.placement is not None, 120, "the placements")
        assert places.placement.placements
        assert all(set(p.faces) <= {1, 3, 4} for p in places.placement.placements)


def test_faces_are_named_and_a_finger_under_the_box_is_drawn_unreachable() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        fire(s, s.faces.names, True)
        texts = [h.text for h in s.faces.labels]
        assert texts == ["face 0", "face 1", "face 2 (on the floor)", "face 3", "face 4", "face 5"]
        assert [h.name for h in s.faces.labels][FLOOR_FACE] == f"/object/faces/{FLOOR_FACE}/label"
        centres, _ = face_centres(on_screen(s).scenario.body)
        assert np.allclose(centres[FLOOR_FACE], [0.0, 0.0, -0.5])
        fire(s, s.faces.names, False)
        assert s.faces.labels == []
        # finger 0 moved under the box: the plan stands, the finger is marked unreachable
        assert "/object/fingers/0/unreachable" not in s.view.retained.nodes
        s.state.move_finger(0, np.array([0.3, 0.2, -0.5]), np.array([0.0, 0.0, 1.0]))
        s.request(Request("edit"))
        assert s.wait_idle(60)
        wait_until(lambda: bool(on_screen(s).plan.unreachable), 60, "the moved finger on screen")
        solved = on_screen(s)
        assert [u.finger for u in solved.plan.unreachable] == [0]
        assert 'data-testid="unreachable-0"' in results_html(solved)
        assert "finger 0 unreachable: on face 2" in results_html(solved)
        assert "/object/fingers/0/unreachable" in s.view.retained.nodes
        assert "unreachable" in s.view.retained.nodes["/object/fingers/0/label"].values["text"]
