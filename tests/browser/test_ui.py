"""The planner as people use it (issue 15, items 1-8) in a real headless Chromium, with a real mouse and keyboard.

One page goes through: the custom twist's inputs, a number typed key by key, a drag of the fingertip seen
through the object, a refused upload, the help, Ctrl+Z / Ctrl+Shift+Z, the collapsible panel, and the
browser-side drag latency (pointermove -> the panel's text changed), which is printed, not asserted.
Screenshots go to tests/artifacts/ (and docs/planner.png).

Needs Debian's chromium and playwright (skipped outside CI when missing, like tests/test_browser_planner.py).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.app_harness import on_screen
from tests.browser.test_planner import ARGS, CHROMIUM, ROOT, SCEN, _require_browser, project

pytestmark = pytest.mark.browser

VIEWPORT = {"width": 1200, "height": 800}
#: generous: the page renders in software on a machine shared with other jobs
WAIT_MS = 120_000
ARTIFACTS = ROOT / "tests" / "artifacts"

# Every change of the plan panel's text, timestamped in the page; every pointermove too.
LATENCY_PROBE = """
() => {
  window.__moves = []; window.__changes = []; window.__lastText = null;
  document.addEventListener('pointermove', () => window.__moves.push(performance.now()), true);
  new MutationObserver(() => {
    const el = document.querySelector('[data-testid="point-0"]');
    const text = el ? el.textContent : '';
    if (text !== window.__lastText) { window.__lastText = text; window.__changes.push(performance.now()); }
  }).observe(document.body, {subtree: true, childList: true, characterData: true});
}
"""


# Counts the page's WebGL frames (one clear per rendered frame), to see whether an idle page redraws.
FRAME_COUNTER = """
(() => {
  window.__frames = 0;
  for (const C of [window.WebGLRenderingContext, window.WebGL2RenderingContext]) {
    if (!C) continue;
    const clear = C.prototype.clear;
    C.prototype.clear = function (...a) { window.__frames += 1; return clear.apply(this, a); };
  }
})();
"""


def _wait(cond: Any, timeout: float = 60.0, period: float = 0.1) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(period)
    return bool(cond())


def _shot(page: Any, name: str) -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / name
    page.screenshot(path=str(path), timeout=WAIT_MS)
    return path


def _tab(page: Any, name: str) -> None:
    page.get_by_role("tab", name=name).first.click(timeout=WAIT_MS)


def _number_field(page: Any, handle: Any) -> Any:
    """The text box of a viser number input or slider (its label points at the slider, not the box)."""
    label = page.locator(f'label[for="{handle._impl.uuid}"]').first
    return (
        label.locator("xpath=ancestor::*[.//input[not(@type='hidden')]][1]").locator("input:not([type=hidden])").first
    )


def _pick(page: Any, label: str, option: str) -> None:
    page.get_by_label(label, exact=True).first.click(timeout=WAIT_MS)
    page.get_by_role("option", name=option).first.click(timeout=WAIT_MS)


def _close_toasts(page: Any) -> None:
    toast = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    if toast.count():
        try:
            toast.first.locator("button").first.click(timeout=5000)
        except Exception:
            pass


def _latency(page: Any) -> tuple[int, list[float]]:
    """For each change of the panel's text, the time since the pointermove before it [ms]."""
    moves, changes = page.evaluate("() => [window.__moves, window.__changes]")
    out = []
    for t in changes:
        before = [m for m in moves if m <= t]
        if before:
            out.append(t - before[-1])
    return len(moves), out


def _drag_back_finger(page: Any, session: Any, n_steps: int = 15) -> np.ndarray:
    """Drag F0 (on the back face of the pinch box, seen through it) about 60 px along the back face."""
    good = session.state.good
    cam = session.client.camera
    f0 = good.scenario.fingers[0]
    sphere = session.view.finger_sphere_center(f0.point, f0.normal)
    sx, sy = project(cam, good.pose.to_world(sphere))
    tx, ty = project(cam, good.pose.to_world(np.array([0.45, 1.0, 0.2])))
    page.mouse.move(sx, sy)
    # hovering a fingertip: viser outlines it and sets a pointer cursor, which the planner's style makes a hand
    cursor = ""
    for _ in range(20):
        page.wait_for_timeout(100)
        cursor = page.evaluate(
            "() => Array.from(document.querySelectorAll('canvas')).map(c => getComputedStyle(c).cursor).join(' ')"
        )
        if "grab" in cursor:
            break
    assert "grab" in cursor, f"no grab cursor over the fingertip: {cursor!r}"
    page.mouse.down()
    for k in range(1, n_steps + 1):
        a = k / n_steps
        page.mouse.move(sx + a * (tx - sx), sy + a * (ty - sy))
        page.wait_for_timeout(50)
    page.wait_for_timeout(200)
    page.mouse.up()
    assert session.wait_idle(120)
    return np.asarray(on_screen(session).scenario.fingers[0].point, dtype=float)


def test_the_planner_as_people_use_it() -> None:
    sync_playwright = _require_browser()
    from app.web.server import Planner

    t_start = time.perf_counter()

    def step(msg: str) -> None:
        print(f"[{time.perf_counter() - t_start:6.1f} s] {msg}", flush=True)

    planner = Planner(SCEN, port=0, input_delay=2.0)  # keystrokes on a loaded machine come slowly
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            try:
                page = browser.new_page(viewport=VIEWPORT)
                page.add_init_script(FRAME_COUNTER)
                page.set_default_timeout(WAIT_MS)
                page.goto(planner.url)
                page.wait_for_selector('[data-testid="stability"]', timeout=WAIT_MS)
                (session,) = planner.wait_for_session(1, timeout=60)
                assert session.wait_idle(120)
                _close_toasts(page)
                page.evaluate(LATENCY_PROBE)
                step("loaded")

                # 3 + 8. F0, on the back face seen through the object, stays on its face; latency measured
                p0 = _drag_back_finger(page, session)
                step(f"F0 dragged to {np.round(p0, 3).tolist()}")
                assert p0[1] == pytest.approx(1.0, abs=1e-9), "the back finger left its face"
                assert abs(p0[0]) > 0.1, "the finger did not move"
                n_moves, lat = _latency(page)
                assert n_moves > 0 and lat, "no pointermove or no panel change seen in the page"
                print(
                    f"browser-side latency (pointermove -> panel text changed) at {VIEWPORT['width']}x"
                    f"{VIEWPORT['height']}: {len(lat)} changes for {n_moves} pointermoves, p50 "
                    f"{np.percentile(lat, 50):.0f} ms, p95 {np.percentile(lat, 95):.0f} ms, max {max(lat):.0f} ms; "
                    f"server-side p95 {session.drag_latency_p95() * 1e3:.0f} ms"
                )
                assert on_screen(session).scenario.fingers[0].normal == pytest.approx([0.0, -1.0, 0.0])

                # 6. Ctrl+Z takes the drag back, Ctrl+Shift+Z redoes it (the page's keys click Undo / Redo)
                page.mouse.click(5, VIEWPORT["height"] - 5)  # focus on the page, not on a field
                page.keyboard.press("Control+z")
                assert _wait(lambda: on_screen(session).scenario.fingers[0].point == pytest.approx([0, 1, 0]), 60), (
                    "Ctrl+Z did not undo the drag"
                )
                page.keyboard.press("Control+Shift+z")
                assert _wait(lambda: on_screen(session).scenario.fingers[0].point == pytest.approx(p0), 60), (
                    "Ctrl+Shift+Z did not redo the drag"
                )
                step("undo / redo by keys")

                # 1. custom twist is reachable and its inputs appear
                _tab(page, "Motion")
                _pick(page, "Motion", "custom twist")
                assert _wait(lambda: session.wait_idle(1) and session.panel.motion.value == "custom twist", 60)
                page.get_by_text("Angular [rad/s]").first.wait_for(state="visible", timeout=WAIT_MS)
                page.wait_for_timeout(1000)
                assert session.panel.motion.value == "custom twist", "custom twist snapped back"
                step("custom twist inputs shown")

                # 2. 12 typed key by key into Cone edges: 12 is applied, the 1 never is, the field is not overwritten
                _tab(page, "Friction")
                field = _number_field(page, session.panel.cone_edges)
                notes = len(session.notifications)
                field.click(timeout=WAIT_MS)
                field.fill("")  # an empty box sends nothing (viser ignores partial input)
                field.press_sequentially("12", delay=60)  # key by key: the page sends 1, then 12
                ok = _wait(lambda: session.wait_idle(1) and on_screen(session).scenario.model.cone_edges == 12, 60)
                assert ok, (
                    field.input_value(),
                    session.panel.cone_edges.value,
                    on_screen(session).scenario.model.cone_edges,
                    session.notifications[notes:],
                )
                page.wait_for_timeout(1000)
                assert field.input_value() == "12", f"the field shows {field.input_value()!r}"
                assert session.notifications[notes:] == [], session.notifications[notes:]
                assert on_screen(session).scenario.model.cone_edges == 12
                step("typed 12")

                # 4. a refused upload: a red note that stays, in the log, and no green "uploaded successfully"
                _tab(page, "Files")
                page.locator('input[type="file"][accept=".json,application/json"]').set_input_files(
                    files=[{"name": "broken.json", "mimeType": "application/json", "buffer": b"{nope"}]
                )
                page.wait_for_selector("text=not valid JSON", timeout=WAIT_MS)
                page.wait_for_timeout(9000)  # longer than the 8 s the notes used to stay
                assert page.locator(".mantine-Notification-root", has_text="not valid JSON").first.is_visible()
                success = page.locator(".mantine-Notification-root", has_text="uploaded successfully")
                assert not any(success.nth(k).is_visible() for k in range(success.count()))
                _shot(page, "ui-refused-upload.png")
                step("refused upload")

                # 8. an idle page: how often does it still render? (printed, not asserted)
                page.wait_for_timeout(12_000)  # the notes' fade-outs and the last re-solve are over
                f0 = page.evaluate("() => window.__frames")
                t0 = time.perf_counter()
                page.wait_for_timeout(5000)
                frames = page.evaluate("() => window.__frames") - f0
                print(f"idle page: {frames} WebGL frames in {time.perf_counter() - t0:.1f} s")

                # 7. help, one click away
                page.get_by_role("button", name="Help").first.click(timeout=WAIT_MS)
                page.get_by_text("Stability z.").first.wait_for(state="visible", timeout=WAIT_MS)
                _shot(page, "ui-help.png")
                page.get_by_role("button", name="Close").first.click(timeout=WAIT_MS)
                step("help")

                # the picture for the README: the pinch example as it loads (a fresh page)
                page2 = browser.new_page(viewport=VIEWPORT)
                page2.goto(planner.url)
                page2.wait_for_selector('[data-testid="stability"]', timeout=WAIT_MS)
                assert _wait(lambda: len(planner.sessions) == 2, 60)
                page2.wait_for_timeout(3000)
                # the software-rendering warning is this machine's, not the planner's: not in the picture
                page2.add_style_tag(content=".mantine-Notification-root { display: none !important; }")
                page2.wait_for_timeout(1500)
                shot = _shot(page2, "planner.png")
                (ROOT / "docs").mkdir(exist_ok=True)
                shutil.copyfile(shot, ROOT / "docs" / "planner.png")
                page2.close()
                step("screenshot")
            finally:
                browser.close()
    finally:
        planner.stop()
    print(f"browser test wall time {time.perf_counter() - t_start:.1f} s")
