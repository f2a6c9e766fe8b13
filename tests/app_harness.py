"""In-process helpers for the planner tests: a running ``Planner`` with fake browsers, and ways to
fire its callbacks exactly as viser does (no Chromium).

- ``running_planner()``: a ``Planner`` on a free port, always stopped.
- ``connect(planner, n)``: ``n`` ``ViserWsClient`` browsers and their ``ClientSession`` s.
- ``fire(session, handle, value)``: what viser does when a browser changes a GUI input: set the
  value, then call every update callback with a ``GuiEvent`` naming the browser.
- ``drag_on_loop(planner, session, i, phase, point)``: one drag event into finger i's handler, on
  the server's event loop (like the browser's events; ``point`` is the pointer, world frame).
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser

import solver
from app.state.solving import Solved
from app.web.server import ClientSession, Planner
from tests.viser_client import ViserWsClient

ROOT = Path(__file__).resolve().parent.parent
SCEN = ROOT / "assets" / "scenarios"
PINCH = SCEN / "ex1-pinch.json"


@contextlib.contextmanager
def running_planner(scenario: Path = PINCH, **kw: Any) -> Iterator[Planner]:
    planner = Planner(scenario, port=0, **kw)
    try:
        yield planner
    finally:
        planner.stop()


def connect(planner: Planner, n: int = 1, timeout: float = 30.0) -> tuple[list[ViserWsClient], list[ClientSession]]:
    """``n`` more fake browsers; their sessions in the same order, each idle after its first solve."""
    before = set(planner.sessions)
    clients = [ViserWsClient(planner.port) for _ in range(n)]
    planner.wait_for_session(len(before) + n, timeout)  # woken by each session that starts
    new = sorted(set(planner.sessions) - before)
    assert len(new) == n, f"{len(new)} of {n} sessions started"
    sessions = [planner.sessions[k] for k in new]
    for s in sessions:
        assert s.wait_idle(timeout)
    return clients, sessions


def fire(session: ClientSession, handle: Any, value: Any = None) -> None:
    """A browser's change of ``handle`` (or click, with ``value`` None on a button), as viser delivers it,
    and committed at once (as if the user pressed Enter: a typed number is applied now, not after the
    planner's input delay).

    The callbacks run here, synchronously: an exception escaping one of them is raised to the test.
    """
    type_value(session, handle, value)
    session.in_flight.forget_typing()  # the Enter: the field is the program's again ...
    session.inputs.flush()  # ... and its value is applied now


def choose_preset(session: ClientSession, stem: str) -> None:
    """The preset menu set to ``stem``, and "Load" pressed if the planner asks first (edits on screen)."""
    fire(session, session.panel.preset, stem)
    ok = session.dialogs.pending_confirm
    if ok is not None:
        ok()


def type_value(session: ClientSession, handle: Any, value: Any = None) -> None:
    """A browser's change of ``handle`` as viser delivers it (a keystroke: a typed number waits for the
    planner's input delay before it is applied)."""
    if value is not None:
        handle._impl.value = value
    for cb in list(handle._impl.update_cb):
        out = cb(viser.GuiEvent(session.client, session.client.client_id, handle))
        if asyncio.iscoroutine(out):  # an async callback (viser awaits it on the event loop): it must not wait
            try:
                out.send(None)
            except StopIteration:
                pass
            else:
                raise AssertionError("an async GUI callback awaited something")


def drag_event(session: ClientSession, phase: str, pointer: Any) -> Any:
    p = tuple(float(v) for v in np.asarray(pointer, dtype=float).reshape(3))
    return SimpleNamespace(
        phase=phase,
        client=session.client,
        end_position=p,
        start_position=p,
        target=None,
        modifier=None,
        button="left",
        instance_index=None,
    )


def drag_on_loop(
    planner: Planner, session: ClientSession, i: int, phase: str, pointer: Any, timeout: float = 10.0
) -> None:
    """One drag event into finger ``i``'s handler on the server's event loop (waits until handled)."""
    handler = session.drag.callback(i)
    loop = planner.server._event_loop
    asyncio.run_coroutine_threadsafe(handler(drag_event(session, phase, pointer)), loop).result(timeout)


def loop_roundtrip(planner: Planner, timeout: float = 10.0) -> float:
    """Seconds for the server's event loop to run a no-op coroutine: its responsiveness."""

    async def nop() -> None:
        return None

    t = time.perf_counter()
    asyncio.run_coroutine_threadsafe(nop(), planner.server._event_loop).result(timeout)
    return time.perf_counter() - t


def on_screen(session: ClientSession) -> Solved:
    """The session's last good solve (what its browser shows); fails the test when there is none yet."""
    solved = session.state.good
    assert solved is not None, "no plan on screen yet"
    return solved


def equal_plan(a: solver.Plan, b: solver.Plan) -> str:
    """``a`` (the planner's, warm-started) equals ``b`` (a direct cold ``solver.plan``) as a plan.

    Status, modes and z must match (z to 1e-9).  The commanded forces must match too, or -- problem (5)
    can have a whole face of optimal commands, and a warm start may stop at another point of it than a
    cold solve -- ``a``'s commands must give the same optimal z when fixed in problem (5).  Returns
    "same" or "another optimal f_com" (raises AssertionError otherwise).
    """
    assert a.status == b.status
    assert a.best.modes == b.best.modes
    if b.best.stability is None:
        assert a.best.stability is None
        return "same"
    assert a.best.stability == pytest.approx(b.best.stability, rel=1e-9)
    if all(
        (fa is None) == (fb is None) and (fa is None or fa == pytest.approx(fb, rel=1e-9))
        for fa, fb in zip(a.best.f_com, b.best.f_com)
    ):
        return "same"
    from solver.methods import maximise_stability
    from solver.modes import mask_of

    f = np.array([np.nan if v is None else v for v in a.best.f_com], dtype=float)
    _, z, _ = maximise_stability(b.model, mask_of(b.best.modes), f_com=f)
    assert z is not None and z == pytest.approx(b.best.stability, rel=1e-7), (a.best.f_com, b.best.f_com, z)
    return "another optimal f_com"


def stability_on_page(html: str) -> str | None:
    """The stability shown in the plan panel's HTML (``results_html``)."""
    import re

    m = re.search(r'data-testid="stability"[^>]*>([^<]*)<', html)
    return m.group(1) if m else None


def point_on_page(html: str, i: int) -> str | None:
    import re

    m = re.search(rf'data-testid="point-{i}">([^<]*)<', html)
    return m.group(1) if m else None
