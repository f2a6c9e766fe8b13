"""The Sweep tab in a real headless Chromium: run a tumble sweep, see the plot, scrub the sample slider; while a
sample is shown the Plan box is the sample's, and leaving the tab brings the plan back.

Needs Debian's chromium and playwright (tests/browser/conftest.py: skipped without them, failing with CI set).
"""

from __future__ import annotations

import functools
import http.server
import shutil
import threading
from pathlib import Path
from typing import Any

from app.web import view as V
from app.web.plan_html import fmt_z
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
    assert "tilt +0° from the current pose" in info and "F P" in info
    node = session.view.retained.nodes["/object/fingers/0/sphere"]
    assert tuple(node.values["color"]) == V.FORCE_COLOR  # the scheduled mode of finger 0
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "sweep-tab.png"))


def test_the_plan_box_shows_the_sample_and_the_plan_again_after_leaving_the_tab(serve: Any, open_planner: Any) -> None:
    planner = serve(SCEN)
    page, session = open_planner(planner)
    tab: Any = session.sweep_tab
    plan_z = page.inner_text('[data-testid="stability"]')
    page.get_by_role("tab", name="Sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="idle"]')
    tab.range.value = (0.0, 30.0)  # 30 .. 60 degrees from the floor
    tab.samples.value = 4
    page.get_by_role("button", name="Run sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="done"]')
    r = tab.result
    assert r is not None and r.scheduled[0] is not None
    # sample 1 is shown: the Plan box says so and shows its z
    caption = page.wait_for_selector('[data-testid="plan-caption"]')
    assert caption is not None and "Sweep sample 1 of 4 (tilt +0° from the current pose)" in caption.inner_text()
    thumb = page.locator('[role="slider"][aria-valuemax="3"]').first
    thumb.focus()
    for _ in range(3):
        thumb.press("ArrowRight")
    page.wait_for_selector('[data-testid="plan-caption"]:has-text("Sweep sample 4 of 4")')
    c = r.scheduled[3]
    want = fmt_z(None if c is None else c.stability)
    wait_until(lambda: page.inner_text('[data-testid="stability"]') == want, 60, "the sample's z in the Plan box")
    assert want != plan_z
    # another tab: the plan is back, in the Plan box and on the server
    page.get_by_role("tab", name="Object").click()
    page.wait_for_selector('[data-testid="plan-caption"]', state="detached")
    wait_until(lambda: page.inner_text('[data-testid="stability"]') == plan_z, 60, "the plan's z in the Plan box")
    assert tab.viewer.shown is None
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "sweep-left.png"))


def test_the_exported_recording_plays_in_visers_static_viewer(
    serve: Any, open_planner: Any, new_page: Any, tmp_path: Path
) -> None:
    import viser

    from app.web.sweep_player import PLAY_PERIOD, recording_frames, recording_messages

    planner = serve(SCEN)
    page, session = open_planner(planner)
    tab: Any = session.sweep_tab
    page.get_by_role("tab", name="Sweep").click()
    tab.range.value = (-30.0, 30.0)
    tab.samples.value = 5
    page.get_by_role("button", name="Run sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="done"]')
    # the download, as the browser receives it
    with page.expect_download() as download:
        page.get_by_role("button", name="Export recording").click()
    site = tmp_path / "site"
    site.mkdir()
    shutil.copy(Path(viser.__file__).parent / "client" / "build" / "index.html", site / "index.html")
    download.value.save_as(site / "sweep.viser")
    assert download.value.suggested_filename == "sweep.viser"
    duration, times = recording_frames((site / "sweep.viser").read_bytes())
    assert len(times) == 5 and duration == 5 * PLAY_PERIOD
    first = {kind for t, kind in recording_messages((site / "sweep.viser").read_bytes())[1] if t == 0.0}
    assert {"MeshMessage", "IcosphereMessage", "SetCameraPositionMessage"} <= first  # the scene from the start
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    try:
        viewer = new_page()
        viewer.goto(f"http://127.0.0.1:{httpd.server_address[1]}/?playbackPath=sweep.viser")
        # the viewer's timeline spans the five samples, and plays
        timeline = viewer.wait_for_selector(f'[role="slider"][aria-valuemax="{duration:g}"]', state="attached")
        assert timeline is not None
        viewer.wait_for_function(
            "() => Number(document.querySelector('[role=\"slider\"]').getAttribute('aria-valuenow')) > 0"
        )
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        viewer.screenshot(path=str(ARTIFACTS / "sweep-recording.png"))
    finally:
        httpd.shutdown()
