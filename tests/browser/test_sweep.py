"""The Sweep tab in a real headless Chromium: run a tumble sweep, see the plot, scrub the sample slider.

Needs Debian's chromium and playwright (tests/browser/conftest.py: skipped without them, failing with CI set).
"""

from __future__ import annotations

from typing import Any

from app.web import view as V
from tests.browser.conftest import ARTIFACTS
from tests.helpers import ROOT, wait_until

SCEN = ROOT / "assets" / "scenarios" / "ex2-pinch.json"


def test_sweep_tab_in_a_real_browser(serve: Any, open_planner: Any) -> None:
    planner = serve(SCEN)
    page, session = open_planner(planner)
    tab: Any = session.sweep_tab  # its handles' values are set as the browser would
    page.get_by_role("tab", name="Sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="idle"]')
    # the range and samples as the server sets them (the browser shows them); Run in the browser
    tab.range.value = (-30.0, 30.0)
    tab.samples.value = 7
    page.get_by_role("button", name="Run sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="done"]')
    assert tab.result is not None and len(tab.result.samples) == 7
    # the plot is on the page, drawn by plotly
    page.wait_for_selector(".js-plotly-plot")
    assert page.locator(".js-plotly-plot .scatterlayer .trace").count() >= 4
    page.wait_for_selector('[data-testid="sweep-sample"][data-k="0"]')
    # scrub: the slider's thumb, moved with the keyboard as a user can
    # the Sweep tab's "Sample" slider: the one whose range is the 7 samples (0 to 6)
    thumb = page.locator('[role="slider"][aria-valuemax="6"]').first
    thumb.focus()
    for _ in range(3):
        thumb.press("ArrowRight")
    page.wait_for_selector('[data-testid="sweep-sample"][data-k="3"]')
    wait_until(lambda: int(tab.slider.value) == 3, 120, "the slider at sample 3 on the server")
    info = page.inner_text('[data-testid="sweep-sample"]')
    assert "angle_deg = 30" in info and "F P" in info
    node = session.view.retained.nodes["/object/fingers/0/sphere"]
    assert tuple(node.values["color"]) == V.FORCE_COLOR  # the scheduled mode of finger 0
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "sweep-tab.png"))
