"""Many browsers at once: real Chromium pages and websocket browsers drag fingertips at the same time.

By default 2 pages and 4 websocket browsers; with GRASPLESS_LONG_TESTS=1 ten browsers, 3 pages and 7
websocket ones.  Why not ten pages: ten pages of the planner in one headless Chromium render the scene in
software (SwiftShader) and starve the server of the machine's two cores; real pages prove the whole path (page, mouse,
viser's drag events, the re-solved scene drawn in the page), and the fake browsers
(``tests/viser_client.py``) speak the same websocket protocol and send the same ``SceneNodeDragMessage``
the page sends, which viser dispatches to the same ``on_drag`` handlers.

At the same time every browser drags one fingertip (pages: a real mouse drag in 5 steps from the front
face onto the right face; websocket browsers: drag updates at 20 Hz back and forth along their own line
over the top face, for at least 2 s (5 s in the long run) and until the pages are done, at most 400).  Then
every browser's final plan must equal ``solver.plan`` of its own final scenario, computed here from what
that browser did, and be what the browser shows: nothing lost, nothing mixed between browsers.

Needs Debian's chromium; skipped without it unless CI is set, where it fails (tests/browser/conftest.py).
"""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import solver
from app.web.plan_html import fmt_point, fmt_z
from app.web.server import ClientSession, Planner
from tests.app_harness import PINCH, equal_plan, loop_roundtrip, on_screen, point_on_page, stability_on_page
from tests.browser.pages import TIMEOUT_MS, expect_plan, new_session, project, set_frame_delay
from tests.helpers import LONG_TESTS, wait_until
from tests.viser_client import ViserWsClient

N_PAGES = 3 if LONG_TESTS else 2
N_WS = 7 if LONG_TESTS else 4
#: per websocket browser, at 20 Hz: at least 5 s (2 s by default), and on until the pages' drags are done,
MIN_UPDATES = 100 if LONG_TESTS else 40
MAX_UPDATES = 400  # but never more than 20 s
PERIOD = 0.05
#: Small pages: SwiftShader renders every pixel on the CPU, and three pages share two cores with the server.
VIEWPORT = {"width": 960, "height": 600}
#: An idle page of the planner redraws continuously: in software that is ~1.8 cores for one page.  While
#: the next page loads, the loaded ones redraw only every FRAME_DELAY_MS (they still receive and show every
#: update); during the drags every page runs at its full frame rate (Chromium delivers input with frames).
FRAME_DELAY_MS = 150
#: mouse moves of each page's drag (each takes a few hundred ms with three pages rendering in software)
PAGE_STEPS = 5


def _shows(c: ViserWsClient, uuid: str, point: np.ndarray, want: solver.Plan) -> bool:
    """The page of ``c`` shows finger 0 at ``point`` and the stability of ``want``."""
    html = c.content(uuid)
    return point_on_page(html, 0) == fmt_point(point) and stability_on_page(html) == fmt_z(want.best.stability)


def _drag_solved(s: ClientSession) -> bool:
    return s.ui.dragging is None and not s.worker.busy()


def ws_point(k: int, j: int) -> np.ndarray:
    """Websocket browser k's j-th pointer position for finger 0: back and forth along its own line y = const
    over the top face (one sweep in 60 updates, 3 s)."""
    y = round(-0.7 + 0.2 * k, 6)
    phase = (j % 120) / 60.0
    along = phase if phase <= 1.0 else 2.0 - phase
    return np.array([round(0.7 - 1.4 * along, 6), y, 0.5])


def page_target(k: int) -> np.ndarray:
    """Page k drags finger 1 from the front face onto its own spot of the right face (x = +1)."""
    return np.array([1.0, -0.5 + 0.3 * k, 0.1 + 0.05 * k])


def direct(moves: dict[int, np.ndarray]) -> solver.Plan:
    sc = solver.load_scenario(PINCH)
    for i, p in moves.items():
        sc = sc.with_finger(i, p)
    return solver.plan(sc)


@pytest.fixture
def ws_browsers() -> Iterator[list[ViserWsClient]]:
    """The test's websocket browsers (appended by the test), closed after it."""
    clients: list[ViserWsClient] = []
    yield clients
    for c in clients:
        c.close()


def test_many_browsers_drag_at_once(serve: Any, open_planner: Any, ws_browsers: list[ViserWsClient]) -> None:
    t_start = time.perf_counter()
    direct_pinch = solver.plan(solver.load_scenario(PINCH))
    planner: Planner = serve(PINCH)
    clients = ws_browsers
    known: set[int] = set()
    ws_sessions: list[ClientSession] = []
    for _ in range(N_WS):
        clients.append(ViserWsClient(planner.port))
        ws_sessions.append(new_session(planner, known))
    pages: list[Any] = []
    page_sessions: list[ClientSession] = []
    for k in range(N_PAGES):  # one after the other: a page loads in ~3 s alone, far slower alongside
        page, session = open_planner(planner, VIEWPORT)  # the pages loaded before draw nothing meanwhile
        known.add(session.client.client_id)
        for loaded in [*pages, page]:
            set_frame_delay(loaded, FRAME_DELAY_MS)
        pages.append(page)
        page_sessions.append(session)
        print(f"[{time.perf_counter() - t_start:5.1f} s] page {k} ready", flush=True)
    for page in pages:
        expect_plan(page, direct_pinch)
    t_ready = time.perf_counter()
    print(f"\n{N_WS} websocket browsers and {N_PAGES} pages ready after {t_ready - t_start:.1f} s")

    # ---- everyone drags at once
    loop_samples: list[float] = []
    stop = threading.Event()

    def sample_loop() -> None:
        while not stop.is_set():
            loop_samples.append(loop_roundtrip(planner))
            stop.wait(0.05)  # a sampler's period: it measures, it orders nothing

    pages_done = threading.Event()
    sent = [0] * N_WS

    def ws_drag(k: int) -> None:
        c, s = clients[k], ws_sessions[k]
        good = on_screen(s)
        assert good is not None
        name, owner = "/object/fingers/0/sphere", str(s.client.client_id)
        # pressed away from the sphere: the finger follows the face under the pointer (a drag that
        # starts on the fingertip would keep it on its own face, PlannerState.drag_ray)
        c.drag(name, "start", good.pose.to_world(np.array([0.0, 0.0, -50.0])), owner)
        t0 = time.perf_counter()
        j = 0
        while j < MAX_UPDATES and (j < MIN_UPDATES or not pages_done.is_set()):
            c.drag(name, "update", good.pose.to_world(ws_point(k, j)), owner)
            j += 1
            # Pacing a load generator at the browser's 20 Hz, not ordering anything.
            time.sleep(max(0.0, t0 + j * PERIOD - time.perf_counter()))
        sent[k] = j
        c.drag(name, "end", good.pose.to_world(ws_point(k, j - 1)), owner)

    sampler = threading.Thread(target=sample_loop, daemon=True)
    threads = [threading.Thread(target=ws_drag, args=(k,), daemon=True) for k in range(N_WS)]
    for page in pages:  # full frame rate while dragging: a throttled page takes seconds per mouse move
        set_frame_delay(page, 0)
    sampler.start()
    t_drag = time.perf_counter()
    for t in threads:
        t.start()
    # the pages: real mouse drags, interleaved, finger 1 from the front face onto the right face
    starts, targets = [], []
    for k, (page, s) in enumerate(zip(pages, page_sessions)):
        good = on_screen(s)
        cam = s.client.camera
        f1 = good.scenario.fingers[1]
        sphere = s.view.finger_sphere_center(f1.point, f1.normal)
        sx, sy = project(cam, good.pose.to_world(sphere))
        tx, ty = project(cam, good.pose.to_world(page_target(k)))
        assert 0 < sx < cam.image_width and 0 < tx < cam.image_width
        starts.append((sx, sy))
        targets.append((tx, ty))
        page.mouse.move(sx, sy)
        page.mouse.down()
    steps = PAGE_STEPS
    mouse: list[float] = []
    for j in range(1, steps + 1):
        a = j / steps
        for page, (sx, sy), (tx, ty) in zip(pages, starts, targets):
            t_move = time.perf_counter()
            page.mouse.move(sx + a * (tx - sx), sy + a * (ty - sy))
            mouse.append(time.perf_counter() - t_move)
    for page in pages:
        page.mouse.up()
    t_pages = time.perf_counter()
    pages_done.set()
    for t in threads:
        t.join(TIMEOUT_MS / 1e3)
        assert not t.is_alive(), "a websocket browser's drag never ended"
    t_sent = time.perf_counter()
    for s in ws_sessions + page_sessions:
        wait_until(functools.partial(_drag_solved, s), 120, "the drag's last solve")
        assert s.wait_idle(120)
    t_done = time.perf_counter()
    stop.set()
    sampler.join(5)
    print(
        f"drag phase {t_sent - t_drag:.1f} s (pages' mouse drags {t_pages - t_drag:.1f} s, one mouse "
        f"move p50 {np.median(mouse) * 1e3:.0f} ms, max {max(mouse) * 1e3:.0f} ms; websocket browsers "
        f"{min(sent)}-{max(sent)} updates each); every browser's last plan drawn "
        f"{(t_done - t_sent) * 1e3:.0f} ms after the last event"
    )

    # ---- each websocket browser: its own final point, every event handled, the plan it sees
    rows = []
    outcomes: list[str] = []
    for k, (c, s) in enumerate(zip(clients, ws_sessions)):
        final = ws_point(k, sent[k] - 1)
        good = on_screen(s)
        assert good is not None
        np.testing.assert_allclose(good.scenario.fingers[0].point, final, atol=1e-9)
        np.testing.assert_allclose(good.scenario.fingers[1].point, [0.0, -1.0, 0.0])
        assert s.drag_events == sent[k] + 1, "a drag event was lost"
        want = direct({0: final})
        outcomes.append(equal_plan(good.plan, want))
        html_uuid = s.panel.results._impl.uuid
        assert c.wait_for(functools.partial(_shows, c, html_uuid, final, want), 120)
        rows.append((f"ws{k}", s, c.bytes))
    # ---- each page: its finger on the right face near its own target, the plan it shows
    for k, (page, s) in enumerate(zip(pages, page_sessions)):
        good = on_screen(s)
        assert good is not None
        p1 = good.scenario.fingers[1].point
        assert p1[0] == pytest.approx(1.0, abs=1e-9), f"page {k}: finger 1 not on the face x = +1"
        assert np.linalg.norm(p1 - page_target(k)) < 0.15, f"page {k}: {p1} far from its target"
        np.testing.assert_allclose(good.scenario.fingers[0].point, [0.0, 1.0, 0.0])
        want = direct({1: p1})
        outcomes.append(equal_plan(good.plan, want))
        expect_plan(page, want)
        assert s.drag_events >= PAGE_STEPS, f"page {k}: only {s.drag_events} drag events"
        rows.append((f"page{k}", s, 0))
    finals = [
        tuple(np.round(on_screen(s).scenario.fingers[0 if n.startswith("ws") else 1].point, 6)) for n, s, _ in rows
    ]
    assert len(set(finals)) == len(finals), "two browsers ended at the same point"
    print(
        f"final plans vs direct solver.plan: {outcomes.count('same')} the same, "
        f"{outcomes.count('another optimal f_com')} with another optimal f_com (same modes and z)"
    )

    # ---- what was measured
    all_lat = np.concatenate([np.array(s.latencies) for _, s, _ in rows]) * 1e3
    print(
        f"{'browser':8} {'events':>6} {'moves':>6} {'solves':>6} {'coalesced':>9} {'lat p50':>8} "
        f"{'p95':>7} {'max':>7} [ms]  received"
    )
    for name, s, nbytes in rows:
        lat = np.array(s.latencies) * 1e3
        assert len(lat) >= 2, f"{name}: the server re-solved its drag fewer than twice"
        print(
            f"{name:8} {s.drag_events:6d} {len(s.move_latencies):6d} {len(lat):6d} "
            f"{s.worker.coalesced:9d} "
            f"{np.percentile(lat, 50):8.1f} {np.percentile(lat, 95):7.1f} {lat.max():7.1f}"
            + (f"       {nbytes / 1024:.0f} KiB" if nbytes else "")
        )
    loop_ms = np.array(loop_samples) * 1e3
    print(
        f"all: {len(all_lat)} re-solved drag updates, latency p50 {np.percentile(all_lat, 50):.1f} ms, "
        f"p95 {np.percentile(all_lat, 95):.1f} ms, max {all_lat.max():.1f} ms; event loop round trip "
        f"p95 {np.percentile(loop_ms, 95):.1f} ms, max {loop_ms.max():.1f} ms over {len(loop_ms)}"
    )
    # No wall-clock assertion (the figures depend on the machine and its load; see
    # benchmarks/bench_load.py): every browser was answered (above), and the loop kept answering.
    assert len(loop_ms) > 0, "the event loop was never sampled"
    elapsed = time.perf_counter() - t_start
    print(f"wall time {elapsed:.1f} s")  # printed, not asserted: loops above are bounded by counts
