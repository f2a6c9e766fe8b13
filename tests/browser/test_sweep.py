"""The Sweep tab in a real headless Chromium: run a tumble sweep, see the plot, scrub the sample slider.

Needs Debian's chromium and playwright (skipped without them, failing with CI set), like
tests/test_browser_planner.py.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from app.web import view as V
from tests.browser.test_planner import ARGS, CHROMIUM, VIEWPORT, _require_browser

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "assets" / "scenarios" / "ex2-pinch.json"

pytestmark = pytest.mark.browser


def test_sweep_tab_in_a_real_browser() -> None:
    sync_playwright = _require_browser()
    from app.web.server import Planner

    planner = Planner(SCEN, port=0)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            try:
                page = browser.new_page(viewport=VIEWPORT)
                page.set_default_timeout(90_000)  # a shared, loaded machine: generous, never a speed check
                page.goto(planner.url)
                page.wait_for_selector('[data-testid="stability"]', timeout=180_000)
                (session,) = planner.wait_for_session(1)
                assert session.wait_idle(60)
                tab = session.sweep_tab
                page.get_by_role("tab", name="Sweep").click()
                page.wait_for_selector('[data-testid="sweep-status"][data-state="idle"]', timeout=180_000)
                # the range and samples as the server sets them (the browser shows them); Run in the browser
                tab.range.value = (-30.0, 30.0)
                tab.samples.value = 7
                page.get_by_role("button", name="Run sweep").click()
                page.wait_for_selector('[data-testid="sweep-status"][data-state="done"]', timeout=120_000)
                assert tab.result is not None and len(tab.result.samples) == 7
                # the plot is on the page, drawn by plotly
                page.wait_for_selector(".js-plotly-plot", timeout=180_000)
                assert page.locator(".js-plotly-plot .scatterlayer .trace").count() >= 4
                page.wait_for_selector('[data-testid="sweep-sample"][data-k="0"]', timeout=180_000)
                # scrub: the slider's thumb, moved with the keyboard as a user can
                # the Sweep tab's "Sample" slider: the one whose range is the 7 samples (0 to 6)
                thumb = page.locator('[role="slider"][aria-valuemax="6"]').first
                thumb.focus()
                for _ in range(3):
                    thumb.press("ArrowRight")
                page.wait_for_selector('[data-testid="sweep-sample"][data-k="3"]', timeout=180_000)
                deadline = time.monotonic() + 60
                while time.monotonic() < deadline and int(tab.slider.value) != 3:
                    time.sleep(0.05)
                assert int(tab.slider.value) == 3
                info = page.inner_text('[data-testid="sweep-sample"]')
                assert "angle_deg = 30" in info and "F P" in info
                node = session.view.retained.nodes["/object/fingers/0/sphere"]
                assert tuple(node.values["color"]) == V.FORCE_COLOR  # the scheduled mode of finger 0
                shot = ROOT / "tests" / "artifacts" / "sweep-tab.png"
                shot.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(shot))
            finally:
                browser.close()
    finally:
        planner.stop()
