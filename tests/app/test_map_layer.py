"""The planner's Map layer: shown for the selected finger, recomputed when another finger moves, a click moves
the finger to the disc, "Place" offers placements to preview and apply.  In-process, with a fake browser
(tests/browser/test_map.py clicks the map in a real Chromium)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from viser.transforms import SO3

import solver
from app.web import view as V
from app.web.map_draw import colorbar_html, colorbar_image, mode_letters, sheet_image, sheets, tick_values
from app.web.map_layer import disc_colors, pick
from solver.mechanics.faces import faces_of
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
    # a click on a disc's centre picks that disc, not its neighbour a little nearer the camera
    tilted = np.array([[0.0, 0.0, 0.0], [0.12, 0.0, 0.05]])
    assert pick(tilted, np.array([0.0, 0.0, 5.0]), np.array([0.0, 0.0, -1.0]), 0.15) == 0


def test_map_layer_in_process() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer: Any = s.map_layer  # its map, once drawn
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        m = layer.map
        assert m.finger == 0 and len(m.results) == 50 and layer.discs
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
        assert not layer.discs and layer.scale.content == "Map off."


def test_disc_colours_are_the_bars_at_the_same_z() -> None:
    """Each disc's colour, and the pixel at its centre in its face's image, is the bar's colour at its z."""
    rng = np.random.default_rng(3)
    lo, hi = 0.7, 3.1
    z = rng.uniform(lo, hi, 200)
    z[[0, 1]] = lo, hi
    c = disc_colors(z, [("force",)] * len(z), ("force",), (lo, hi))
    bar = colorbar_image(width=1024)[0]
    col = np.round((z - lo) / (hi - lo) * (len(bar) - 1)).astype(int)
    assert np.abs(c.astype(int) - bar[col].astype(int)).max() <= 1  # the bar's own pixel at that z
    body = solver.load_scenario(PINCH).body
    faces = faces_of(body)
    pts = np.array([[0.3, -0.2, 0.5], [-0.6, 0.4, 0.5], [1.0, 0.1, 0.0]])  # two on the top face, one on x = 1
    face_of = np.array(
        [next(f.index for f in faces if np.allclose(f.normal, n)) for n in ([0, 0, 1],) * 2 + ([1, 0, 0],)]
    )
    for sh in sheets(faces, pts, face_of, 0.1, 0.004):
        img = sheet_image(sh, c[: len(pts)])
        for k, (cx, cy) in zip(sh.points, sh.pixels, strict=True):
            assert tuple(img[round(cy), round(cx)]) == (*c[k], 255)  # unlit: the very colour, opaque
            # the pixel lies on the map point, just outside the face (viser: x right, y down the rows)
            w, h = sh.width, sh.height
            local = np.array([-w / 2 + (cx + 0.5) * w / sh.shape[1], -h / 2 + (cy + 0.5) * h / sh.shape[0], 0.0])
            rot = SO3(np.asarray(sh.wxyz)).as_matrix()
            np.testing.assert_allclose(sh.centre + rot @ local, pts[k] + 0.004 * faces[sh.face].normal, atol=1e-9)


def test_the_images_lie_inside_their_faces() -> None:
    """A wedge's triangles are cut into strips inside them; each rectangle is one tile; discs are covered."""
    from solver.studies.surface_points import surface_points
    from tests.app_harness import SCEN

    body = solver.load_scenario(SCEN / "mesh-wedge.json").body
    faces = faces_of(body)
    sp = surface_points(body, 300, None, 0, None)
    found = sheets(faces, sp.points, sp.face, 0.1, 0.0)
    assert sorted(len(sh.tiles) > 1 for sh in found) == [False, False, False, True, True]  # 2 triangles
    covered = 0
    for sh in found:
        face = faces[sh.face]
        px = sh.width / sh.shape[1]
        for tile in sh.tiles:
            centre, w, h = sh.tile_place(tile)
            for sx, sy in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
                corner = centre + sx * w / 2 * sh.u + sy * h / 2 * sh.v
                on_face = any(_in_triangle(corner, t) for t in face.triangles)
                assert on_face or float(face.edge_distance(corner[None, :])[0]) < 1e-6 + px * 1e-3, corner
        for cx, cy in sh.pixels:
            covered += any(i0 <= cy < i1 and j0 <= cx < j1 for i0, i1, j0, j1 in sh.tiles)
    assert covered == len(sp.points)  # every disc centre is drawn (and clickable)


def _in_triangle(p: np.ndarray, tri: np.ndarray) -> bool:
    a, b, c = tri
    n = np.cross(b - a, c - a)
    return all(float(np.cross(q - o, p - o) @ n) >= -1e-12 for o, q in ((a, b), (b, c), (c, a)))


def test_the_colour_bar_has_ticks() -> None:
    assert tick_values(1.0, 3.0) == [1.0, 1.5, 2.0, 2.5, 3.0]
    page = colorbar_html((1.0, 3.0))
    ticks = [t.split("</div>")[1] for t in page.split('class="graspless-tick"')[1:]]
    assert ticks == ["1", "1.5", "2", "2.5", "3"]
    assert "left:0%" in page and "left:50%" in page and "left:100%" in page
    near_zero = colorbar_html((-1e-4, 2.372))
    assert "-0<" not in near_zero and ">2.37<" in near_zero
    assert "graspless-tick" not in colorbar_html(None)  # no map: the bar alone
    # the bar is the discs' scale: viridis' stops at 0, 25, 50, 75 and 100 %, interpolated linearly in sRGB
    bar = colorbar_image(width=5)[0]
    for k, pct in enumerate((0, 25, 50, 75, 100)):
        assert f"rgb({bar[k][0]},{bar[k][1]},{bar[k][2]}) {pct}%" in page
    assert mode_letters(("force", "position")) == "F P" and mode_letters(None) == "none"


def test_the_object_is_opaque_while_the_map_shows_and_a_click_tells_z_and_modes() -> None:
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer: Any = s.map_layer  # its map, once drawn
        mesh = lambda: s.view.retained.handle("/object/mesh/0")  # noqa: E731
        assert s.view.object_opacity == V.OBJECT_OPACITY and mesh().opacity == V.OBJECT_OPACITY
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        assert s.view.object_opacity is None and mesh().opacity is None  # opaque: no discs through the box
        assert layer.bar.content.count("graspless-tick") == 5
        # a new plan (another finger moved) keeps the object opaque
        s.state.move_finger(1, np.array([0.3, -1.0, 0.1]))
        from app.web.request import Request

        s.request(Request("edit"))
        _wait(lambda: layer.maps_drawn >= 2)
        assert s.wait_idle(120) and mesh().opacity is None
        m, good = layer.map, on_screen(s)
        k = int(np.nanargmax(m.stability))
        p, n = m.surface.points[k], m.surface.normal[k]
        origin = good.pose.to_world(p + 3.0 * n)
        assert not layer.picked.visible
        assert layer.click(origin, good.pose.to_world(p) - origin) == k
        r = m.results[k]
        assert layer.picked.visible and f"z = {r.stability:.3g}" in layer.picked.content
        assert f"modes {mode_letters(r.modes)}." in layer.picked.content and r.modes is not None
        assert s.wait_idle(120)
        fire(s, layer.show, False)
        assert s.view.object_opacity == V.OBJECT_OPACITY and mesh().opacity == V.OBJECT_OPACITY
        assert not layer.discs and not layer.picked.visible


def test_a_new_plan_repaints_on_the_maps_thread_and_only_new_colours() -> None:
    """Re-dimming for a plan of the mapped finger never runs in the plan's thread; same colours send nothing."""
    import threading

    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        layer: Any = s.map_layer  # its map, once drawn
        fire(s, layer.samples, 50)
        fire(s, layer.show, True)
        _wait(lambda: layer.maps_drawn >= 1)
        assert layer.wait_idle(120)
        painted: list[int] = []
        paint = layer._paint

        def counted(colors: Any) -> None:
            painted.append(1)
            paint(colors)

        layer._paint = counted
        release, entered = threading.Event(), threading.Event()
        draw_map = layer._draw_map

        def held(m: Any, current: Any) -> None:
            entered.set()
            assert release.wait(60)
            draw_map(m, current)

        layer._draw_map = held
        drawn = layer.maps_drawn
        layer.on_plan(on_screen(s))  # the same map (only the mapped finger could differ): a re-dim ...
        assert entered.wait(60) and layer.maps_drawn == drawn  # ... returned while the map's thread paints
        release.set()
        assert layer.wait_idle(120) and layer.maps_drawn == drawn + 1
        assert painted == []  # the same modes on screen: the same colours, no image sent again
