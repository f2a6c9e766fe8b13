"""Hostile requests to the planner's server: tokens it cannot compare, Host names DNS could rebind."""

from __future__ import annotations

import gc
import logging
import socket
import threading
import urllib.request
import weakref
from types import SimpleNamespace
from typing import Any

import pytest
import viser
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect as ws_connect
from websockets.typing import Subprotocol

from app.web.admission import CLOSE_FULL, FULL_TITLE, Admission, full_message
from app.web.security import TOKEN_COOKIE, Access, is_ip_literal
from tests.app_harness import connect, running_planner
from tests.helpers import wait_until
from tests.viser_client import ViserWsClient

PROTOCOL = f"viser-v{viser.__version__}"


def fake_request(path: str = "/", **headers: str) -> Any:
    return SimpleNamespace(path=path, headers={k.replace("_", "-"): v for k, v in headers.items()})


def handshake(port: int, path: str = "/", **kw: Any) -> int:
    """The HTTP status of a websocket handshake with the planner (101 when it is accepted)."""
    try:
        with ws_connect(f"ws://127.0.0.1:{port}{path}", subprotocols=[Subprotocol(PROTOCOL)], open_timeout=10, **kw):
            return 101
    except InvalidStatus as exc:
        return exc.response.status_code


def raw_handshake(port: int, path: str = "/", host: str | None = None, extra: tuple[str, ...] = ()) -> int:
    """The status of a websocket handshake sent by hand (any Host header, or two)."""
    lines = [f"GET {path} HTTP/1.1", f"Host: {host or f'127.0.0.1:{port}'}", *extra]
    lines += ["Upgrade: websocket", "Connection: Upgrade", "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ=="]
    lines += ["Sec-WebSocket-Version: 13", f"Sec-WebSocket-Protocol: {PROTOCOL}", "", ""]
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
        sock.sendall("\r\n".join(lines).encode("latin-1"))
        status_line = sock.makefile("rb").readline().decode("latin-1")
    return int(status_line.split()[1])


# ---- tokens beyond ASCII


def test_a_token_beyond_ascii_is_refused_not_an_error():
    tok = Access("s3cret", loopback=False)
    for bad in ("/?token=%C3%A9", "/?token=%FF%FE", "/?token=%ED%A0%80"):
        assert "token" in (tok.refusal(fake_request(bad, Host="10.0.0.2:8080")) or ""), bad
    assert "token" in (tok.refusal(fake_request(Host="10.0.0.2:8080", Cookie=f"{TOKEN_COOKIE}=\u00e9")) or "")


def test_a_non_ascii_token_gets_403_and_no_traceback_in_the_log(caplog):
    caplog.set_level(logging.INFO)
    with running_planner(auth=True) as planner:
        port, token = planner.port, planner.token
        for _ in range(20):
            assert handshake(port, "/?token=%C3%A9") == 403
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/?token=%C3%A9", timeout=10) as resp:
            assert resp.status == 200 and resp.headers["Set-Cookie"] is None  # the static page, no cookie
        assert handshake(port, f"/?token={token}") == 101
    server = [r for r in caplog.records if not r.name.startswith("websockets.client")]
    assert not [r for r in server if r.exc_info], "a refused token logged a traceback"
    assert not [r for r in server if r.levelno >= logging.ERROR]


def test_a_request_the_checks_cannot_read_gets_400():
    class Headers(dict):
        def get(self, key: str, default: Any = None) -> Any:
            if key == "Host":
                raise UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte")
            return super().get(key, default)

    class Connection:
        def respond(self, status: Any, text: str) -> tuple[int, str]:
            return int(status), text

    process = Access("s3cret", loopback=False).process_request(None)
    status, _ = process(Connection(), SimpleNamespace(path="/", headers=Headers(Upgrade="websocket")))
    assert status == 400


# ---- the Host without a token beyond loopback


def test_no_auth_beyond_loopback_answers_only_to_addresses_and_given_names():
    open_ = Access(None, loopback=False, allowed_hosts=frozenset({"lab-pc"}))
    for host in ("10.0.0.2:8080", "192.168.1.5", "[fe80::1]:8080", "localhost:8080", "lab-pc:8080", "LAB-PC.:80"):
        assert open_.refusal(fake_request(Host=host, Origin=f"http://{host}")) is None, host
    # DNS rebinding: a foreign name made to resolve to this machine, its page of the same "origin"
    reason = open_.refusal(fake_request(Host="evil.example:8080", Origin="http://evil.example:8080"))
    assert reason is not None and "--allow-host" in reason
    assert open_.refusal(fake_request(Host="")) is not None
    assert is_ip_literal("::") and is_ip_literal("[::1]") and not is_ip_literal("evil.example")


def test_no_auth_on_every_interface_refuses_a_rebound_name():
    from app.web.server import Planner

    planner = Planner(host="0.0.0.0", port=0, auth=False, admission=Admission(allowed_hosts=("Lab-PC",)))
    try:
        port = planner.port
        assert planner.token is None
        assert handshake(port) == 101  # Host 127.0.0.1
        assert raw_handshake(port, host=f"evil.example:{port}") == 403
        assert raw_handshake(port, host=f"lab-pc:{port}") == 101
        assert raw_handshake(port) == 101
    finally:
        planner.stop()


def test_two_host_headers_get_400_not_500():
    with running_planner() as planner:
        assert raw_handshake(planner.port, extra=(f"Host: 127.0.0.1:{planner.port}",)) == 400


# ---- a cap on browsers, memory returned


def test_a_browser_beyond_the_cap_is_told_why_and_closed():
    with running_planner(admission=Admission(max_sessions=2)) as planner:
        clients, _ = connect(planner, 2)
        extra = ViserWsClient(planner.port)
        try:
            assert extra.wait_for(lambda: extra.error is not None, 30), "the third browser was not closed"
            assert isinstance(extra.error, ConnectionClosed) and extra.error.rcvd is not None
            assert extra.error.rcvd.code == CLOSE_FULL and FULL_TITLE in extra.error.rcvd.reason
            assert [b for t, b in extra.notifications if t == FULL_TITLE] == [full_message(2)]
            assert len(planner.sessions) == 2 and all(c.error is None for c in clients)
        finally:
            extra.close()
        clients[0].close()
        wait_until(lambda: len(planner.sessions) == 1, 30, "the browser that left to be gone")
        more, _ = connect(planner, 1)  # a place is free again
        for c in clients[1:] + more:
            c.close()


def test_a_session_that_left_is_freed_and_memory_handed_back(monkeypatch):
    import app.web.server as server_module

    released = threading.Event()

    def release() -> None:
        server_module.release_memory.__wrapped__()  # type: ignore[attr-defined]
        released.set()

    real = server_module.release_memory
    release.__wrapped__ = real  # type: ignore[attr-defined]
    monkeypatch.setattr(server_module, "release_memory", release)
    with running_planner() as planner:
        clients, sessions = connect(planner, 1)
        gone = weakref.ref(sessions[0])
        del sessions
        clients[0].close()
        assert released.wait(30), "no memory was handed back after the browser left"
        gc.collect()
        assert gone() is None, "the session of a browser that left is still referenced"


def test_the_cap_is_bounded():
    for bad in (0, -1, 10**6, True, 2.5):
        with pytest.raises(ValueError, match="max_sessions"):
            Admission(max_sessions=bad)  # type: ignore[arg-type]
