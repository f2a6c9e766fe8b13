"""The end of a drag that arrives while a solve of the drag runs is solved after it and is what the browser shows.

The pinch's finger 1 dragged from the front face onto the right face passes through plans without a
stable mode (near the edge) and ends on a plan with one.  Here the solve of a position near the edge is
held (``solver.plan`` waits for a gate) while the drag's last updates and its end arrive; once the gate
opens, the fake browser's Plan box must show the plan of the end point, as a cold ``solver.plan`` gives
it, and no older plan may be drawn after it.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

import solver
from app.web.plan_html import DASH, fmt_z
from tests.app_harness import PINCH, connect, drag_on_loop, on_screen, running_planner, stability_on_page

REAL_PLAN = solver.plan
#: Longest wait [s]: it only bounds a failing test.
WAIT = 60.0


def test_a_drag_end_that_arrives_during_a_solve_is_drawn_last(monkeypatch: pytest.MonkeyPatch) -> None:
    hold = threading.Event()  # set: the next solve waits for the gate
    held = threading.Event()  # set by the solve that waits
    gate = threading.Event()
    drawn: list[float | None] = []

    def plan(scenario: Any, *args: Any, **kw: Any) -> solver.Plan:
        if hold.is_set():
            hold.clear()
            held.set()
            assert gate.wait(WAIT), "the test never opened the gate"
        return REAL_PLAN(scenario, *args, **kw)

    monkeypatch.setattr(solver, "plan", plan)
    try:
        with running_planner() as planner:
            (c,), (s,) = connect(planner)
            results = s.panel.results._impl.uuid
            draw = s.screen.draw

            def recording(solved: Any, req: Any, **kw: Any) -> None:
                drawn.append(solved.plan.best.stability)
                draw(solved, req, **kw)

            s.screen.draw = recording  # type: ignore[method-assign]
            pose = on_screen(s).pose
            front = [np.array([x, -1.0, 0.05]) for x in (0.0, 0.3, 0.6, 0.9)]
            right = [np.array([1.0, y, 0.05]) for y in (-0.9, -0.7, -0.45)]
            drag_on_loop(planner, s, 1, "start", pose.to_world(front[0]))
            for p in front[1:]:
                drag_on_loop(planner, s, 1, "update", pose.to_world(p))
            assert s.wait_idle(WAIT)
            assert on_screen(s).plan.best.stability is None, "near the edge the pinch has no stable mode"
            assert c.wait_for(lambda: stability_on_page(c.content(results)) == DASH, WAIT)

            hold.set()
            drag_on_loop(planner, s, 1, "update", pose.to_world(np.array([0.97, -1.0, 0.05])))
            assert held.wait(WAIT), "the solve near the edge never started"
            for p in right:
                drag_on_loop(planner, s, 1, "update", pose.to_world(p))
            drag_on_loop(planner, s, 1, "end", pose.to_world(right[-1]))
            assert s.drag.worker.wait_idle(WAIT)  # every pointer is cast and its solve requested ...
            assert s.worker.busy() and not gate.is_set()  # ... while the held solve still runs
            n_held = len(drawn)
            gate.set()
            assert s.wait_idle(WAIT)

            final = on_screen(s)
            np.testing.assert_allclose(final.scenario.fingers[1].point, right[-1], atol=1e-6)
            cold = REAL_PLAN(solver.load_scenario(PINCH).with_finger(1, final.scenario.fingers[1].point))
            assert cold.stable and cold.best.stability == pytest.approx(0.382, abs=5e-4)
            assert final.plan.best.modes == cold.best.modes
            assert final.plan.best.stability == pytest.approx(cold.best.stability, rel=1e-9)
            assert drawn[-1] == final.plan.best.stability, f"an older plan was drawn last: {drawn[n_held:]}"
            want = fmt_z(cold.best.stability)
            assert c.wait_for(lambda: stability_on_page(c.content(results)) == want, WAIT), (
                f"the browser's Plan box shows z = {stability_on_page(c.content(results))}, the server's {want}"
            )
            c.close()
    finally:
        gate.set()
