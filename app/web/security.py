"""Who may drive the planner: the websocket's Origin and Host, a token beyond loopback, a message size limit.

A web page the user opens elsewhere must not be able to drive a planner
running on the user's machine.  Browsers send ``Origin`` on every websocket
handshake, so a handshake whose ``Origin`` is not the planner's own address
(``Host``) is refused.  Bound to loopback (127.0.0.1, ::1, localhost), the
handshake must also name a loopback host, which defeats DNS rebinding (a
foreign name that resolves to 127.0.0.1).  Bound beyond loopback, a
handshake must also carry the planner's token, as Jupyter does: the URL
printed at start carries ``?token=...``; the page served for it sets a
cookie (HttpOnly, SameSite=Strict) that the page's websocket sends back.
``--no-auth`` turns the token off; the Origin check stays, and beyond
loopback the handshake's ``Host`` must then be an IP address, a loopback
name, this machine's name or a name given with ``--allow-host`` (a name
made to resolve to this machine, DNS rebinding, is refused).  The page and
its scripts are viser's static client and are served to anyone.  A request
the checks cannot read (a token that is not ASCII, a broken header) is
refused with HTTP 400 and one line in the log, never an error page.

The planner also lowers viser's websocket message limit (50 MiB) to
``MAX_WS_MESSAGE_BYTES``: the largest message a browser sends the planner is
one part of an upload (512 KiB).

viser 1.1 passes neither option through: ``serve_options`` adds them to its
websocket server while a ``viser.ViserServer`` is being built
(``app.web.viser_adapter.serve_keywords``).
"""

from __future__ import annotations

import contextlib
import hmac
import http
import http.cookies
import ipaddress
import logging
import secrets
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any
from urllib.parse import parse_qs, urlsplit

from app.web.flood import ThrottledConnection
from app.web.viser_adapter import serve_keywords

#: Largest websocket message a browser may send [bytes]: one upload part (512 KiB) and its envelope.
MAX_WS_MESSAGE_BYTES = 1024 * 1024
TOKEN_COOKIE = "graspless_token"
log = logging.getLogger(__name__)

ProcessRequest = Callable[[Any, Any], Any]


def is_loopback(host: str) -> bool:
    """Whether a host name or address (without port) is this machine only."""
    name = host.strip().strip("[]").lower()
    if name in ("localhost", "localhost.") or name.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def host_of(netloc: str) -> str:
    """``host`` of ``host:port`` (``[::1]:8080`` -> ``::1``)."""
    netloc = netloc.strip()
    if netloc.startswith("["):
        return netloc[1:].split("]", 1)[0]
    return netloc.rsplit(":", 1)[0] if netloc.count(":") == 1 else netloc


def is_ip_literal(host: str) -> bool:
    """Whether a host (without port) is an IP address: a name DNS could rebind is not."""
    try:
        ipaddress.ip_address(host.strip().strip("[]"))
    except ValueError:
        return False
    return True


def new_token() -> str:
    """Return a fresh random token (URL-safe)."""
    return secrets.token_urlsafe(24)


@dataclass(frozen=True)
class Access:
    """The planner's access rule: ``token`` None means no token is needed (loopback, or ``--no-auth``)."""

    token: str | None
    loopback: bool
    max_message_bytes: int = MAX_WS_MESSAGE_BYTES
    #: host names (lower case) a handshake may name without a token beyond loopback, besides IP addresses
    allowed_hosts: frozenset[str] = frozenset()

    def _token_in(self, request: Any) -> str | None:
        query = parse_qs(urlsplit(request.path).query).get("token")
        if query:
            return query[0]
        cookie = http.cookies.SimpleCookie()
        try:
            cookie.load(request.headers.get("Cookie", ""))
        except http.cookies.CookieError:
            return None
        morsel = cookie.get(TOKEN_COOKIE)
        return morsel.value if morsel is not None else None

    def _token_ok(self, request: Any) -> bool:
        given = self._token_in(request)
        if self.token is None or given is None:
            return False
        # bytes: compare_digest refuses str with characters beyond ASCII (a token typed as %C3%A9)
        return hmac.compare_digest(given.encode("utf-8", "surrogatepass"), self.token.encode("utf-8"))

    def refusal(self, request: Any) -> str | None:
        """Say why a websocket handshake is refused (None: accepted)."""
        host = request.headers.get("Host", "")
        origin = request.headers.get("Origin")
        if origin is not None:
            o = urlsplit(origin)
            if o.scheme not in ("http", "https") or o.netloc.lower() != host.lower():
                return f"a page from another origin ({origin[:100]}) may not use this planner"
        if self.token is None:
            name = host_of(host)
            if self.loopback and not is_loopback(name):
                return f"this planner only answers to localhost (Host {host[:100]!r})"
            if not self.loopback and not self._host_allowed(name):
                return (
                    f"without a token this planner answers only to an IP address or a name it was given "
                    f"(Host {host[:100]!r}; see graspless serve --allow-host)"
                )
            return None
        if not self._token_ok(request):
            return "a token is needed: open the URL with ?token=... that `graspless serve` printed"
        return None

    def _host_allowed(self, name: str) -> bool:
        return is_ip_literal(name) or is_loopback(name) or name.lower().rstrip(".") in self.allowed_hosts

    def edit_serve_keywords(self, kwargs: dict[str, Any]) -> None:
        """Add the message size limit and the handshake checks to the keywords of the websocket server."""
        kwargs["max_size"] = self.max_message_bytes
        kwargs["create_connection"] = ThrottledConnection  # floods dropped, then closed (app.web.flood)
        kwargs["process_request"] = self.process_request(kwargs.get("process_request"))

    def process_request(self, inner: ProcessRequest | None) -> ProcessRequest:
        """Wrap viser's ``process_request``: the checks in front (websocket), the token cookie (page)."""

        def process(connection: Any, request: Any) -> Any:
            try:
                return checked(connection, request)
            except Exception as exc:  # a request the checks cannot read (two Host headers, a broken cookie)
                log.warning("refused a request the planner cannot read: %s", type(exc).__name__)
                return connection.respond(http.HTTPStatus.BAD_REQUEST, "the request cannot be read\n")

        def checked(connection: Any, request: Any) -> Any:
            if request.headers.get("Upgrade", "").lower() == "websocket":
                reason = self.refusal(request)
                if reason is not None:
                    return connection.respond(http.HTTPStatus.FORBIDDEN, reason + "\n")
                return None
            response = inner(connection, request) if inner is not None else None
            if response is not None and self.token is not None and self._token_ok(request):
                response.headers["Set-Cookie"] = f"{TOKEN_COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict"
            return response

        return process


def serve_options(access: Access, host: str = "127.0.0.1") -> contextlib.AbstractContextManager[None]:
    """Build a ``viser.ViserServer`` inside this block to give it ``access`` (one at a time).

    ``host`` ``::`` listens on every interface, IPv6 and IPv4 alike (asyncio
    alone would make it IPv6 only, and the printed ``localhost`` URL could
    then fail where localhost is 127.0.0.1).
    """

    def edit(kwargs: dict[str, Any]) -> None:
        access.edit_serve_keywords(kwargs)
        if host == "::":
            kwargs["dual_stack"] = True  # one socket for IPv6 and IPv4 (app.web.viser_adapter)

    return serve_keywords(edit)
