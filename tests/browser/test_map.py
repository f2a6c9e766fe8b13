"""Show the planner's Map layer in a real headless Chromium and click a disc.

The map is switched on from the panel and drawn on the page: the discs on screen have the colours of
the bar at their z (read from the page's pixels), the bar has its ticks, and a click on a disc moves
the finger there and says the disc's z and modes (the layer's logic, in process:
tests/app/test_map_layer.py).
"""

from __future__ import annotations

from typing import Any

import imageio.v3 as iio
import numpy as np
import pytest

import solver
from app.web.map_layer import disc_colors
from solver.mechanics.faces import faces_of
from tests.app_harness import PINCH, on_screen
from tests.browser.conftest import ARTIFACTS
from tests.browser.pages import frames, hide_software_toast, project
from tests.helpers import wait_until


def test_map_layer_in_a_real_browser(serve: Any, open_planner: Any) -> None:
    """Switch the map on as a user does, see its scale on the page, click the best disc on the top face."""
    planner = serve(PINCH)
    page, s = open_planner(planner)
    layer = s.map_layer
    layer.samples.value = 150  # fewer points: a quicker map
    # the folder's title and the checkbox, clicked as a user would (without waiting for the
    # software-rendered page to settle: dispatch the click / force the check)
    page.get_by_text("Map", exact=True).first.dispatch_event("click")
    show = page.get_by_label("Show map").first
    show.wait_for(state="attached")  # the folder is open
    show.dispatch_event("click")
    wait_until(lambda: bool(layer.show.value), 120, "the map switched on")
    wait_until(lambda: layer.maps_drawn >= 1, 180, "the map drawn")
    page.wait_for_selector("text=points stable")  # the scale, on the page
    hide_software_toast(page)
    frames(page, 3)
    shot = iio.imread(page.screenshot())  # the 3D view before the panel is scrolled
    _discs_have_the_bars_colours(shot, layer, s)
    bar = page.locator(".graspless-colorbar").first
    bar.scroll_into_view_if_needed()
    ticks = page.locator(".graspless-tick").all_inner_texts()
    assert len(ticks) == 5 and all(t.strip() for t in ticks), ticks
    frames(page, 2)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "map-layer.png"))
    # click the best disc the camera sees on the top face (normal +z), away from the fingers
    m, good = layer.map, on_screen(s)
    cam = s.client.camera
    top = [k for k in range(len(m.results)) if m.surface.normal[k][2] > 0.5 and m.results[k].stability is not None]
    assert top, "some stable points on the top face"
    faces = faces_of(m.scenario.body)
    # not at the face's centre either: the object's axes pierce it there, and a click would hit the z arrow
    top = [k for k in top if float(np.linalg.norm(m.surface.points[k][:2])) > 0.05 * m.scenario.body.extent] or top
    k = max(top, key=lambda j: float(faces[m.surface.face[j]].edge_distance(m.surface.points[[j]])[0]))
    x, y = project(cam, good.pose.to_world(m.surface.points[k]))
    assert 0 < x < cam.image_width and 0 < y < cam.image_height
    page.mouse.click(x, y)
    wait_until(
        lambda: (
            s.state.good is not None
            and float(np.linalg.norm(on_screen(s).scenario.fingers[0].point - m.surface.points[k])) < 3 * layer.radius
        ),
        120,
        "finger 0 moved to the clicked disc",
    )
    assert s.wait_idle(120)
    page.wait_for_selector("text=Disc at")  # the clicked disc's z and modes, on the page
    assert f"z = {m.results[k].stability:.3g}" in layer.picked.content
    p0 = on_screen(s).scenario.fingers[0].point
    assert abs(p0[2] - 0.5) < 1e-9, (p0, m.surface.points[k])  # on the top face, where the click was
    assert np.min(np.linalg.norm(m.surface.points - p0, axis=1)) < 1e-5  # on a disc's centre
    direct = solver.plan(solver.load_scenario(PINCH).with_finger(0, p0))
    assert on_screen(s).plan.best.stability == pytest.approx(direct.best.stability, rel=1e-9)


def _discs_have_the_bars_colours(shot: np.ndarray, layer: Any, s: Any) -> None:
    """The pixel at each top-face disc's centre is that disc's colour (unlit: the bar's colour at its z)."""
    m, good = layer.map, on_screen(s)
    z = m.stability
    ok = ~np.isnan(z)
    cur = tuple(x.value for x in good.plan.best.modes) if good.plan.stable else None
    want = disc_colors(z, [r.modes for r in m.results], cur, (float(np.min(z[ok])), float(np.max(z[ok]))))
    cam = s.client.camera
    err = []
    for k in np.flatnonzero(m.surface.normal[:, 2] > 0.5):
        x, y = project(cam, good.pose.to_world(m.surface.points[k]))
        if 0 <= x < shot.shape[1] and 0 <= y < shot.shape[0]:
            seen = shot[round(y), round(x), :3].astype(int)
            err.append(int(np.abs(seen - want[k].astype(int)).max()))
    assert len(err) >= 10, err
    close = sum(e <= 12 for e in err) / len(err)  # labels, arrows and fingers cover a few
    assert close >= 0.75 and float(np.median(err)) <= 6, sorted(err)
