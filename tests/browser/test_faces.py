"""The faces named in the scene and a fingertip under the box drawn unreachable, in a real headless Chromium.

The panel's logic runs in process in tests/app/test_face_choice.py; here the page shows it: the Plan box's
line (page text) and the labels (drawn in the 3-D view: the pixels at the top face's label change).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from app.web.face_choice import face_centres
from tests.app_harness import PINCH, on_screen
from tests.browser.conftest import ARTIFACTS
from tests.browser.pages import frames, hide_software_toast, project, text_of
from tests.helpers import wait_until

TOP_FACE = 3


def test_face_labels_and_the_unreachable_finger_show(serve: Any, open_planner: Any, tmp_path: Path) -> None:
    data = json.loads(PINCH.read_text())
    data["fingers"][0] = {"point": [0.3, 0.2, -0.5]}  # on the face lying on the floor
    under = tmp_path / "under.json"
    under.write_text(json.dumps(data))
    page, s = open_planner(serve(under))
    page.wait_for_selector('[data-testid="unreachable-0"]', state="attached")
    assert "finger 0 unreachable: on face 2" in text_of(page, "unreachable-0")
    # the pixels where the top face's label goes, before and after "Name faces" is clicked as a user would
    good = on_screen(s)
    centres, normals = face_centres(good.scenario.body)
    x, y = project(s.client.camera, good.pose.to_world(centres[TOP_FACE] + 0.03 * normals[TOP_FACE]))
    clip = {"x": max(x - 40.0, 0.0), "y": max(y - 15.0, 0.0), "width": 80.0, "height": 30.0}
    hide_software_toast(page)
    frames(page, 2)
    before = page.screenshot(clip=clip)
    page.get_by_text("Map", exact=True).first.dispatch_event("click")
    names = page.get_by_label("Name faces").first
    names.wait_for(state="attached")
    names.dispatch_event("click")
    wait_until(lambda: bool(s.faces.names.value) and len(s.faces.labels) == 6, 60, "the faces named")
    assert [h.text for h in s.faces.labels][2] == "face 2 (on the floor)"

    def label_drawn() -> bool:
        frames(page, 2)
        return bool(page.screenshot(clip=clip) != before)

    wait_until(label_drawn, 60, "the label 'face 3' drawn")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "faces-named.png"))
