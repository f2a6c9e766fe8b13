"""Numbers typed into the planner's panel in a real Chromium: applied exactly as typed, or refused in words.

What the browser's number boxes used to change without a word: an exponent (``1e9`` became 19), a
minus sign (``-0.3`` became 0.3), digits past the step's (``9.8125`` became 9.8), and Ctrl+Z in a focused
field ran the browser's own text undo, whose half value the planner then applied (0.8 became 0).
Every wait is on a condition of the page or the planner; the input delay is held while keys travel,
so they count as one burst however slowly this machine delivers them.
"""

from __future__ import annotations

from typing import Any

from playwright.sync_api import expect

from tests.app_harness import PINCH, on_screen
from tests.browser.pages import TIMEOUT_MS, wait_text
from tests.browser.test_ui import _number_field, _tab
from tests.helpers import wait_until

WAIT_S = TIMEOUT_MS / 1e3


def _type(page: Any, session: Any, handle: Any, text: str, want: float) -> Any:
    """Type ``text`` into ``handle``'s box, key by key, and wait until the server has ``want`` from it."""
    field = _number_field(page, handle)
    with session.inputs.held():
        field.click(timeout=TIMEOUT_MS)
        field.press("Control+a")
        field.press_sequentially(text)
        wait_until(lambda: handle.value == want, WAIT_S, f"{want} from {text!r} on the server")
    assert session.wait_idle(WAIT_S)
    return field


def test_typed_numbers_mean_what_was_typed(serve: Any, open_planner: Any) -> None:
    planner = serve(PINCH)
    page, session = open_planner(planner)
    _tab(page, "Friction")
    notes = len(session.notifications)

    # an exponent is written out as it is typed, and a value beyond the limit is refused in words
    _type(page, session, session.panel.finger_mu, "1e9", 1e9)
    wait_text(page, "typed-note", "1e9 = 1000000000")
    wait_until(lambda: len(session.notifications) > notes, WAIT_S, "the refusal")
    assert session.notifications[-1][1] == "Finger \N{GREEK SMALL LETTER MU}: at most 100 (typed 1e+09)"
    assert "MAX_MU" not in session.notifications[-1][1]
    assert on_screen(session).scenario.fingers[0].mu == 0.5

    # a minus sign stays, and the limit is named in words
    field = _type(page, session, session.panel.env_mu, "-0.3", -0.3)
    assert field.input_value() == "-0.3"
    assert session.notifications[-1][1] == "Environment \N{GREEK SMALL LETTER MU}: at least 0 (typed -0.3)"

    # every typed digit counts (the step of the box is 0.1)
    field = _type(page, session, session.panel.gravity, "9.8125", 9.8125)
    assert field.input_value() == "9.8125"
    assert on_screen(session).scenario.gravity == 9.8125

    # Ctrl+Z in a focused field undoes the planner's last edit (the gravity), never a half value
    expect(page.get_by_role("button", name="Undo")).to_be_enabled(timeout=TIMEOUT_MS)  # the page knows of it
    field.press("Control+z")
    wait_until(lambda: on_screen(session).scenario.gravity == 9.8, WAIT_S, "Ctrl+Z to undo the gravity")
    assert session.wait_idle(WAIT_S)
    wait_until(lambda: field.input_value() == "9.8", WAIT_S, "the field to show 9.8 again")

    # ... and a value still being typed is only taken back: nothing of it is applied
    field = _number_field(page, session.panel.finger_mu)
    with session.inputs.held():
        field.click(timeout=TIMEOUT_MS)
        field.press("Control+a")
        field.press_sequentially("0.8")
        wait_until(lambda: session.panel.finger_mu.value == 0.8, WAIT_S, "0.8 on the server")
        # nothing is left to undo but the typing, which Undo takes back: it is on again (greyed out before)
        expect(page.get_by_role("button", name="Undo")).to_be_enabled(timeout=TIMEOUT_MS)
        field.press("Control+z")
        wait_until(lambda: session.inputs.pending() == 0, WAIT_S, "the typing taken back")
    assert session.wait_idle(WAIT_S)
    wait_until(lambda: field.input_value() == "0.5", WAIT_S, "the field to show 0.5 again")
    assert on_screen(session).scenario.fingers[0].mu == 0.5
    assert on_screen(session).scenario.gravity == 9.8
