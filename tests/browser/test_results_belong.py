"""What the page shows belongs to the plan on screen, in a real headless Chromium.

- A sweep's plot and exports belong to the scenario it was run on: a preset switch clears them, and the
  Sweep tab offers a kind that fits the new scenario's motion (a slide: finger μ, not the tilt).
- Export plan carries the analysis the page shows (the band and the bracket of that plan).

Needs Debian's chromium and playwright (tests/browser/conftest.py: skipped without them, failing with CI set).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import solver
from app.web.sweep_tab import KINDS
from app.web.viser_adapter import element_id
from tests.browser.pages import wait_text
from tests.helpers import ROOT, wait_until

TUMBLE = ROOT / "assets" / "scenarios" / "ex2-pinch.json"
PINCH = ROOT / "assets" / "scenarios" / "ex1-pinch.json"
#: Generous: on a loaded machine the software-rendered page may answer only every few seconds.
TIMEOUT = 180.0


def _enabled(page: Any, name: str) -> bool:
    return bool(page.get_by_role("button", name=name).is_enabled())


def test_a_preset_switch_clears_the_sweep_and_offers_a_kind_that_fits(serve: Any, open_planner: Any) -> None:
    planner = serve(TUMBLE)
    page, session = open_planner(planner)
    tab: Any = session.sweep_tab
    page.get_by_role("tab", name="Sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="idle"]')
    assert tab.kind.value == KINDS["tilt"]  # ex2-pinch tumbles
    tab.samples.value = 3
    page.get_by_role("button", name="Run sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="done"]')
    page.wait_for_selector(".js-plotly-plot")
    assert _enabled(page, "Export schedule")
    # the preset menu, as a user picks from it
    menu = element_id(session.panel.preset)
    assert menu is not None
    page.locator(f'[id="{menu}"]').click()
    page.get_by_role("option", name="ex1-pinch", exact=True).click()
    wait_until(lambda: session.state.name == "ex1-pinch", TIMEOUT, "the preset switched on the server")
    assert wait_text(page, "scenario-name", "Example 1")
    page.get_by_role("tab", name="Sweep").click()
    wait_until(lambda: tab.result is None, TIMEOUT, "the sweep of ex2-pinch dropped")
    page.wait_for_selector(".js-plotly-plot", state="detached", timeout=TIMEOUT * 1e3)
    wait_until(lambda: not _enabled(page, "Export schedule"), TIMEOUT, "Export schedule greyed out")
    assert not _enabled(page, "Export recording")
    assert tab.kind.value != KINDS["tilt"]  # ex1-pinch slides: no tumble to tilt
    # and the default sweep of the new scenario runs
    page.get_by_role("button", name="Run sweep").click()
    page.wait_for_selector('[data-testid="sweep-status"][data-state="done"]', timeout=TIMEOUT * 1e3)
    assert tab.result is not None


def test_export_plan_carries_the_analysis_on_screen(serve: Any, open_planner: Any, tmp_path: Path) -> None:
    direct = solver.plan(solver.load_scenario(PINCH), analyse=True)
    assert direct.analysis is not None and direct.analysis.bracket is not None
    planner = serve(PINCH)
    page, session = open_planner(planner)
    assert session.wait_idle(TIMEOUT) and session.analysis.wait_idle(TIMEOUT)
    wait_text(page, "bracket", "(true ")  # the page shows the bracket
    page.get_by_role("tab", name="Files").click()
    with page.expect_download() as dl:
        page.get_by_role("button", name="Export plan").click()
    target = tmp_path / dl.value.suggested_filename
    dl.value.save_as(str(target))
    best = json.loads(target.read_text())["best"]
    want = direct.to_dict()["best"]
    assert best["f_com_band"] == want["f_com_band"]
    assert best["stability_bracket"] == want["stability_bracket"]
    assert best["limiting_disturbance"] == want["limiting_disturbance"]
