"""Issue 15, items 9-14, each pinned over the websocket (fake browsers speaking viser's protocol).

9: a message over the planner's websocket limit closes only that browser; a huge or mistyped GUI value is
   dropped before viser casts it, with a short log line.  11: drag floods are rate-limited per browser and
   another browser is still served.  12: upload refusals tell the truth about sizes; part_count 0 is
   notified; unfinished uploads are capped across browsers; no property but ``value`` is set from a
   message.  14: the Origin and Host of a handshake are checked; beyond loopback a token is needed.
"""

from __future__ import annotations

import asyncio
import functools
import logging
import threading
import urllib.request
from types import SimpleNamespace
from typing import Any

import msgspec
import numpy as np
import pytest
import viser
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect as ws_connect
from websockets.typing import Subprotocol

from app.web.drag import DRAG_BURST, MAX_DRAG_RATE, RateLimit
from app.web.security import MAX_WS_MESSAGE_BYTES, TOKEN_COOKIE, Access, host_of, is_loopback
from app.web.uploads import gui_update_problem, upload_start_problem
from tests.app_harness import connect, drag_event, on_screen, running_planner
from tests.helpers import wait_until

PROTOCOL = f"viser-v{viser.__version__}"


def refusals(client: Any) -> list[str]:
    return [b for t, b in client.notifications if t == "Upload refused"]


# ---- 9: huge websocket messages and GUI values


def _floor_mu_is(session: Any, value: float) -> bool:
    return on_screen(session).data["environment"]["floor"]["mu"] == value and not session.worker.busy()


def test_a_message_over_the_limit_closes_only_that_browser(capfd):
    with running_planner() as planner:
        (bad, good), (sb, sg) = connect(planner, 2)
        big = msgspec.msgpack.encode(
            {
                "type": "GuiUpdateMessage",
                "uuid": sb.panel.mass._impl.uuid,
                "updates": {"value": b"x" * (2 * MAX_WS_MESSAGE_BYTES)},
            }
        )
        bad.send_raw(big)
        assert bad.wait_for(lambda: bad.error is not None, 10), "the server kept a connection sending 2 MiB"
        assert isinstance(bad.error, ConnectionClosed) and bad.error.rcvd is not None
        assert bad.error.rcvd.code == 1009  # message too big
        good.gui_update(sg.panel.mass._impl.uuid, value=2.5)
        assert good.wait_for(
            lambda: sg.state.good is not None and on_screen(sg).data["object"]["mass"] == 2.5 and not sg.worker.busy(),
            20,
        )
        assert on_screen(sb).data["object"]["mass"] != 2.5
    out, err = capfd.readouterr()
    print(f"\nclosed with {bad.error.rcvd.code}; {len(out) + len(err)} characters of output")
    assert len(out) + len(err) < 20_000  # the value was never printed (it was 405 MiB of stderr)


@pytest.mark.parametrize("value", [b"\x00" * 300_000, "9" * 300_000, [1.0] * 50_000, {"a": 1}, None])
def test_a_mistyped_or_huge_gui_value_is_dropped_with_a_short_log_line(caplog, value):
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        caplog.set_level(logging.WARNING)
        mass = on_screen(s).data["object"]["mass"]
        c.send_raw(
            msgspec.msgpack.encode(
                {"type": "GuiUpdateMessage", "uuid": s.panel.mass._impl.uuid, "updates": {"value": value}}
            )
        )
        assert c.wait_for(lambda: s.guard.refused_gui_updates == 1, 10)
        assert s.wait_idle(60) and on_screen(s).data["object"]["mass"] == mass
        c.gui_update(s.panel.mass._impl.uuid, value=mass + 1.0)  # the browser still works
        assert c.wait_for(lambda: on_screen(s).data["object"]["mass"] == mass + 1.0 and not s.worker.busy(), 20)
    lines = [r.getMessage() for r in caplog.records]
    assert any("ignored a GUI update" in m for m in lines)
    assert max(len(m) for m in lines) < 1000, max(lines, key=len)[:300]


def test_gui_update_rules():
    assert gui_update_problem(1.0, {"value": 2}) is None
    assert gui_update_problem(1.0, {"value": "2"}) == "a str for a number"
    assert gui_update_problem(1.0, {"value": True}) is not None
    assert gui_update_problem((0.0, 0.0, 0.0), {"value": [1, 2, 3]}) is None
    assert gui_update_problem((0.0, 0.0, 0.0), {"value": [1, 2]}) == "not 3 numbers"
    assert gui_update_problem("a", {"value": "b" * 2000}) is not None
    assert "may not be set" in (gui_update_problem(1.0, {"label": "x"}) or "")
    assert "may not be set" in (gui_update_problem(1.0, {"value": 1.0, "_impl": None}) or "")
    assert gui_update_problem(False, {"value": True}) is None
    assert gui_update_problem(1.0, {"value": float("nan")}) is not None
    assert gui_update_problem(3, {"value": float("inf")}) is not None
    assert gui_update_problem((0.0, 0.0, 0.0), {"value": [1.0, float("inf"), 0.0]}) is not None


# ---- 12: what a message may set, and uploads


def test_a_message_sets_no_property_but_value():
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        impl = s.panel.mass._impl
        props, callbacks, mass = impl.props, list(impl.update_cb), on_screen(s).data["object"]["mass"]
        c.gui_update(impl.uuid, props="pwned")  # each of these is an attribute viser would set
        c.gui_update(impl.uuid, value=mass + 2.0, removed=True)
        c.gui_update(impl.uuid, update_cb=[])
        c.gui_update(impl.uuid, is_button=True)
        assert c.wait_for(lambda: s.guard.refused_gui_updates == 4, 10)
        assert s.wait_idle(60)
        assert impl.props is props and impl.update_cb == callbacks and not impl.removed and not impl.is_button
        assert on_screen(s).data["object"]["mass"] == mass


@pytest.mark.parametrize(
    "size, parts, words",
    [
        (803, 10**12, "1000000000000 parts for 803 bytes"),
        (-5, 1, "negative size (-5 bytes"),
        (100, 0, "100 bytes in 0 parts"),
        (0, 0, "empty"),
        (2**40, 3, f"{2**40} bytes"),
    ],
)
def test_upload_refusals_tell_the_sizes_as_announced(size, parts, words):
    assert words in (upload_start_problem(size, parts) or "")
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        states = s.client.gui._current_file_upload_states
        c.upload(s.panel.upload_mesh._impl.uuid, "m.stl", b"", declared_size=size, parts=parts)
        assert c.wait_for(lambda: any(words in b for b in refusals(c)), 10), c.notifications
        assert not states
        print(f"\n{refusals(c)[-1]}")


def test_unfinished_uploads_are_capped_across_browsers():
    with running_planner() as planner:
        planner.upload_budget.limit = 3 * 1024 * 1024
        (a, b), (sa, sb) = connect(planner, 2)
        mib2 = 2 * 1024 * 1024
        a.upload(sa.panel.upload_mesh._impl.uuid, "a.stl", b"", declared_size=mib2, parts=4)  # parts never sent
        assert a.wait_for(lambda: planner.upload_budget.used == mib2, 10)
        b.upload(sb.panel.upload_mesh._impl.uuid, "b.stl", b"", declared_size=mib2, parts=4)
        assert b.wait_for(lambda: any("other uploads" in m for m in refusals(b)), 10)
        assert not sb.client.gui._current_file_upload_states
        a.close()  # browser a leaves: its reservation goes with it
        assert b.wait_for(lambda: planner.upload_budget.used == 0, 10)
        b.upload(sb.panel.upload_mesh._impl.uuid, "b.stl", b"", declared_size=mib2, parts=4)
        assert b.wait_for(lambda: planner.upload_budget.used == mib2, 10)
        print(f"\n{refusals(b)}")


def test_a_completed_upload_releases_its_reservation():
    import io

    import trimesh

    buf = io.BytesIO()
    trimesh.creation.box((1.0, 1.0, 0.5)).export(buf, file_type="stl")
    with running_planner() as planner:
        (c,), (s,) = connect(planner)
        c.upload(s.panel.upload_mesh._impl.uuid, "box.stl", buf.getvalue(), part_size=300)
        assert c.wait_for(lambda: s.state.uploaded_mesh is not None and not s.worker.busy(), 30)
        assert planner.upload_budget.used == 0 and not refusals(c)


# ---- 11: drag floods


def test_a_drag_flood_is_rate_limited_and_another_browser_is_served(monkeypatch: pytest.MonkeyPatch) -> None:
    import app.web.flood

    wire = [0.0]

    def wire_clock() -> float:  # the message guard's clock: 10 ms a message, under its rate however fast the flood
        wire[0] += 0.01
        return wire[0]

    # the drag limiter is what is tested here; the guard that disconnects a flooder is tests/app/test_flood.py's
    monkeypatch.setattr(app.web.flood, "CLOCK", wire_clock)
    with running_planner() as planner:
        (fc, vc), (fs, vs) = connect(planner, 2)
        pose = on_screen(fs).pose
        point = pose.to_world(np.array([0.3, 0.6, 0.0]))
        handler = fs.drag.callback(0)
        ticks = [0.0]

        def clock() -> float:  # the limiter's own clock: 1 ms a reading, whatever the machine's speed
            ticks[0] += 1e-3
            return ticks[0]

        fs.drag.limit = RateLimit(clock=clock)

        async def burst(n: int) -> float:
            await handler(drag_event(fs, "start", point))
            t = ticks[0]
            for _ in range(n):
                await handler(drag_event(fs, "update", point))
            return ticks[0] - t

        n = 3000
        # seconds on the fake clock above (a count of its readings), never the machine's time
        ticked = asyncio.run_coroutine_threadsafe(burst(n), planner.server._event_loop).result(60)
        m = fs.metrics
        accepted = m.drag_events - m.dropped_drags
        allowed = DRAG_BURST + MAX_DRAG_RATE * ticked + 1
        assert m.drag_events == n
        assert accepted <= allowed
        assert m.dropped_drags >= n - allowed

        # a flood over the wire while the other browser edits: every edit of the other browser is solved
        stop = threading.Event()
        sent = [0]

        def flood() -> None:  # as fast as the socket takes them, until the other browser's edits are done
            while not stop.is_set():
                fc.drag(
                    "/object/fingers/0/sphere",
                    "update",
                    point + np.array([0.0, 0.0, 0.0001 * (sent[0] % 7)]),
                    owner=str(fs.client.client_id),
                )
                sent[0] += 1

        t = threading.Thread(target=flood)
        t.start()
        try:
            wait_until(lambda: m.drag_events > n, 60, "the flood to reach the server")
            for k in range(4):
                value = 0.3 + 0.05 * k
                vc.gui_update(vs.panel.env_mu._impl.uuid, value=value)
                assert vc.wait_for(functools.partial(_floor_mu_is, vs, value), 60), (
                    "the flood held up the other browser"
                )
            assert t.is_alive(), "the flood stopped before the other browser's edits were answered"
        finally:
            stop.set()
            t.join(30)
        assert fc.error is None
        asyncio.run_coroutine_threadsafe(handler(drag_event(fs, "end", point)), planner.server._event_loop).result(10)
        assert fs.wait_idle(30) and fs.ui.dragging is None  # an end is never dropped
        print(
            f"\nburst: {n} updates in {ticked * 1e3:.0f} ms of the fake clock, {accepted} processed; over the wire "
            f"{m.drag_events - n} more, {m.dropped_drags} dropped in all, {fs.worker.ran} solves"
        )


# ---- 14: Origin, Host, token


def fake_request(path: str = "/", **headers: str) -> Any:
    return SimpleNamespace(path=path, headers={k.replace("_", "-"): v for k, v in headers.items()})


def test_access_rules():
    loop = Access(None, loopback=True)
    assert loop.refusal(fake_request(Host="127.0.0.1:8080")) is None
    assert loop.refusal(fake_request(Host="127.0.0.1:8080", Origin="http://127.0.0.1:8080")) is None
    assert loop.refusal(fake_request(Host="localhost:8080", Origin="http://localhost:8080")) is None
    assert "another origin" in (loop.refusal(fake_request(Host="127.0.0.1:8080", Origin="https://evil.example")) or "")
    assert "another origin" in (loop.refusal(fake_request(Host="127.0.0.1:8080", Origin="null")) or "")
    # DNS rebinding: a foreign name resolving to 127.0.0.1, its page of the same "origin"
    assert "localhost" in (
        loop.refusal(fake_request(Host="evil.example:8080", Origin="http://evil.example:8080")) or ""
    )
    tok = Access("s3cret", loopback=False)
    assert "token" in (tok.refusal(fake_request(Host="10.0.0.2:8080")) or "")
    assert tok.refusal(fake_request("/?token=s3cret", Host="10.0.0.2:8080")) is None
    assert tok.refusal(fake_request(Host="10.0.0.2:8080", Cookie=f"{TOKEN_COOKIE}=s3cret")) is None
    assert "token" in (tok.refusal(fake_request(Host="10.0.0.2:8080", Cookie=f"{TOKEN_COOKIE}=guess")) or "")
    assert "another origin" in (
        tok.refusal(fake_request("/?token=s3cret", Host="10.0.0.2:8080", Origin="http://evil.example")) or ""
    )
    assert is_loopback("::1") and is_loopback("127.0.0.2") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("10.0.0.2") and not is_loopback("evil.example")
    assert host_of("[::1]:8080") == "::1" and host_of("a.b:1") == "a.b"


def handshake(port: int, path: str = "/", **kw: Any) -> int:
    """The HTTP status of a websocket handshake with the planner (101 when it is accepted)."""
    try:
        with ws_connect(
            f"ws://127.0.0.1:{port}{path}",
            subprotocols=[Subprotocol(PROTOCOL)],
            open_timeout=10,
            **kw,
        ):
            return 101
    except InvalidStatus as exc:
        return exc.response.status_code


def test_a_page_of_another_origin_cannot_open_the_planner():
    with running_planner() as planner:
        port = planner.port
        assert planner.token is None and "token" not in planner.url
        assert handshake(port) == 101
        assert handshake(port, origin=f"http://127.0.0.1:{port}") == 101
        assert handshake(port, origin="http://evil.example") == 403
        assert handshake(port, origin=f"http://localhost:{port + 1}") == 403


def test_beyond_loopback_a_token_is_needed():
    with running_planner(auth=True) as planner:
        port, token = planner.port, planner.token
        assert token and f"?token={token}" in planner.url
        assert handshake(port) == 403
        assert handshake(port, f"/?token={token}x") == 403
        assert handshake(port, f"/?token={token}") == 101
        # the page opened with the printed URL sets the cookie the page's own websocket sends back
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/?token={token}", timeout=10) as resp:
            cookie = resp.headers["Set-Cookie"]
        assert cookie.startswith(f"{TOKEN_COOKIE}={token};") and "HttpOnly" in cookie and "SameSite=Strict" in cookie
        assert handshake(port, additional_headers={"Cookie": f"{TOKEN_COOKIE}={token}"}) == 101
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10) as resp:  # the static page: public
            assert resp.status == 200 and resp.headers["Set-Cookie"] is None


def test_listening_on_every_interface_needs_a_token_unless_no_auth():
    from app.web.server import Planner

    for auth, needs in ((None, True), (False, False)):
        planner = Planner(host="0.0.0.0", port=0, auth=auth)
        try:
            assert (planner.token is not None) == needs
            assert ("?token=" in planner.url) == needs
            assert (handshake(planner.port) == 403) == needs
        finally:
            planner.stop()
