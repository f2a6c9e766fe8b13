"""The web planner in a real headless Chromium: read the plan off the page, drag a fingertip, check the re-plan.

Needs Debian's chromium (/usr/bin/chromium) and the playwright package (tests/browser/conftest.py: skipped
without them outside CI, failing with CI set).  Every wait is on a condition of the page or the planner.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import solver
from tests.browser.conftest import ARTIFACTS
from tests.browser.pages import drag, expect_plan, frames, full_rate, hide_software_toast, project, read_plan
from tests.helpers import LONG_TESTS, ROOT, wait_until

SCEN = ROOT / "assets" / "scenarios" / "ex1-pinch.json"


def synthetic_drag(loop: Any, session: Any, i: int, points_obj: list[np.ndarray], period: float = 0.05) -> list[float]:
    """Feed drag events (start, updates through ``points_obj``, end) to finger i's handler at the browser's rate.

    The pointer of each event is the point itself (world frame), so the ray from
    the browser's camera passes through it: use points on faces the camera sees.
    """
    import asyncio
    from types import SimpleNamespace

    good = session.state.good
    handler = session.drag.callback(i)
    times = []

    def event(phase: str, p: np.ndarray) -> Any:
        return SimpleNamespace(
            phase=phase,
            client=session.client,
            end_position=tuple(good.pose.to_world(p)),
            start_position=tuple(good.pose.to_world(p)),
            target=None,
            modifier=None,
        )

    def run(ev: Any) -> None:  # on the server's event loop, like the browser's events
        asyncio.run_coroutine_threadsafe(handler(ev), loop).result(5)

    run(event("start", points_obj[0]))
    for k, p in enumerate(points_obj):
        t = time.perf_counter()
        run(event("end" if k == len(points_obj) - 1 else "update", p))
        times.append(time.perf_counter() - t)
        # Pacing a load generator at the browser's rate, not ordering: each event was handled above.
        time.sleep(max(0.0, period - (time.perf_counter() - t)))
    return times


def test_planner_in_a_real_browser(tmp_path: Path, serve: Any, open_planner: Any) -> None:
    t_start = time.perf_counter()
    expected = solver.plan(solver.load_scenario(SCEN))
    planner = serve(SCEN)
    page, session = open_planner(planner)

    # 1. the pinch example as the solver plans it: z = 2.372, force / position
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 1")
    expect_plan(page, expected)
    z, modes = read_plan(page, 2)
    assert modes == ["force", "position"] and z == pytest.approx(2.372, abs=5e-4)
    print(f"\npage: stability {z}, modes {modes}")

    # 2. screenshot for the README (without the software-rendering toast), once the scene is drawn
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 2")
    hide_software_toast(page)
    frames(page, 3)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "planner.png"))  # docs/planner.png is chosen by hand, never written by a test

    # 3. drag finger 1 from the front face (y = -1) onto the right face (x = +1)
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 3")
    good = session.state.good
    assert good is not None
    cam = session.client.camera
    sphere = session.view.finger_sphere_center(good.scenario.fingers[1].point, good.scenario.fingers[1].normal)
    sx, sy = project(cam, good.pose.to_world(sphere))
    target_obj = np.array([1.0, -0.45, 0.05])
    tx, ty = project(cam, good.pose.to_world(target_obj))
    assert 0 < sx < cam.image_width and 0 < tx < cam.image_width
    steps = 40 if LONG_TESTS else 16  # each move handled by the page before the next; 40: a 95th percentile
    mx, my = sx + 0.5 * (tx - sx), sy + 0.5 * (ty - sy)
    with full_rate(page):
        drag(page, (sx, sy), (mx, my), steps // 2, release=False)
        # the plan is re-solved while the finger is still held, not only when it is let go
        wait_until(lambda: len(session.latencies) >= 1, 120, "a re-solved scene during the drag")
        assert session.ui.dragging == 1
        drag(page, (mx, my), (tx, ty), steps // 2, press=False)
    wait_until(lambda: session.ui.dragging is None, 120, "the end of the drag")
    assert session.wait_idle(120)
    moved = session.state.good
    assert moved is not None and moved is not good
    p1 = moved.scenario.fingers[1].point
    print(f"finger 1 dragged to {np.round(p1, 4).tolist()} (aimed at {target_obj.tolist()})")
    assert p1[0] == pytest.approx(1.0, abs=1e-9), "the fingertip should be on the face x = +1"
    assert np.linalg.norm(p1 - target_obj) < 0.15
    np.testing.assert_allclose(moved.scenario.fingers[1].normal, [-1.0, 0.0, 0.0], atol=1e-12)
    direct = solver.plan(solver.load_scenario(SCEN).with_finger(1, p1))
    expect_plan(page, direct, session=session)
    assert moved.plan.best.modes == direct.best.modes
    assert page.inner_text('[data-testid="point-1"]').startswith("(1,")

    lat = np.array(session.latencies) * 1e3
    mov = np.array(session.move_latencies) * 1e3
    assert len(lat) >= 2, "the drag should have been re-solved during it and at its end"
    print(f"drag: {len(mov)} drag events, {len(lat)} re-solved scene updates, {session.worker.coalesced} coalesced")
    print(
        f"drag latency (event -> re-solved scene sent): p50 {np.percentile(lat, 50):.1f} ms, "
        f"p95 {np.percentile(lat, 95):.1f} ms, max {lat.max():.1f} ms"
    )
    print(f"fingertip move latency (event -> sphere sent): p95 {np.percentile(mov, 95):.2f} ms")
    parts = np.array(session.metrics.breakdown) * 1e3
    print(
        "  median parts: wait {:.1f} ms, load + plan {:.1f} ms, draw + send {:.1f} ms".format(*np.median(parts, axis=0))
    )

    # 4. a second browser has its own state: it still shows the unmoved pinch
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 4")
    page2, other = open_planner(planner)
    assert other is not session
    expect_plan(page2, expected)
    assert other.state.good is not None
    np.testing.assert_allclose(other.state.good.scenario.fingers[1].point, [0.0, -1.0, 0.0])
    expect_plan(page, direct)  # and the first one is untouched by the second
    page2.close()

    # 5. an invalid upload shows a notification; the last good state stays
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 5")
    page.get_by_role("tab", name="Files").click()
    page.locator('input[type="file"][accept=".json,application/json"]').set_input_files(
        files=[{"name": "broken.json", "mimeType": "application/json", "buffer": b"{nope"}]
    )
    page.wait_for_selector("text=not valid JSON")
    expect_plan(page, direct)

    # 6. export the plan: NAME.plan.json, the plan on screen
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 6")
    with page.expect_download() as dl:
        page.get_by_role("button", name="Export plan").click()
    download = dl.value
    assert download.suggested_filename == "ex1-pinch.plan.json"
    target = tmp_path / download.suggested_filename
    download.save_as(str(target))
    exported = solver.read_plan(json.loads(target.read_text()))
    assert exported.best.modes == direct.best.modes
    assert exported.to_dict()["scenario"]["fingers"][1]["point"] == [round(float(v), 6) for v in p1]

    # 7. a longer drag at the browser's rate (one update per 50 ms), events fed to the same handler
    print(f"[{time.perf_counter() - t_start:5.1f} s] step 7")
    n_before = len(session.latencies)
    path = [np.array([0.6 - 1.2 * k / 39, 0.6, 0.5]) for k in range(40)]  # over the top face
    sweep_latency = synthetic_drag(planner.server._event_loop, session, 0, path)
    assert session.wait_idle(120)
    last = session.state.good
    assert last is not None
    np.testing.assert_allclose(last.scenario.fingers[0].point, [-0.6, 0.6, 0.5], atol=1e-6)
    expect_plan(
        page,
        solver.plan(solver.load_scenario(SCEN).with_finger(1, p1).with_finger(0, last.scenario.fingers[0].point)),
    )
    lat2 = np.array(session.latencies[n_before:]) * 1e3
    # printed, not asserted: latencies depend on the machine and its load (benchmarks/bench_load.py measures)
    print(
        f"sweep: 40 drag events at 20 Hz -> {len(lat2)} re-solved updates; latency p50 "
        f"{np.percentile(lat2, 50):.1f} ms, p95 {np.percentile(lat2, 95):.1f} ms "
        f"(handler {np.percentile(sweep_latency, 95) * 1e3:.2f} ms p95)"
    )
    print(f"browser test wall time {time.perf_counter() - t_start:.1f} s")
