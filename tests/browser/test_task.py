"""The Task tab in a real headless Chromium: the goal's ghost, Plan, the timeline, Play to the goal.

Needs Debian's chromium and playwright (tests/browser/conftest.py: skipped without them, failing with CI set).
"""

from __future__ import annotations

from typing import Any

from tests.browser.conftest import ARTIFACTS
from tests.helpers import wait_until


def test_task_tab_in_a_real_browser(serve: Any, open_planner: Any) -> None:
    planner = serve()
    page, session = open_planner(planner)
    tab: Any = session.task_tab  # its handles' values are set as the browser would
    page.get_by_role("tab", name="Task").click()
    page.wait_for_selector('[data-testid="task-status"][data-state="idle"]')
    page.get_by_text("Show the goal", exact=True).click()  # the ghost appears beside the object
    wait_until(lambda: tab.scene.goal is not None, 120, "the goal's ghost")
    # a small slide, as the server sets the inputs (the browser shows them); Plan in the browser
    tab.position.value = (-0.5, 0.2)
    tab.primitives.value = "slide"
    tab.placements.value = 10
    page.get_by_role("button", name="Plan").click()
    page.wait_for_selector('[data-testid="task-status"][data-state="done"]')
    assert tab.result is not None and tab.result.planned
    page.wait_for_selector(".js-plotly-plot")  # the timeline
    page.wait_for_selector('[data-testid="task-sample"][data-k="0"]')
    page.get_by_role("button", name="Play").click()
    last = len(tab.result.samples()) - 1
    page.wait_for_selector(f'[data-testid="task-sample"][data-k="{last}"]')
    assert "slide" in page.inner_text('[data-testid="task-sample"]')
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "task-tab.png"))
