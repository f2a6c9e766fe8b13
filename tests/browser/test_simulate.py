"""The Simulate tab in a real headless Chromium: execute the plan in MuJoCo, see the outcome, play the rollout.

Needs Debian's chromium and playwright (tests/browser/conftest.py: skipped without them, failing with CI set).
"""

from __future__ import annotations

from typing import Any

from tests.browser.conftest import ARTIFACTS
from tests.helpers import wait_until


def test_simulate_tab_in_a_real_browser(serve: Any, open_planner: Any) -> None:
    planner = serve()  # the paper's pinch
    page, session = open_planner(planner)
    tab: Any = session.simulate_tab  # its handles' values are set as the browser would
    page.get_by_role("tab", name="Simulate").click()
    page.wait_for_selector('[data-testid="sim-status"][data-state="idle"]')
    tab.directions.value = 0  # no study: one run of the plan
    tab.seconds.value = 0.3
    page.get_by_role("button", name="Simulate", exact=True).click()
    page.wait_for_selector('[data-testid="sim-status"][data-state="done"]', timeout=300_000)
    page.wait_for_selector('[data-testid="sim-outcome"][data-success="true"]')
    sim = tab.result
    assert sim is not None and sim.executed is not None and sim.executed.success
    ro = sim.executed.measures.rollout
    assert "/simulation/object" in tab.sim_view.retained.nodes
    # Play in the browser: the frame line follows to the run's last frame
    page.get_by_role("button", name="Play", exact=True).click()
    last = f"{ro.times[-1]:.4g}"
    page.wait_for_selector(f'[data-testid="sim-frame"][data-t="{last}"]', timeout=120_000)
    wait_until(lambda: tab.frame == ro.frames - 1, 60, "the server at the last frame")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "simulate-tab.png"))
    # back to the plan: the rollout leaves the scene
    page.get_by_role("button", name="Back to the plan").click()
    page.wait_for_selector('[data-testid="sim-status"][data-state="discarded"]')
    assert tab.sim_view.retained.nodes == {} and session.view.retained.handle("/object").visible
