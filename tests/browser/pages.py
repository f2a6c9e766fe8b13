"""Read and drive the planner's page in a real Chromium.

The plan on the page, screen pixels of world points, mouse drags paced by the page's own frames, and
waits on page conditions (never fixed times). Every wait here ends as soon as its condition holds; the
timeouts only bound a failing test (the page renders in software on a shared machine, so they are
generous).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

import solver

#: Longest wait for a page condition [ms]; a passing test returns as soon as the condition holds.  A page
#: renders in software, so on a machine shared with other work a page load can take minutes.
TIMEOUT_MS = 300_000
#: What the plan panel shows for a value there is none of (an en dash).
NO_VALUE = "\u2013"
#: An idle page of the planner redraws its scene continuously, which in software (SwiftShader) takes all
#: of a core: a page in these tests draws at most every this many milliseconds (it still receives and
#: shows every update), except inside ``full_rate``.
IDLE_FRAME_DELAY_MS = 100
#: A page that draws nothing until its delay is lowered again (the other pages while a new one loads).
PAUSED_FRAME_DELAY_MS = 3_600_000
#: Every page's first script: ``window.__frameDelay`` [ms] delays the page's animation frames; a deferred
#: frame looks at the delay again every 50 ms, so lowering it takes effect at once.  Every frame asked for
#: gets an id of the script's own, and ``cancelAnimationFrame`` with it cancels that frame (its timer or
#: its browser frame) and no other: the page's render loop cancels the frame it asked for when it has
#: nothing more to draw, and timer ids and browser frame ids are counted apart (the same number names both).
THROTTLE = """(() => {
  const raf = window.requestAnimationFrame.bind(window);
  const caf = window.cancelAnimationFrame.bind(window);
  const asked = new Map();  // id -> {timer, frame}: the frame's pending timer or browser frame
  let last = 0;
  window.__frameDelay = 0;
  window.requestAnimationFrame = (cb) => {
    const id = ++last, since = performance.now(), wait = { timer: 0, frame: 0 };
    const run = (t) => { asked.delete(id); cb(t); };
    const defer = () => { wait.timer = setTimeout(later, Math.min(50, window.__frameDelay)); };
    const later = () => {
      wait.timer = 0;
      if (performance.now() - since < window.__frameDelay) defer();
      else wait.frame = raf(run);
    };
    asked.set(id, wait);
    if (window.__frameDelay > 0) defer();
    else wait.frame = raf(run);
    return id;
  };
  window.cancelAnimationFrame = (id) => {
    const wait = asked.get(id);
    if (wait === undefined) return;
    asked.delete(id);
    if (wait.timer) clearTimeout(wait.timer);
    if (wait.frame) caf(wait.frame);
  };
})();"""

# The plan panel's stability and modes, and whether they are the expected ones (z to a relative 5e-4: the
# panel shows 4 significant digits).
_SHOWS_PLAN = """
([n, z, modes]) => {
  const text = (id) => {
    const e = document.querySelector(`[data-testid="${id}"]`);
    return e ? e.textContent.trim() : null;
  };
  const shown = text("stability");
  if (shown === null) return false;
  if (z === null) { if (shown !== "\u2013" && shown !== "") return false; }
  else { const v = parseFloat(shown); if (!(Math.abs(v - z) <= 5e-4 * Math.max(1, Math.abs(z)))) return false; }
  for (let i = 0; i < n; i++) if (text(`mode-${i}`) !== modes[i]) return false;
  return true;
}
"""

# Resolves after the page has rendered ``n`` more frames: the input before it was handled and the scene
# messages that had arrived are drawn.
_FRAMES = """
(n) => new Promise((done) => { const step = (k) => (k ? requestAnimationFrame(() => step(k - 1)) : done()); step(n); })
"""


def project(camera: Any, p_world: np.ndarray) -> tuple[float, float]:
    """Return the screen pixel of a world point for viser's camera (OpenCV convention, vertical fov)."""
    w, x, y, z = (float(v) for v in camera.wxyz)
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    pc = R.T @ (np.asarray(p_world, float) - np.asarray(camera.position, float))
    H, W = float(camera.image_height), float(camera.image_width)
    f = 0.5 * H / math.tan(0.5 * float(camera.fov))
    return f * pc[0] / pc[2] + 0.5 * W, f * pc[1] / pc[2] + 0.5 * H


def read_plan(page: Any, n: int) -> tuple[float | None, list[str]]:
    """Return the stability and the modes of fingers 0..n-1 as the page shows them (None: no stable mode)."""
    z = page.inner_text('[data-testid="stability"]').strip()
    modes = [page.inner_text(f'[data-testid="mode-{i}"]').strip() for i in range(n)]
    return (None if z in (NO_VALUE, "") else float(z)), modes


def expect_plan(page: Any, plan: solver.Plan, timeout_ms: float = TIMEOUT_MS, session: Any = None) -> None:
    """Wait until the page shows ``plan``'s stability and modes (AssertionError with what it shows).

    With ``session``, the message also says what the server wrote into the Plan box and holds as the plan
    on screen: whether a stale page is the server's or the browser's.
    """
    want_z = plan.best.stability
    want_modes = [m.value for m in plan.best.modes] if plan.stable else [NO_VALUE] * plan.model.n
    try:
        page.wait_for_function(_SHOWS_PLAN, arg=[plan.model.n, want_z, want_modes], timeout=timeout_ms)
    except Exception as exc:
        got = read_plan(page, plan.model.n)
        msg = f"page shows z={got[0]} modes={got[1]}, solver says z={want_z} modes={want_modes}"
        if session is not None:
            import re

            written = re.search(r'data-testid="stability"[^>]*>([^<]*)<', str(session.panel.results.content))
            server_z = written.group(1).strip() if written else None
            good = session.state.good
            behind = "the browser" if server_z is not None and _same_z(server_z, want_z) else "the server"
            msg += (
                f"; the server's Plan box says z={server_z}, its plan on screen"
                f" z={None if good is None else good.plan.best.stability}, closed={session.closed},"
                f" draws={session.metrics.draws}: {behind} is behind"
            )
        raise AssertionError(msg) from exc


def _same_z(shown: str, z: float | None) -> bool:
    """Whether a stability as the Plan box writes it is ``z`` (None: no stable mode), as ``_SHOWS_PLAN`` compares."""
    if z is None:
        return shown in (NO_VALUE, "")
    try:
        return abs(float(shown) - z) <= 5e-4 * max(1.0, abs(z))
    except ValueError:
        return False


def text_of(page: Any, testid: str) -> str:
    """Return the text of ``[data-testid=testid]`` ("" when absent), in one round trip."""
    got = page.evaluate(
        "(id) => { const e = document.querySelector(`[data-testid=\"${id}\"]`); return e ? e.textContent : ''; }",
        testid,
    )
    return str(got).strip()


def wait_text(page: Any, testid: str, want: str, timeout_ms: float = TIMEOUT_MS) -> str:
    """Return the text of ``[data-testid=testid]`` once it contains ``want`` (else AssertionError)."""
    try:
        page.wait_for_function(
            '([id, want]) => { const e = document.querySelector(`[data-testid="${id}"]`);'
            " return !!e && e.textContent.includes(want); }",
            arg=[testid, want],
            timeout=timeout_ms,
        )
    except Exception as exc:
        raise AssertionError(f"{testid} shows {text_of(page, testid)!r}, expected it to contain {want!r}") from exc
    return text_of(page, testid)


def set_frame_delay(page: Any, ms: float) -> None:
    """Let ``page`` draw at most every ``ms`` milliseconds (0: at the browser's full rate)."""
    page.evaluate(f"window.__frameDelay = {float(ms)}")


@contextlib.contextmanager
def full_rate(page: Any) -> Iterator[None]:
    """Let ``page`` draw at its full rate inside (Chromium delivers input with frames: drags need it)."""
    set_frame_delay(page, 0)
    try:
        yield
    finally:
        set_frame_delay(page, IDLE_FRAME_DELAY_MS)


def frames(page: Any, n: int = 2) -> None:
    """Return once the page has rendered ``n`` more frames (what was sent to it is drawn)."""
    page.evaluate(_FRAMES, n)


def hide_software_toast(page: Any) -> None:
    """Hide the software-rendering notice (this machine's, not the planner's) from pictures."""
    page.evaluate(
        "() => document.querySelectorAll('.mantine-Notification-root').forEach("
        "(e) => { if (e.textContent.includes('Software WebGL')) e.style.display = 'none'; })"
    )


def drag(
    page: Any,
    start: tuple[float, float],
    end: tuple[float, float],
    steps: int,
    *,
    press: bool = True,
    release: bool = True,
) -> None:
    """Drag the mouse from ``start`` to ``end`` [px] in ``steps`` moves, at the page's own pace.

    Each move is handled by the page (it has drawn a frame since) before the next, as a hand on a
    loaded machine would go.  ``press`` / ``release``: press the button at ``start`` first / let it
    go at the end.
    """
    (sx, sy), (tx, ty) = start, end
    if press:
        page.mouse.move(sx, sy)
        page.mouse.down()
    for k in range(1, steps + 1):
        a = k / steps
        page.mouse.move(sx + a * (tx - sx), sy + a * (ty - sy))
        frames(page, 1)
    if release:
        page.mouse.up()


def grab_cursor_over(page: Any, x: float, y: float, timeout_ms: float = TIMEOUT_MS) -> str:
    """Hover ``(x, y)`` and wait for the hand cursor over a draggable node; return the canvases' cursors.

    viser sets a pointer cursor over a draggable node, which the planner's style makes ``grab``; the
    cursors returned are for the caller's assertion and its message.
    """
    cursors = "() => Array.from(document.querySelectorAll('canvas')).map(c => getComputedStyle(c).cursor).join(' ')"
    page.mouse.move(x, y)
    try:
        page.wait_for_function(f"() => ({cursors})().includes('grab')", timeout=timeout_ms)
    except Exception:
        pass  # the caller asserts on what is returned
    return str(page.evaluate(cursors))


def new_session(planner: Any, known: set[int], timeout: float = TIMEOUT_MS / 1e3) -> Any:
    """Return the session of the browser that connected after those in ``known`` (added to it), once idle."""
    planner.wait_for_session(len(known) + 1, timeout)  # woken by each session that starts
    (cid,) = set(planner.sessions) - known
    known.add(cid)
    session = planner.sessions[cid]
    assert session.wait_idle(timeout), "the new browser's first plan never came"
    return session
