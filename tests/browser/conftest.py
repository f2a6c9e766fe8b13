"""Share the browser tests' set-up: one Chromium, pages in fresh contexts, planners always stopped.

One headless Chromium serves the whole folder; each test's pages live in fresh browser contexts;
``open_planner`` opens a page on a planner and returns it with its session. Needs Debian's chromium
(/usr/bin/chromium) and the playwright package. Outside CI the tests are skipped when they are missing;
with ``CI`` set they fail instead.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.app_harness import PINCH
from tests.browser.pages import (
    IDLE_FRAME_DELAY_MS,
    PAUSED_FRAME_DELAY_MS,
    THROTTLE,
    TIMEOUT_MS,
    new_session,
    set_frame_delay,
)
from tests.helpers import ROOT

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
]
#: Software rendering costs by the pixel: pages no larger than the panel and a view of the object need.
VIEWPORT = {"width": 1200, "height": 800}
#: Screenshots of the browser tests (docs/ takes its pictures from here, chosen by hand).
ARTIFACTS = ROOT / "tests" / "artifacts"


def require_browser() -> Any:
    """Return playwright's ``sync_playwright``; skip without Chromium or playwright (fail with CI set)."""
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


@pytest.fixture(scope="package")
def browser() -> Iterator[Any]:
    """Launch one Chromium for every browser test (each test gets its own contexts: nothing shared)."""
    sync_playwright = require_browser()
    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


class Pages:
    """The pages of one test, each in a fresh context; ``pages(viewport, init_script=...)`` makes one.

    Each page draws at most every ``IDLE_FRAME_DELAY_MS`` (``pages.full_rate`` lifts it, for drags).
    """

    def __init__(self, browser: Any) -> None:
        self.browser = browser
        self.contexts: list[Any] = []

    def __call__(self, viewport: dict[str, int] | None = None, *, init_script: str | None = None) -> Any:
        """Open a page in a fresh context (with ``init_script`` run before the page's own scripts)."""
        context = self.browser.new_context(viewport=viewport or VIEWPORT)
        context.set_default_timeout(TIMEOUT_MS)  # generous: software rendering on a shared machine
        context.add_init_script(THROTTLE + f"\nwindow.__frameDelay = {IDLE_FRAME_DELAY_MS};")
        if init_script is not None:
            context.add_init_script(init_script)
        self.contexts.append(context)
        return context.new_page()

    def open_pages(self) -> list[Any]:
        """Return the test's pages still open."""
        return [p for c in self.contexts for p in c.pages if not p.is_closed()]

    def close(self) -> None:
        """Close every context of the test."""
        for context in self.contexts:
            context.close()


@pytest.fixture
def new_page(browser: Any) -> Iterator[Pages]:
    """Make ``new_page(viewport=VIEWPORT, init_script=None)``: a page in a fresh context, closed after."""
    pages = Pages(browser)
    yield pages
    pages.close()


@pytest.fixture
def serve() -> Iterator[Callable[..., Any]]:
    """Make ``serve(scenario=PINCH, **options)``: a ``Planner`` on a free port, stopped after the test."""
    from app.web.server import Planner

    planners: list[Planner] = []

    def start(scenario: Path = PINCH, **options: Any) -> Planner:
        planner = Planner(scenario, port=0, **options)
        planners.append(planner)
        return planner

    yield start
    for planner in planners:
        planner.stop()


@pytest.fixture
def open_planner(new_page: Pages) -> Callable[..., tuple[Any, Any]]:
    """Make ``open_planner(planner, viewport=None, init_script=None)``: a page and its session.

    The page is on ``planner`` once its plan panel is there; the session, once its first plan is solved.
    The test's other pages draw nothing meanwhile: they share the one software renderer with it.
    """

    def open_(planner: Any, viewport: dict[str, int] | None = None, *, init_script: str | None = None) -> Any:
        known = set(planner.sessions)
        others = new_page.open_pages()
        for other in others:
            set_frame_delay(other, PAUSED_FRAME_DELAY_MS)
        try:
            page = new_page(viewport, init_script=init_script)
            page.goto(planner.url)
            page.wait_for_selector('[data-testid="stability"]', state="attached")
            session = new_session(planner, known)
        finally:
            for other in others:
                set_frame_delay(other, IDLE_FRAME_DELAY_MS)
        return page, session

    return open_
