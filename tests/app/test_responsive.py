"""No hang: a slow solve in one browser never holds up the others, and a plan that hits the LP time limit
is a notification.

Fake websocket browsers (``tests/viser_client.py``) send real drag and GUI messages over the wire;
``solver.plan`` is wrapped for the "slow" browsers only: their solves take as long as the planner needs
to count them slow, and then wait until the test opens a gate.  So the order of events is the test's,
not the machine's: the fast browser must be answered while the slow solves are certainly still running.
Latencies (printed, never asserted) are end to end: from sending the message to the browser receiving
the re-solved plan panel showing it.
"""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pytest

import solver
from app.web.plan_html import fmt_point, fmt_z
from app.web.replan import SLOW_SOLVE_SECONDS
from app.web.server import ClientSession
from tests.app_harness import (
    PINCH,
    connect,
    equal_plan,
    fire,
    loop_roundtrip,
    on_screen,
    point_on_page,
    running_planner,
)
from tests.helpers import wait_until
from tests.viser_client import ViserWsClient

REAL_PLAN = solver.plan
#: Longest wait for anything in this file [s]: it only bounds a failing test.
WAIT = 60.0


def top(x: float, y: float = 0.6) -> np.ndarray:
    """A point on the pinch box's top face (object frame)."""
    return np.array([x, y, 0.5])


def drag_over_wire(
    c: ViserWsClient, s: ClientSession, i: int, phase: Literal["start", "update", "end"], p_obj: np.ndarray
) -> None:
    good = on_screen(s)
    assert good is not None
    c.drag(f"/object/fingers/{i}/sphere", phase, good.pose.to_world(p_obj), owner=str(s.client.client_id))


def shows_point(c: ViserWsClient, s: ClientSession, i: int, p: np.ndarray) -> bool:
    return point_on_page(c.content(s.panel.results._impl.uuid), i) == fmt_point(p)


def direct(moves: dict[int, np.ndarray], **changes: Any) -> solver.Plan:
    sc = solver.load_scenario(PINCH)
    for i, p in moves.items():
        sc = sc.with_finger(i, p)
    return REAL_PLAN(sc)


@dataclass
class SlowPlans:
    """The browsers (by their warm start) whose solves are slow, and the gate their solves wait for."""

    warm: set[int] = field(default_factory=set)
    gate: threading.Event = field(default_factory=threading.Event)


@pytest.fixture
def slow_plan(monkeypatch: pytest.MonkeyPatch) -> Iterator[SlowPlans]:
    """``solver.plan`` that, for the browsers in ``warm``, takes ``SLOW_SOLVE_SECONDS`` and then waits for
    ``gate`` to open (the gate is opened at the end, so no solve outlives the test)."""
    slow = SlowPlans()

    def plan(scenario: Any, *args: Any, warm: Any = None, **kw: Any) -> solver.Plan:
        if id(warm) in slow.warm:
            # The duration is the scenario, not an ordering: the planner times its solves by the wall
            # clock, and one this long moves the browser to the slow pool.  The order is the gate's.
            time.sleep(SLOW_SOLVE_SECONDS)
            assert slow.gate.wait(WAIT), "the test never opened the gate"
        return REAL_PLAN(scenario, *args, warm=warm, **kw)

    monkeypatch.setattr(solver, "plan", plan)
    yield slow
    slow.gate.set()


def test_a_slow_browser_does_not_hold_up_the_others(slow_plan: SlowPlans) -> None:
    t_test = time.perf_counter()
    with running_planner() as planner:
        clients, sessions = connect(planner, 3)
        (c1, c2, cf), (s1, s2, sf) = clients, sessions
        slow_plan.warm.update({id(s1.state.warm), id(s2.state.warm)})

        # 1. browser 1 starts a slow solve (held at the gate); the fast browser's drags are answered
        # meanwhile, on the other solver thread
        drag_over_wire(c1, s1, 0, "start", top(0.5))
        drag_over_wire(c1, s1, 0, "update", top(0.5))
        assert c1.wait_for(lambda: s1.worker.busy(), WAIT)
        fast = []
        loop = []
        drag_over_wire(cf, sf, 0, "start", top(0.4, 0.5))
        for k in range(8):
            p = top(0.4 - 0.1 * k, 0.5)
            t = time.perf_counter()
            drag_over_wire(cf, sf, 0, "update", p)
            assert cf.wait_for(functools.partial(shows_point, cf, sf, 0, p), WAIT), "the fast browser is held up"
            fast.append(time.perf_counter() - t)
            loop.append(loop_roundtrip(planner))
        assert s1.worker.busy() and not slow_plan.gate.is_set()  # all of it while browser 1 was solving
        # browser 1 keeps dragging during its slow solve: coalesced, and its last position still completes
        for k in range(1, 6):
            drag_over_wire(c1, s1, 0, "update", top(0.5 - 0.2 * k))
        p1 = top(-0.5)
        drag_over_wire(c1, s1, 0, "end", p1)
        t_end = time.perf_counter()
        slow_plan.gate.set()
        assert c1.wait_for(lambda: shows_point(c1, s1, 0, p1), WAIT), "the slow browser's last drag is lost"
        slow_done = time.perf_counter() - t_end
        assert s1.wait_idle(WAIT)
        assert s1.replanner.last_solve_seconds >= SLOW_SOLVE_SECONDS
        equal_plan(on_screen(s1).plan, direct({0: p1}))
        print(
            f"\nphase 1: fast browser drag, end to end, while a slow solve ran elsewhere: "
            f"median {np.median(fast) * 1e3:.0f} ms, max {max(fast) * 1e3:.0f} ms; event loop round trip max "
            f"{max(loop) * 1e3:.1f} ms; slow browser's last drag shown {slow_done:.2f} s after it ended "
            f"({s1.worker.submitted} requests, {s1.worker.ran} solves)"
        )

        # 2. both slow browsers solve slowly at once (now on the slow pool); the fast one is still prompt
        drag_over_wire(c2, s2, 0, "start", top(0.3))
        drag_over_wire(c2, s2, 0, "end", top(0.3))
        assert c2.wait_for(lambda: shows_point(c2, s2, 0, top(0.3)), WAIT)
        assert s2.wait_idle(WAIT)
        assert s2.replanner.last_solve_seconds >= SLOW_SOLVE_SECONDS
        slow_plan.gate.clear()
        drag_over_wire(c1, s1, 1, "start", top(0.2, -0.6))
        drag_over_wire(c2, s2, 1, "start", top(-0.2, -0.6))
        for k in range(3):
            drag_over_wire(c1, s1, 1, "update", top(0.2 - 0.1 * k, -0.6))
            drag_over_wire(c2, s2, 1, "update", top(-0.2 + 0.1 * k, -0.6))
        assert c1.wait_for(lambda: s1.worker.busy() and s2.worker.busy(), WAIT)
        fast2 = []
        for k in range(8):
            p = top(-0.4 + 0.1 * k, 0.5)
            t = time.perf_counter()
            drag_over_wire(cf, sf, 0, "update", p)
            assert cf.wait_for(functools.partial(shows_point, cf, sf, 0, p), WAIT), "the fast browser is held up"
            fast2.append(time.perf_counter() - t)
        q1, q2 = top(0.0, -0.6), top(0.1, -0.6)
        drag_over_wire(c1, s1, 1, "end", q1)
        drag_over_wire(c2, s2, 1, "end", q2)
        drag_over_wire(cf, sf, 0, "end", top(0.3, 0.5))
        # a GUI edit of the fast browser is answered promptly too
        t = time.perf_counter()
        cf.gui_update(sf.panel.env_mu._impl.uuid, value=0.3)
        assert cf.wait_for(
            lambda: on_screen(sf).data["environment"]["floor"]["mu"] == 0.3 and not sf.worker.busy(), WAIT
        )
        gui_latency = time.perf_counter() - t
        assert s1.worker.busy() and s2.worker.busy() and not slow_plan.gate.is_set()  # still solving slowly
        slow_plan.gate.set()
        assert c1.wait_for(lambda: shows_point(c1, s1, 1, q1) and shows_point(c2, s2, 1, q2), WAIT)
        assert s1.wait_idle(WAIT) and s2.wait_idle(WAIT)
        equal_plan(on_screen(s1).plan, direct({0: p1, 1: q1}))
        equal_plan(on_screen(s2).plan, direct({0: top(0.3), 1: q2}))
        print(
            f"phase 2: two browsers solving slowly at once; fast browser drag median "
            f"{np.median(fast2) * 1e3:.0f} ms, max {max(fast2) * 1e3:.0f} ms; "
            f"its GUI edit {gui_latency * 1e3:.0f} ms"
        )
        for c in clients:
            c.close()
    print(f"wall time {time.perf_counter() - t_test:.1f} s")


def test_a_plan_that_hits_the_lp_time_limit_is_a_notification(monkeypatch):
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        first = on_screen(s)

        def hurried(scenario: Any, *args: Any, **kw: Any) -> solver.Plan:
            kw["tol"] = solver.DEFAULT.with_(lp_time_limit=1e-9)
            return REAL_PLAN(scenario, *args, **kw)

        monkeypatch.setattr(solver, "plan", hurried)
        fire(s, s.panel.env_mu, 0.3)
        assert s.wait_idle(60)
        solved = on_screen(s)
        assert solved is not first and solved.plan.status is solver.PlanStatus.TIME_LIMIT
        assert s.notifications[-1][0] == "Time limit", s.notifications
        html = s.panel.results.content
        assert 'data-status="time-limit"' in html and ">time limit<" in html
        assert c.wait_for(lambda: any(t == "Time limit" for t, _ in c.notifications))
        print(f"\ntime-limit notification: {s.notifications[-1][1]}")
        # and the planner goes on: with the normal limit the next edit is stable again
        monkeypatch.setattr(solver, "plan", REAL_PLAN)
        fire(s, s.panel.env_mu, 0.2)
        assert s.wait_idle(60)
        assert on_screen(s).plan.stable
        assert f">{fmt_z(first.plan.best.stability)}<" in s.panel.results.content
        c.close()


def test_a_browser_that_leaves_during_a_slow_solve_is_cleaned_up(slow_plan: SlowPlans) -> None:
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        slow_plan.warm.add(id(s.state.warm))
        fire(s, s.panel.env_mu, 0.3)
        assert c.wait_for(lambda: s.worker.busy(), WAIT)
        c.close()
        wait_until(lambda: s.closed, WAIT, "the session to close")  # ... while its solve is held at the gate
        draws = s.draws
        slow_plan.gate.set()  # the solve ends after the browser left
        wait_until(lambda: not s.upload_dir.exists(), WAIT, "the upload folder to go")
        assert s.worker.wait_idle(WAIT)
        assert not planner.sessions
        assert s.draws == draws  # nothing drawn for a browser that left


def test_latest_only_moves_to_the_pool_the_route_names():
    from concurrent.futures import ThreadPoolExecutor

    from app.web.worker import LatestOnly

    ran: list[tuple[int, str]] = []
    slow = {"on": False}
    started, gate = threading.Event(), threading.Event()

    def job(x: int) -> None:
        ran.append((x, threading.current_thread().name.split("_")[0]))
        if x == 0:
            slow["on"] = True  # this browser has become slow
            started.set()
            gate.wait(60)

    with (
        ThreadPoolExecutor(1, thread_name_prefix="fast") as fast,
        ThreadPoolExecutor(1, thread_name_prefix="slow") as slow_pool,
    ):
        w: LatestOnly[int] = LatestOnly(fast, job, route=lambda: slow_pool if slow["on"] else fast)
        w.submit(0)
        assert started.wait(60), "job 0 never started"  # running: 1 and 2 wait, and 2 supersedes 1
        w.submit(1)
        w.submit(2)
        gate.set()
        assert w.wait_idle(60)
        w.submit(3)
        assert w.wait_idle(60)
    assert ran == [(0, "fast"), (2, "slow"), (3, "slow")]


def test_an_edit_is_not_lost_to_a_redraw_before_its_callback_runs():
    """viser stores the browser's new value, then runs the sync callback on a thread; a re-solve drawn
    in between used to write the old value back into the input, and the callback applied the old value."""
    import viser

    from app.web.request import Request

    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        mass = s.panel.mass
        (typed,) = mass._impl.update_cb  # holds the input and applies its value once the typing stops
        event = viser.GuiEvent(s.client, s.client.client_id, mass)
        with s.inputs.held():  # the redraw lands before the input delay runs out, however slow the machine
            mass._impl.value = 2.0  # what viser does with the browser's message ...
            coro = typed(event)  # ... then awaits the async callbacks on the event loop
            assert coro is not None
            with pytest.raises(StopIteration):
                coro.send(None)
            s.screen.draw(on_screen(s), Request("drag"), current=True)  # a re-solve of something else lands now
            assert mass.value == 2.0, "the redraw overwrote the browser's new value"
        assert s.wait_idle(WAIT)  # the input delay passes and the value is applied
        assert on_screen(s).scenario.body.mass == 2.0 and mass.value == 2.0
        assert not s.in_flight.held
        c.close()
