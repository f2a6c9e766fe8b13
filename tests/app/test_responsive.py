"""No hang: a slow solve in one browser never holds up the others, and a plan that hits the LP time limit
is a notification.

Fake websocket browsers (``tests/viser_client.py``) send real drag and GUI messages over the wire;
``solver.plan`` is wrapped to sleep 2 s for the "slow" browsers only.  Latencies are end to end: from
sending the message to the browser receiving the re-solved plan panel showing it.
"""

from __future__ import annotations

import functools
import time
from typing import Any, Literal

import numpy as np
import pytest

import solver
from app.web.panel import fmt_point, fmt_z
from app.web.server import SLOW_SOLVE_SECONDS, ClientSession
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
from tests.viser_client import ViserWsClient

SLOW = 2.0  # seconds a slow browser's solve takes
REAL_PLAN = solver.plan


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


@pytest.fixture
def slow_plan(monkeypatch):
    """``solver.plan`` that takes SLOW seconds more for the browsers in the returned set."""
    slow_warm: set[int] = set()
    calls: list[tuple[float, float]] = []

    def plan(scenario: Any, *args: Any, warm: Any = None, **kw: Any) -> solver.Plan:
        t = time.perf_counter()
        if id(warm) in slow_warm:
            time.sleep(SLOW)
        out = REAL_PLAN(scenario, *args, warm=warm, **kw)
        calls.append((t, time.perf_counter()))
        return out

    monkeypatch.setattr(solver, "plan", plan)
    return slow_warm


def test_a_slow_browser_does_not_hold_up_the_others(slow_plan):
    t_test = time.perf_counter()
    with running_planner() as planner:
        clients, sessions = connect(planner, 3)
        (c1, c2, cf), (s1, s2, sf) = clients, sessions
        slow_plan.update({id(s1.state.warm), id(s2.state.warm)})

        # 1. browser 1 starts a slow solve; the fast browser's drags are answered meanwhile, on the other thread
        drag_over_wire(c1, s1, 0, "start", top(0.5))
        drag_over_wire(c1, s1, 0, "update", top(0.5))
        assert c1.wait_for(lambda: s1.worker.busy(), 2)
        fast = []
        loop = []
        shown_during_slow = []  # whether browser 1's slow solve was still running when the fast drag showed
        drag_over_wire(cf, sf, 0, "start", top(0.4, 0.5))
        for k in range(8):
            p = top(0.4 - 0.1 * k, 0.5)
            t = time.perf_counter()
            drag_over_wire(cf, sf, 0, "update", p)
            assert cf.wait_for(functools.partial(shows_point, cf, sf, 0, p), 5), "the fast browser is held up"
            fast.append(time.perf_counter() - t)
            shown_during_slow.append(s1.worker.busy())
            loop.append(loop_roundtrip(planner))
        # browser 1 keeps dragging during its slow solve: coalesced, and its last position still completes
        for k in range(1, 6):
            drag_over_wire(c1, s1, 0, "update", top(0.5 - 0.2 * k))
        p1 = top(-0.5)
        drag_over_wire(c1, s1, 0, "end", p1)
        t_end = time.perf_counter()
        assert c1.wait_for(lambda: shows_point(c1, s1, 0, p1), 4 * SLOW + 5), "the slow browser's last drag is lost"
        slow_done = time.perf_counter() - t_end
        assert s1.last_solve_seconds >= SLOW_SOLVE_SECONDS
        equal_plan(on_screen(s1).plan, direct({0: p1}))
        print(
            f"\nphase 1: fast browser drag, end to end, during a {SLOW:g} s solve elsewhere: "
            f"median {np.median(fast) * 1e3:.0f} ms, max {max(fast) * 1e3:.0f} ms; event loop round trip max "
            f"{max(loop) * 1e3:.1f} ms; slow browser's last drag shown {slow_done:.2f} s after it ended "
            f"({s1.worker.submitted} requests, {s1.worker.ran} solves)"
        )
        # not a wall-clock bound: the order of events shows the fast browser was not held up
        assert shown_during_slow[0], "the fast browser's first drag waited for the slow solve elsewhere"

        # 2. both slow browsers solve slowly at once (now on the slow pool); the fast one is still prompt
        drag_over_wire(c2, s2, 0, "start", top(0.3))
        drag_over_wire(c2, s2, 0, "end", top(0.3))
        assert c2.wait_for(lambda: shows_point(c2, s2, 0, top(0.3)), 2 * SLOW + 5)
        assert s2.last_solve_seconds >= SLOW_SOLVE_SECONDS
        drag_over_wire(c1, s1, 1, "start", top(0.2, -0.6))
        drag_over_wire(c2, s2, 1, "start", top(-0.2, -0.6))
        for k in range(3):
            drag_over_wire(c1, s1, 1, "update", top(0.2 - 0.1 * k, -0.6))
            drag_over_wire(c2, s2, 1, "update", top(-0.2 + 0.1 * k, -0.6))
        assert c1.wait_for(lambda: s1.worker.busy() and s2.worker.busy(), 2)
        fast2 = []
        shown_during_slow2 = []
        for k in range(8):
            p = top(-0.4 + 0.1 * k, 0.5)
            t = time.perf_counter()
            drag_over_wire(cf, sf, 0, "update", p)
            assert cf.wait_for(functools.partial(shows_point, cf, sf, 0, p), 5), "the fast browser is held up"
            fast2.append(time.perf_counter() - t)
            shown_during_slow2.append(s1.worker.busy() or s2.worker.busy())
        q1, q2 = top(0.0, -0.6), top(0.1, -0.6)
        drag_over_wire(c1, s1, 1, "end", q1)
        drag_over_wire(c2, s2, 1, "end", q2)
        drag_over_wire(cf, sf, 0, "end", top(0.3, 0.5))
        # a GUI edit of the fast browser is answered promptly too
        t = time.perf_counter()
        cf.gui_update(sf.panel.env_mu._impl.uuid, value=0.3)
        assert cf.wait_for(lambda: on_screen(sf).data["environment"]["floor"]["mu"] == 0.3 and not sf.worker.busy(), 5)
        gui_latency = time.perf_counter() - t
        assert c1.wait_for(lambda: shows_point(c1, s1, 1, q1) and shows_point(c2, s2, 1, q2), 6 * SLOW + 5)
        equal_plan(on_screen(s1).plan, direct({0: p1, 1: q1}))
        equal_plan(on_screen(s2).plan, direct({0: top(0.3), 1: q2}))
        print(
            f"phase 2: two browsers solving slowly at once; fast browser drag median "
            f"{np.median(fast2) * 1e3:.0f} ms, max {max(fast2) * 1e3:.0f} ms; "
            f"its GUI edit {gui_latency * 1e3:.0f} ms"
        )
        assert shown_during_slow2[0], "the fast browser's drag waited for the two slow solves"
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
        assert s.wait_idle(10)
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
        assert s.wait_idle(10)
        assert on_screen(s).plan.stable
        assert f">{fmt_z(first.plan.best.stability)}<" in s.panel.results.content
        c.close()


def test_a_browser_that_leaves_during_a_slow_solve_is_cleaned_up(slow_plan):
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        slow_plan.add(id(s.state.warm))
        fire(s, s.panel.env_mu, 0.3)
        assert c.wait_for(lambda: s.worker.busy(), 2)
        c.close()
        assert c.wait_for(lambda: not s.upload_dir.exists(), SLOW + 6)
        assert s.closed and not planner.sessions
        draws = s.draws
        time.sleep(SLOW)
        assert s.draws == draws  # nothing drawn for a browser that left


def test_latest_only_moves_to_the_pool_the_route_names():
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from app.web.worker import LatestOnly

    ran: list[tuple[int, str]] = []
    slow = {"on": False}
    gate = threading.Event()

    def job(x: int) -> None:
        ran.append((x, threading.current_thread().name.split("_")[0]))
        if x == 0:
            slow["on"] = True  # this browser has become slow
            gate.wait(5)

    with (
        ThreadPoolExecutor(1, thread_name_prefix="fast") as fast,
        ThreadPoolExecutor(1, thread_name_prefix="slow") as slow_pool,
    ):
        w: LatestOnly[int] = LatestOnly(fast, job, route=lambda: slow_pool if slow["on"] else fast)
        w.submit(0)
        time.sleep(0.05)
        w.submit(1)
        w.submit(2)
        gate.set()
        assert w.wait_idle(5)
        w.submit(3)
        assert w.wait_idle(5)
    assert ran == [(0, "fast"), (2, "slow"), (3, "slow")]


def test_an_edit_is_not_lost_to_a_redraw_before_its_callback_runs():
    """viser stores the browser's new value, then runs the sync callback on a thread; a re-solve drawn
    in between used to write the old value back into the input, and the callback applied the old value."""
    import viser

    from app.web.server import Request

    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        mass = s.panel.mass
        (typed,) = mass._impl.update_cb  # holds the input and applies its value once the typing stops
        event = viser.GuiEvent(s.client, s.client.client_id, mass)
        mass._impl.value = 2.0  # what viser does with the browser's message ...
        coro = typed(event)  # ... then awaits the async callbacks on the event loop
        assert coro is not None
        with pytest.raises(StopIteration):
            coro.send(None)
        s._draw(on_screen(s), Request("drag"), current=True)  # a re-solve of something else lands now
        assert mass.value == 2.0, "the redraw overwrote the browser's new value"
        assert s.wait_idle(10)  # the input delay passes and the value is applied
        assert on_screen(s).scenario.body.mass == 2.0 and mass.value == 2.0
        assert not s.panel.held
        c.close()
