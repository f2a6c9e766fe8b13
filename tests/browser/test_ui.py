"""The planner as people use it in a real headless Chromium, with a real mouse and keyboard.

One page goes through: the custom twist's inputs, a number typed key by key, a drag of the fingertip seen
through the object, a refused upload, the help, Ctrl+Z / Ctrl+Shift+Z, and the browser-side drag latency
(pointermove -> the panel's text changed), which is printed, not asserted.  A second page, 1024 x 700:
the Plan box keeps its height when the plan loses its stable mode mid-drag, the Undo / Redo / Help
buttons are on one row (greyed out after a load), and the world-axes label lies inside the window.  Screenshots go to
tests/artifacts/ (docs/ takes its pictures from there, chosen by hand).

Needs Debian's chromium and playwright (tests/browser/conftest.py: skipped outside CI when missing).
Every wait is on a condition of the page or the planner; with GRASPLESS_LONG_TESTS=1 the test also
prints how often an idle page still renders.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from playwright.sync_api import expect

from tests.app_harness import PINCH, on_screen
from tests.browser.conftest import ARTIFACTS
from tests.browser.pages import (
    TIMEOUT_MS,
    drag,
    expect_plan,
    frames,
    full_rate,
    grab_cursor_over,
    hide_software_toast,
    project,
)
from tests.helpers import LONG_TESTS, wait_until

VIEWPORT = {"width": 1200, "height": 800}
#: generous: the page renders in software on a machine shared with other jobs
WAIT_MS = TIMEOUT_MS
#: Seconds of an idle page whose frames are counted (GRASPLESS_LONG_TESTS=1 only): a rate's window.
IDLE_WINDOW = 5.0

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
    with full_rate(page):
        # hovering a fingertip: viser outlines it and sets a pointer cursor, which the planner's style makes a hand
        cursor = grab_cursor_over(page, sx, sy)
        assert "grab" in cursor, f"no grab cursor over the fingertip: {cursor!r}"
        drag(page, (sx, sy), (tx, ty), n_steps)
    wait_until(lambda: session.ui.dragging is None, 120, "the end of the drag")
    assert session.wait_idle(120)
    return np.asarray(on_screen(session).scenario.fingers[0].point, dtype=float)


def _idle_frames(page: Any, session: Any) -> None:
    """How often an idle page still renders (printed, not asserted): its notes dismissed, nothing to solve."""
    for button in page.locator(".mantine-Notification-root button").all():
        button.click()
    expect(page.locator(".mantine-Notification-root")).to_have_count(0)
    assert session.wait_idle(120)
    with full_rate(page):  # what the page itself does, without the tests' throttle
        f0 = page.evaluate("() => window.__frames")
        t0 = time.perf_counter()
        page.evaluate(f"() => new Promise((done) => setTimeout(done, {IDLE_WINDOW * 1e3}))")  # a rate's window
        drawn = page.evaluate("() => window.__frames") - f0
    print(f"idle page: {drawn} WebGL frames in {time.perf_counter() - t0:.1f} s")


def test_the_planner_as_people_use_it(serve: Any, open_planner: Any) -> None:
    t_start = time.perf_counter()

    def step(msg: str) -> None:
        print(f"[{time.perf_counter() - t_start:6.1f} s] {msg}", flush=True)

    planner = serve(PINCH)
    page, session = open_planner(planner, VIEWPORT, init_script=FRAME_COUNTER)
    hide_software_toast(page)
    page.evaluate(LATENCY_PROBE)
    step("loaded")

    # F0, on the back face seen through the object, stays on its face; the latency is measured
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
        f"server-side p95 {session.metrics.drag_latency_p95() * 1e3:.0f} ms"
    )
    assert on_screen(session).scenario.fingers[0].normal == pytest.approx([0.0, -1.0, 0.0])

    # Ctrl+Z takes the drag back, Ctrl+Shift+Z redoes it (the page's keys click Undo / Redo)
    page.mouse.click(5, VIEWPORT["height"] - 5)  # focus on the page, not on a field
    undo, redo = page.get_by_role("button", name="Undo"), page.get_by_role("button", name="Redo")
    expect(undo).to_be_enabled(timeout=WAIT_MS)  # the drag is undoable, and the page has been told
    expect(redo).to_be_disabled(timeout=WAIT_MS)  # nothing to redo yet: greyed out
    page.keyboard.press("Control+z")
    wait_until(lambda: on_screen(session).scenario.fingers[0].point == pytest.approx([0, 1, 0]), 120, "Ctrl+Z to undo")
    expect(redo).to_be_enabled(timeout=WAIT_MS)
    page.keyboard.press("Control+Shift+z")
    wait_until(lambda: on_screen(session).scenario.fingers[0].point == pytest.approx(p0), 120, "Ctrl+Shift+Z to redo")
    step("undo / redo by keys")

    # custom twist is reachable, its inputs appear, and it stays chosen once everything is solved
    _tab(page, "Motion")
    _pick(page, "Motion", "custom twist")
    wait_until(lambda: session.panel.motion.value == "custom twist", 120, "the custom twist on the server")
    page.get_by_text("Angular [rad/s]").first.wait_for(state="visible", timeout=WAIT_MS)
    assert session.wait_idle(120)
    assert session.panel.motion.value == "custom twist", "custom twist snapped back"
    step("custom twist inputs shown")

    # 12 typed key by key into Cone edges: 12 is applied, the 1 never is, the field is not overwritten.
    # The input delay is held while the keys travel, so they are one burst however slowly they arrive.
    _tab(page, "Friction")
    field = _number_field(page, session.panel.cone_edges)
    notes = len(session.notifications)
    field.click(timeout=WAIT_MS)
    field.fill("")  # an empty box sends nothing (viser ignores partial input)
    with session.inputs.held():
        field.press_sequentially("12")  # key by key: the page sends 1, then 12
        wait_until(lambda: session.panel.cone_edges.value == 12, 120, "the 12 on the server")
        assert session.state.good is not None and session.state.good.scenario.model.cone_edges == 6
    ok = session.wait_idle(120) and on_screen(session).scenario.model.cone_edges == 12
    assert ok, (
        field.input_value(),
        session.panel.cone_edges.value,
        on_screen(session).scenario.model.cone_edges,
        session.notifications[notes:],
    )
    expect(field).to_have_value("12")
    assert session.notifications[notes:] == [], session.notifications[notes:]
    step("typed 12")

    # a refused upload: a red note (errors stay until dismissed: tests/app/test_ui.py), in the log, and no
    # green "uploaded successfully"
    _tab(page, "Files")
    page.locator('input[type="file"][accept=".json,application/json"]').set_input_files(
        files=[{"name": "broken.json", "mimeType": "application/json", "buffer": b"{nope"}]
    )
    page.wait_for_selector("text=not valid JSON", timeout=WAIT_MS)
    assert page.locator(".mantine-Notification-root", has_text="not valid JSON").first.is_visible()
    success = page.locator(".mantine-Notification-root", has_text="uploaded successfully")
    assert not any(success.nth(k).is_visible() for k in range(success.count()))
    assert any(t == "Scenario rejected" or "not valid JSON" in b for t, b in session.notifications[notes:])
    _shot(page, "ui-refused-upload.png")
    step("refused upload")

    if LONG_TESTS:
        _idle_frames(page, session)

    # help, one click away
    page.get_by_role("button", name="Help").first.click(timeout=WAIT_MS)
    page.get_by_text("Stability z.").first.wait_for(state="visible", timeout=WAIT_MS)
    _shot(page, "ui-help.png")
    page.get_by_role("button", name="Close").first.click(timeout=WAIT_MS)
    step("help")

    # the picture for the README: the pinch example as it loads (a fresh page)
    page2, session2 = open_planner(planner, VIEWPORT)
    expect_plan(page2, on_screen(session2).plan)
    # the software-rendering warning is this machine's, not the planner's: not in the picture
    page2.add_style_tag(content=".mantine-Notification-root { display: none !important; }")
    frames(page2, 3)
    _shot(page2, "planner.png")
    page2.close()
    step("screenshot")
    print(f"browser test wall time {time.perf_counter() - t_start:.1f} s")


# ---- the layout at 1024 x 700: the Plan box keeps its height, the world-axes label stays in the window

NARROW = {"width": 1024, "height": 700}
#: Where the Plan box ends: the top of the tabs below it, and its own height [px].
PLAN_LAYOUT = """
() => {
  const root = document.querySelector('[data-testid="scenario-name"]').parentElement;
  const tab = Array.from(document.querySelectorAll('[role="tab"]')).find((t) => t.textContent.trim() === 'Object');
  return [root.getBoundingClientRect().height, tab.getBoundingClientRect().top];
}
"""
#: A scene label's text width [px] as viser lays it out (its glyphs are measured in this font, 12 px x scale).
LABEL_WIDTH = """
([text, px]) => {
  const ctx = document.createElement('canvas').getContext('2d');
  ctx.font = px + 'px -apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, sans-serif';
  return ctx.measureText(text).width;
}
"""


def _plan_layout(page: Any, status: str) -> tuple[float, float]:
    page.wait_for_selector(f'[data-testid="status"][data-status="{status}"]', state="attached", timeout=WAIT_MS)
    frames(page, 2)
    height, tabs_top = page.evaluate(PLAN_LAYOUT)
    return float(height), float(tabs_top)


def _label_box(page: Any, session: Any, path: str) -> tuple[float, float, float, float]:
    """The screen box (left, top, right, bottom) [px] of a world-frame scene label, from where viser puts it."""
    label = session.view.retained.nodes[path].handle
    em = 12.0 * float(label.font_screen_scale)
    width = float(page.evaluate(LABEL_WIDTH, [label.text, em]))
    pad = 0.2 * 1.2 * em  # viser's background padding: 0.2 of the line height, on each side
    sx, sy = project(session.client.camera, np.asarray(label.position, dtype=float))
    vertical, horizontal = str(label.anchor).split("-")
    left = {"left": sx, "center": sx - 0.5 * width, "right": sx - width}[horizontal] - pad
    top = {"top": sy, "center": sy - 0.6 * em, "bottom": sy - 1.2 * em}[vertical] - pad
    return left, top, left + width + 2 * pad, top + 1.2 * em + 2 * pad


def test_the_plan_box_keeps_its_height_and_the_world_label_fits_at_1024x700(serve: Any, open_planner: Any) -> None:
    from app.web.request import Request

    planner = serve(PINCH)
    page, session = open_planner(planner, NARROW)
    hide_software_toast(page)
    expect_plan(page, on_screen(session).plan)
    stable = _plan_layout(page, "stable")

    # Undo, Redo and Help on one row (buttons of their own, so Undo and Redo can be greyed out: a fresh load)
    tops = [page.get_by_role("button", name=n).first.bounding_box()["y"] for n in ("Undo", "Redo", "Help")]
    assert max(tops) - min(tops) < 1, f"the top buttons are not on one row: {tops}"
    expect(page.get_by_role("button", name="Undo")).to_be_disabled(timeout=WAIT_MS)
    expect(page.get_by_role("button", name="Redo")).to_be_disabled(timeout=WAIT_MS)

    # mid-drag (as the pointer jobs do it), F1 goes where no combination is stable, then comes back
    for point, status, final in (([0.9, -1.0, 0.45], "no-stable-mode", False), ([0.5, -1.0, 0.45], "stable", True)):
        session.state.move_finger(1, np.array(point))
        session.request(Request("drag-end" if final else "drag", t_event=time.perf_counter(), final=final))
        assert session.wait_idle(120)
        got = _plan_layout(page, status)
        print(f"Plan box at {NARROW}: {status} {got[0]:.1f} px high, tabs at {got[1]:.1f} px (stable {stable})")
        assert got == pytest.approx(stable, abs=0.5), f"{status}: the Plan box {got} moved from {stable}"
        if not final:
            _shot(page, "ui-no-stable-1024x700.png")

    # the world frame's label ("world · grid 0.5 m") is inside the window, left of the floating panel
    wait_until(lambda: session.client.camera.image_width == NARROW["width"], 120, "the page's size")
    panel_left = float(page.locator('[data-testid="scenario-name"]').first.bounding_box()["x"])
    left, top, right, bottom = _label_box(page, session, "/world/scale")
    print(
        f"world label at {NARROW}: x {left:.0f}..{right:.0f}, y {top:.0f}..{bottom:.0f} (panel from {panel_left:.0f})"
    )
    assert left >= 0 and top >= 0, f"the world label is cut off: x {left:.0f}, y {top:.0f}"
    assert right <= panel_left and bottom <= NARROW["height"], (right, bottom, panel_left)
