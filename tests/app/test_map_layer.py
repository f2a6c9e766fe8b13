"""The planner's Map layer: shown for the selected finger, recomputed when another finger moves, a click moves
the finger to the disc, "Place" offers placements to preview and apply.  In-process (fake browser) and in a
real headless Chromium (skipped without it outside CI)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import solver
from app.web.map_layer import disc_colors, pick
from tests.app_harness import PINCH, connect, fire, on_screen, running_planner

ROOT = Path(__file__).resolve().parents[2]


def _wait(cond: Any, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError("timed out")


def test_colours_and_picking() -> None:
    z = np.array([0.0, 1.0, np.nan, 1.0])
    c = disc_colors(z, [("force",), ("force",), None, ("position",)], ("force",), (0.0, 1.0))
    assert tuple(c[2]) == (150, 150, 150)  # grey: nothing stable
    assert tuple(c[0]) == (68, 1, 84) and tuple(c[1]) == (253, 231, 37)  # the colour scale's ends
    assert c[3].min() > c[1].min()  # pale: other modes
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    assert pick(pts, np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, -1.0]), 0.1) == 0  # the first one along
    assert pick(pts, np.array([0.5, 3.0, 5.0]), np.array([0.0, 0.0, -1.0]), 0.1) is None


def test_map_layer_in_process() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer = s.map_layer
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        m = layer.map
        assert m.finger == 0 and len(m.results) == 50 and layer.discs is not None
        assert "points stable" in layer.scale.content
        # another finger moves: the map is computed again, in the background
        first = m
        s.state.move_finger(1, np.array([0.3, -1.0, 0.1]))
        from app.web.server import Request

        s.request(Request("edit"))
        _wait(lambda: layer.map is not first and layer.maps_drawn >= 2)
        np.testing.assert_allclose(layer.map.scenario.fingers[1].point, [0.3, -1.0, 0.1])
        # a click on a disc moves finger 0 there
        good = on_screen(s)
        k = int(np.nanargmax(layer.map.stability))
        p, n = layer.map.surface.points[k], layer.map.surface.normal[k]
        origin = good.pose.to_world(p + 3.0 * n)
        assert layer.click(origin, good.pose.to_world(p) - origin) == k
        assert s.wait_idle(120)
        _wait(lambda: np.allclose(on_screen(s).scenario.fingers[0].point, p, atol=1e-6))
        now = on_screen(s).scenario.fingers[0].point  # the planner keeps points to 1e-6 m
        want = solver.plan(good.scenario.with_finger(0, now))
        assert on_screen(s).plan.best.stability == pytest.approx(want.best.stability, rel=1e-9)
        assert want.best.stability == pytest.approx(layer.map.results[k].stability, rel=1e-4)
        # Place: progress, then the top placements, applied
        fire(s, layer.budget, 30)
        fire(s, layer.place)
        _wait(lambda: layer.placement is not None)
        assert layer.choices.options[0].startswith("1: z = ")
        fire(s, layer.preview)
        assert len(layer.ghosts) == 2
        fire(s, layer.apply)
        best = layer.placement.placements[0]
        _wait(lambda: np.allclose(on_screen(s).scenario.fingers[1].point, best.points[1], atol=1e-6))
        assert s.wait_idle(120)
        assert on_screen(s).plan.best.stability == pytest.approx(best.result.stability, rel=1e-4)


@pytest.mark.browser
def test_map_layer_in_a_real_browser() -> None:
    from tests.browser.test_planner import ARGS, CHROMIUM, VIEWPORT, _require_browser, project

    sync_playwright = _require_browser()
    from app.web.server import Planner

    planner = Planner(PINCH, port=0)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            try:
                page = browser.new_page(viewport=VIEWPORT)
                page.goto(planner.url)
                page.wait_for_selector('[data-testid="stability"]', timeout=180_000)
                (s,) = planner.wait_for_session(1)
                assert s.wait_idle(90)
                layer = s.map_layer
                layer.samples.value = 150  # fewer points: a quicker map
                # the folder's title and the checkbox, clicked as a user would (without waiting for the
                # software-rendered page to settle: dispatch the click / force the check)
                page.get_by_text("Map", exact=True).first.dispatch_event("click", timeout=120_000)
                page.wait_for_timeout(2000)
                page.get_by_label("Show map").first.dispatch_event("click", timeout=180_000)
                _wait(lambda: bool(layer.show.value), 60)
                _wait(lambda: layer.maps_drawn >= 1)
                page.wait_for_selector("text=points stable", timeout=180_000)  # the scale, on the page
                page.wait_for_timeout(1500)
                shot = ROOT / "tests" / "artifacts" / "map-layer.png"
                shot.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(shot))
                # click the best disc the camera sees on the top face (normal +z), away from the fingers
                m, good = layer.map, on_screen(s)
                cam = s.client.camera
                top = [
                    k
                    for k in range(len(m.results))
                    if m.surface.normal[k][2] > 0.5 and m.results[k].stability is not None
                ]
                assert top, "some stable points on the top face"
                from solver.mechanics.faces import faces_of

                faces = faces_of(m.scenario.body)
                k = max(top, key=lambda j: float(faces[m.surface.face[j]].edge_distance(m.surface.points[[j]])[0]))
                x, y = project(cam, good.pose.to_world(m.surface.points[k]))
                assert 0 < x < cam.image_width and 0 < y < cam.image_height
                page.mouse.click(x, y)
                _wait(
                    lambda: (
                        s.state.good is not None
                        and float(np.linalg.norm(on_screen(s).scenario.fingers[0].point - m.surface.points[k]))
                        < 3 * layer.radius
                    ),
                    30,
                )
                assert s.wait_idle(90)
                p0 = on_screen(s).scenario.fingers[0].point
                assert abs(p0[2] - 0.5) < 1e-9, (p0, m.surface.points[k])  # on the top face, where the click was
                assert np.min(np.linalg.norm(m.surface.points - p0, axis=1)) < 1e-5  # on a disc's centre
                direct = solver.plan(solver.load_scenario(PINCH).with_finger(0, p0))
                assert on_screen(s).plan.best.stability == pytest.approx(direct.best.stability, rel=1e-9)
            finally:
                browser.close()
    finally:
        planner.stop()


def test_selecting_another_finger_maps_it() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer = s.map_layer
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        assert layer.map.finger == 0
        fire(s, s.panel.finger, "1")
        _wait(lambda: layer.map.finger == 1)
        assert s.selected == 1
        fire(s, layer.show, False)
        assert layer.discs is None and layer.scale.content == "Map off."
