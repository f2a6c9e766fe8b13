"""The planner's Map layer: shown for the selected finger, recomputed when another finger moves, a click moves
the finger to the disc, "Place" offers placements to preview and apply.  In-process, with a fake browser
(tests/browser/test_map.py clicks the map in a real Chromium)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import solver
from app.web.map_layer import disc_colors, pick
from tests.app_harness import PINCH, connect, fire, on_screen, running_planner
from tests.helpers import wait_until


def _wait(cond: Any, timeout: float = 120.0) -> None:
    wait_until(cond, timeout, "the map layer")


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
        layer: Any = s.map_layer  # its map, once drawn
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        m = layer.map
        assert m.finger == 0 and len(m.results) == 50 and layer.discs is not None
        assert "points stable" in layer.scale.content
        # another finger moves: the map is computed again, in the background
        first = m
        s.state.move_finger(1, np.array([0.3, -1.0, 0.1]))
        from app.web.request import Request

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
        places: Any = s.placements  # its placement, once found
        fire(s, places.budget, 30)
        fire(s, places.place)
        _wait(lambda: places.placement is not None)
        assert places.choices.options[0].startswith("1: z = ")
        fire(s, places.preview)
        assert len(places.ghosts) == 2
        fire(s, places.apply)
        best = places.placement.placements[0]
        _wait(lambda: np.allclose(on_screen(s).scenario.fingers[1].point, best.points[1], atol=1e-6))
        assert s.wait_idle(120)
        assert on_screen(s).plan.best.stability == pytest.approx(best.result.stability, rel=1e-4)


def test_selecting_another_finger_maps_it() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer: Any = s.map_layer  # its map, once drawn
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        assert layer.map.finger == 0
        fire(s, s.panel.finger, "1")
        _wait(lambda: layer.map.finger == 1)
        assert s.ui.selected == 1
        fire(s, layer.show, False)
        assert layer.discs is None and layer.scale.content == "Map off."
