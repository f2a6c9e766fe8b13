"""A flooding browser is throttled, then disconnected with a reason, on an injected clock; the others go on."""

from __future__ import annotations

import numpy as np
import pytest
from websockets.exceptions import ConnectionClosed

import app.web.flood as flood
from app.web.flood import CLOSE_FLOOD, DROPPED_REFILL, MAX_DROPPED, MAX_MESSAGE_RATE, MESSAGE_BURST, FloodGuard
from tests.app_harness import connect, running_planner


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_the_guard_passes_a_burst_then_the_rate_then_drops_then_closes():
    clock = Clock()
    g = FloodGuard(clock)
    assert [g.verdict() for _ in range(int(MESSAGE_BURST))] == ["pass"] * int(MESSAGE_BURST)
    assert g.verdict() == "drop"
    clock.t += 1.0  # a second later: the rate's worth passes again
    assert all(g.verdict() == "pass" for _ in range(int(MAX_MESSAGE_RATE)))
    verdicts = [g.verdict() for _ in range(int(MAX_DROPPED) + 5)]
    assert "close" in verdicts and verdicts.index("close") <= int(MAX_DROPPED) + 1
    assert set(verdicts[: verdicts.index("close")]) == {"drop"}


def test_a_browser_at_its_rate_is_never_closed():
    clock = Clock()
    g = FloodGuard(clock)
    for _ in range(20_000):  # ten seconds at a rate just under the limit
        clock.t += 1.0 / (MAX_MESSAGE_RATE * 0.99)
        assert g.verdict() == "pass"


def test_a_short_burst_over_the_rate_is_forgiven():
    clock = Clock()
    g = FloodGuard(clock)
    for _ in range(int(MESSAGE_BURST) + int(MAX_DROPPED) // 2):
        assert g.verdict() in ("pass", "drop")
    clock.t += MAX_DROPPED / DROPPED_REFILL  # a quiet spell forgives what was dropped
    assert all(g.verdict() != "close" for _ in range(int(MESSAGE_BURST) + int(MAX_DROPPED) - 1))


def test_a_flooding_browser_is_disconnected_and_the_others_go_on(monkeypatch: pytest.MonkeyPatch):
    """The clock stands still: every message past the burst is over the rate, whatever the machine's speed."""
    monkeypatch.setattr(flood, "CLOCK", lambda: 0.0)
    with running_planner() as planner:
        (fc, other), (fs, os_) = connect(planner, 2)
        name = "/object/fingers/0/sphere"
        good = fs.state.good
        assert good is not None
        point = good.pose.to_world(np.array([0.0, 0.6, 0.5]))
        owner = str(fs.client.client_id)
        n = int(MESSAGE_BURST + MAX_DROPPED) + 50
        for _ in range(n):
            try:
                fc.drag(name, "update", point, owner)
            except ConnectionClosed:
                break
        assert fc.wait_for(lambda: fc.error is not None, 30), "the flooding browser was not disconnected"
        assert isinstance(fc.error, ConnectionClosed) and fc.error.rcvd is not None
        assert fc.error.rcvd.code == CLOSE_FLOOD and "too many messages" in fc.error.rcvd.reason
        # at most the burst reached viser's handlers
        assert fs.metrics.drag_events <= int(MESSAGE_BURST), fs.metrics.drag_events
        assert other.error is None and os_.wait_idle(30)
