"""The pages' frame delay (``pages.THROTTLE``) keeps ``cancelAnimationFrame`` working.

The planner's page draws its scene on demand (react-three-fiber's ``frameloop="demand"``): its render
loop asks for the next frame at the start of each pass and cancels it by its id when nothing more is to
be drawn, and the page applies the server's messages in that loop.  A delayed frame that cannot be
cancelled by the id handed out, or an id that cancels another frame, leaves that loop for dead while it
believes itself running: the page then applies no message again and keeps showing an old plan.
"""

from __future__ import annotations

from typing import Any

from tests.browser.pages import IDLE_FRAME_DELAY_MS

# Frames asked for while delayed and at the full rate, interleaved; the delayed ones cancelled by their ids.
# A frame asked for last, with the delay, resolves after every frame asked for before it would have run.
_CANCEL = """
async ([delay, n]) => {
  const ran = [];
  const delayed = [], full = [];
  for (let k = 0; k < n; k++) {
    window.__frameDelay = delay;
    delayed.push(requestAnimationFrame(() => ran.push("delayed " + k)));
    window.__frameDelay = 0;
    full.push(requestAnimationFrame(() => ran.push("full " + k)));
  }
  const ids = new Set([...delayed, ...full]);
  for (const id of delayed) cancelAnimationFrame(id);
  window.__frameDelay = delay;
  await new Promise((done) => requestAnimationFrame(done));
  return {
    distinct: ids.size,
    delayed_ran: ran.filter((r) => r.startsWith("delayed")).length,
    full_ran: ran.filter((r) => r.startsWith("full")).length,
  };
}
"""


def test_a_cancelled_frame_never_runs_and_cancels_no_other(new_page: Any) -> None:
    page = new_page()
    page.goto("data:text/html,<title>frames</title>")
    n = 40
    got = page.evaluate(_CANCEL, [IDLE_FRAME_DELAY_MS, n])
    assert got["distinct"] == 2 * n, f"frame ids handed out twice: {got}"
    assert got["delayed_ran"] == 0, f"delayed frames ran although cancelled: {got}"
    assert got["full_ran"] == n, f"frames that nobody cancelled did not run: {got}"
