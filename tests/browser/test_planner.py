"""The web planner in a real headless Chromium: read the plan off the page, drag a fingertip, check the re-plan.

Needs Debian's chromium (/usr/bin/chromium) and the playwright package.  Outside
CI the test is skipped when they are missing; with CI set it fails.
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import solver

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "assets" / "scenarios" / "ex1-pinch.json"
CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
]
VIEWPORT = {"width": 1400, "height": 900}

pytestmark = pytest.mark.browser


def _require_browser() -> Any:
    missing = []
    if not CHROMIUM.exists():
        missing.append(f"{CHROMIUM} (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing.append("the playwright package")
        sync_playwright = None  # type: ignore[assignment]
    if missing:
        msg = "browser test needs " + " and ".join(missing)
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    return sync_playwright


def project(camera: Any, p_world: np.ndarray) -> tuple[float, float]:
    """Screen pixel of a world point for viser's camera (OpenCV convention, vertical fov)."""
    w, x, y, z = (float(v) for v in camera.wxyz)
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    pc = R.T @ (np.asarray(p_world, float) - np.asarray(camera.position, float))
    H, W = float(camera.image_height), float(camera.image_width)
    f = 0.5 * H / math.tan(0.5 * float(camera.fov))
    return f * pc[0] / pc[2] + 0.5 * W, f * pc[1] / pc[2] + 0.5 * H


def read_plan(page: Any, n: int) -> tuple[float | None, list[str]]:
    z = page.inner_text('[data-testid="stability"]').strip()
    modes = [page.inner_text(f'[data-testid="mode-{i}"]').strip() for i in range(n)]
    return (None if z in ("–", "") else float(z)), modes


def expect_plan(page: Any, plan: solver.Plan, timeout: float = 10.0) -> None:
    want_z = plan.best.stability
    want_modes = [m.value for m in plan.best.modes] if plan.stable else ["–"] * plan.model.n
    deadline = time.monotonic() + timeout
    got: tuple[float | None, list[str]] = (None, [])
    while time.monotonic() < deadline:
        got = read_plan(page, plan.model.n)
        z_ok = (want_z is None and got[0] is None) or (
            want_z is not None and got[0] is not None and abs(got[0] - want_z) <= 5e-4 * max(1.0, abs(want_z))
        )
        if z_ok and got[1] == want_modes:
            return
        time.sleep(0.1)
    raise AssertionError(f"page shows z={got[0]} modes={got[1]}, solver says z={want_z} modes={want_modes}")


def synthetic_drag(loop: Any, session: Any, i: int, points_obj: list[np.ndarray], period: float = 0.05) -> list[float]:
    """Feed drag events (start, updates through ``points_obj``, end) to finger i's handler at the browser's rate.

    The pointer of each event is the point itself (world frame), so the ray from
    the browser's camera passes through it: use points on faces the camera sees.
    """
    import asyncio
    from types import SimpleNamespace

    good = session.state.good
    handler = session._drag_callback(i)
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
        time.sleep(max(0.0, period - (time.perf_counter() - t)))
    return times


def test_planner_in_a_real_browser(tmp_path: Path) -> None:
    sync_playwright = _require_browser()
    from app.web.server import Planner

    t_start = time.perf_counter()
    expected = solver.plan(solver.load_scenario(SCEN))
    planner = Planner(SCEN, port=0)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            try:
                page = browser.new_page(viewport=VIEWPORT)
                page.goto(planner.url)
                page.wait_for_selector('[data-testid="stability"]', timeout=120_000)
                (session,) = planner.wait_for_session(1)
                assert session.wait_idle(60)

                # 1. the pinch example as the solver plans it: z = 2.372, force / position
                print(f"[{time.perf_counter() - t_start:5.1f} s] step 1")
                expect_plan(page, expected)
                z, modes = read_plan(page, 2)
                assert modes == ["force", "position"] and z == pytest.approx(2.372, abs=5e-4)
                print(f"\npage: stability {z}, modes {modes}")

                # 2. screenshot for the README (close the software-rendering toast first)
                print(f"[{time.perf_counter() - t_start:5.1f} s] step 2")
                toast = page.locator(".mantine-Notification-root", has_text="Software WebGL")
                if toast.count():
                    try:
                        toast.first.locator("button").first.click(timeout=2000)
                    except Exception:
                        pass
                page.wait_for_timeout(1500)
                shot = ROOT / "tests" / "artifacts" / "planner.png"
                shot.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(shot))  # docs/planner.png is chosen by hand, never written by a test

                # 3. drag finger 1 from the front face (y = -1) onto the right face (x = +1)
                print(f"[{time.perf_counter() - t_start:5.1f} s] step 3")
                good = session.state.good
                assert good is not None
                cam = session.client.camera
                sphere = session.view.finger_sphere_center(
                    good.scenario.fingers[1].point, good.scenario.fingers[1].normal
                )
                sx, sy = project(cam, good.pose.to_world(sphere))
                target_obj = np.array([1.0, -0.45, 0.05])
                tx, ty = project(cam, good.pose.to_world(target_obj))
                assert 0 < sx < cam.image_width and 0 < tx < cam.image_width
                page.mouse.move(sx, sy)
                page.mouse.down()
                steps = 40  # about 2 s at the browser's drag rate: enough events for a 95th percentile
                for k in range(1, steps + 1):
                    a = k / steps
                    page.mouse.move(sx + a * (tx - sx), sy + a * (ty - sy))
                    page.wait_for_timeout(50)
                page.wait_for_timeout(150)
                page.mouse.up()
                deadline = time.monotonic() + 10
                while time.monotonic() < deadline and (session.dragging is not None or session.worker.busy()):
                    time.sleep(0.05)
                assert session.wait_idle(60)
                moved = session.state.good
                assert moved is not None and moved is not good
                p1 = moved.scenario.fingers[1].point
                print(f"finger 1 dragged to {np.round(p1, 4).tolist()} (aimed at {target_obj.tolist()})")
                assert p1[0] == pytest.approx(1.0, abs=1e-9), "the fingertip should be on the face x = +1"
                assert np.linalg.norm(p1 - target_obj) < 0.15
                np.testing.assert_allclose(moved.scenario.fingers[1].normal, [-1.0, 0.0, 0.0], atol=1e-12)
                direct = solver.plan(solver.load_scenario(SCEN).with_finger(1, p1))
                expect_plan(page, direct)
                assert moved.plan.best.modes == direct.best.modes
                assert page.inner_text('[data-testid="point-1"]').startswith("(1,")

                lat = np.array(session.latencies) * 1e3
                mov = np.array(session.move_latencies) * 1e3
                assert len(lat) >= 10, "the drag should have produced many re-solved updates"
                print(
                    f"drag: {len(mov)} drag events, {len(lat)} re-solved scene updates, "
                    f"{session.worker.coalesced} coalesced"
                )
                print(
                    f"drag latency (event -> re-solved scene sent): p50 {np.percentile(lat, 50):.1f} ms, "
                    f"p95 {np.percentile(lat, 95):.1f} ms, max {lat.max():.1f} ms"
                )
                print(f"fingertip move latency (event -> sphere sent): p95 {np.percentile(mov, 95):.2f} ms")
                parts = np.array(session.breakdown) * 1e3
                print(
                    "  median parts: wait {:.1f} ms, load + plan {:.1f} ms, draw + send {:.1f} ms".format(
                        *np.median(parts, axis=0)
                    )
                )

                # 4. a second browser has its own state: it still shows the unmoved pinch
                print(f"[{time.perf_counter() - t_start:5.1f} s] step 4")
                page2 = browser.new_page(viewport=VIEWPORT)
                page2.goto(planner.url)
                page2.wait_for_selector('[data-testid="stability"]', timeout=120_000)
                sessions = planner.wait_for_session(2)
                other = next(s for s in sessions if s is not session)
                assert other.wait_idle(60)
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
                page.wait_for_selector("text=not valid JSON", timeout=180_000)
                expect_plan(page, direct)

                # 6. export the plan: NAME.plan.json, the plan on screen
                print(f"[{time.perf_counter() - t_start:5.1f} s] step 6")
                with page.expect_download(timeout=180_000) as dl:
                    page.get_by_role("button", name="Export plan").click()
                download = dl.value
                assert download.suggested_filename == "ex1-pinch.plan.json"
                target = tmp_path / download.suggested_filename
                download.save_as(str(target))
                exported = solver.read_plan(json.loads(target.read_text()))
                assert exported["best"]["modes"] == [m.value for m in direct.best.modes]
                assert exported["scenario"]["fingers"][1]["point"] == [round(float(v), 6) for v in p1]

                # 7. a longer drag at the browser's rate (one update per 50 ms), events fed to the same handler
                print(f"[{time.perf_counter() - t_start:5.1f} s] step 7")
                n_before = len(session.latencies)
                path = [np.array([0.6 - 1.2 * k / 39, 0.6, 0.5]) for k in range(40)]  # over the top face
                sweep_latency = synthetic_drag(planner.server._event_loop, session, 0, path)
                assert session.wait_idle(60)
                last = session.state.good
                assert last is not None
                np.testing.assert_allclose(last.scenario.fingers[0].point, [-0.6, 0.6, 0.5], atol=1e-6)
                expect_plan(
                    page,
                    solver.plan(
                        solver.load_scenario(SCEN).with_finger(1, p1).with_finger(0, last.scenario.fingers[0].point)
                    ),
                )
                lat2 = np.array(session.latencies[n_before:]) * 1e3
                print(
                    f"sweep: 40 drag events at 20 Hz -> {len(lat2)} re-solved updates; latency p50 "
                    f"{np.percentile(lat2, 50):.1f} ms, p95 {np.percentile(lat2, 95):.1f} ms "
                    f"(handler {np.percentile(sweep_latency, 95) * 1e3:.2f} ms p95)"
                )
                assert np.percentile(lat2, 95) < 500.0, "drag updates must not queue up"
            finally:
                browser.close()
    finally:
        planner.stop()
    elapsed = time.perf_counter() - t_start
    print(f"browser test wall time {elapsed:.1f} s")
