"""The planner's only door into viser's private parts (viser 1.1): each use says what it reaches and why.

Everything else in the app uses viser's public API.  What viser does not
offer publicly, and the planner needs:

- checks in front of the handlers of a browser's messages (GUI updates, file
  transfers): viser has no hook before its own handlers run
  (``wrap_incoming``, ``message_kinds``);
- the state of a file transfer in progress (bytes so far): viser keeps it
  private until ``on_upload`` fires (``upload_states``);
- the GUI handle a message names (by uuid): viser has no public lookup
  (``input_handle``), and a handle's uuid, which is its element's id in the
  page (``element_id``: the page's style puts three buttons on one row);
- options of the websocket server (origin check, message size limit): viser
  passes none through (``serve_keywords``);
- a recording of one browser's scene (a ``.viser`` file for viser's static
  viewer): viser records only the scene shared by every browser
  (``client_scene_serializer``).

If viser changes any of these, the functions return None / False and the
planner logs a warning (``app.web.uploads``) or keeps viser's defaults.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
import threading
from collections.abc import Callable, Iterator
from typing import Any

import websockets.asyncio.server

#: A message handler of viser's websocket connection (sync or async).
Handler = Callable[..., Any]
#: Wraps a handler: takes viser's own, returns the one to run instead.
Wrapper = Callable[[Handler], Handler]


def message_kinds() -> dict[str, type]:
    """Return viser's message classes the planner guards, by the name of the GUI API method that handles each.

    (``viser._messages`` is private: the classes name what a browser sent.)
    """
    from viser import _messages as M

    return {
        "_handle_gui_updates": M.GuiUpdateMessage,
        "_handle_file_transfer_start": M.FileTransferStartUpload,
        "_handle_file_transfer_part": M.FileTransferPart,
    }


def upload_states(gui: Any) -> dict[str, Any] | None:
    """Return the transfers in progress of a browser's GUI (transfer uuid -> its state), None if viser changed.

    (``GuiApi._current_file_upload_states``: viser collects a file's parts there
    before ``on_upload`` fires; the planner needs the bytes received so far.)
    """
    states = getattr(gui, "_current_file_upload_states", None)
    return states if isinstance(states, dict) else None


def input_handle(gui: Any, uuid: str) -> Any:
    """Return the GUI input handle a browser's message names by ``uuid`` (None if there is none).

    (``GuiApi._gui_input_handle_from_uuid``: viser's own map from a message's
    uuid to the handle; there is no public lookup.)
    """
    handles = getattr(gui, "_gui_input_handle_from_uuid", None)
    return handles.get(uuid) if isinstance(handles, dict) else None


def element_id(handle: Any) -> str | None:
    """Return the id of a GUI handle's element in the page (its uuid; None if viser changed).

    (``handle._impl.uuid``: viser renders a button as ``<button id=UUID>`` and has no public accessor.)
    """
    uuid = getattr(getattr(handle, "_impl", None), "uuid", None)
    return uuid if isinstance(uuid, str) else None


def wrap_incoming(client: Any, wrappers: dict[str, Wrapper]) -> list[str] | None:
    """Wrap viser's handlers of a browser's messages; the names of those not found (None if viser changed).

    ``wrappers`` maps the name of a GUI API handler (``message_kinds``) to its
    wrapper.  (``ClientHandle._websock_connection._incoming_handlers``: the
    connection's handler lists by message class, where viser registers its GUI
    API's bound methods; wrapping them is the only way to check a message
    before viser acts on it.)
    """
    conn = getattr(client, "_websock_connection", None)
    handlers = getattr(conn, "_incoming_handlers", None)
    if not isinstance(handlers, dict):
        return None
    gui = client.gui
    missing = []
    for name, cls in message_kinds().items():
        if name not in wrappers:
            continue
        cbs = handlers.get(cls, [])
        k = next(
            (
                j
                for j, cb in enumerate(cbs)
                if getattr(cb, "__self__", None) is gui and getattr(cb, "__name__", "") == name
            ),
            None,
        )
        if k is None:
            missing.append(name)
            continue
        cbs[k] = wrappers[name](cbs[k])
    return missing


def client_scene_serializer(client: Any) -> Any:
    """Start recording one browser's scene; its serializer (``insert_sleep``, ``serialize``), None if viser changed.

    (``ViserServer.get_scene_serializer`` records the shared scene only; this is the
    same on the browser's own connection, ``ClientHandle._websock_connection``: its
    message serializer, started under the connection's ``_record_lock`` with the
    browser's scene as it stands, the shared scene's first: the messages of the
    server's ``_websock_server._broadcast_buffer`` (reached through
    ``ClientHandle._viser_server``) and of the connection's own buffer, each put in
    with the serializer's ``_insert_message``, as viser's own serializer starts.)
    """
    conn = getattr(client, "_websock_connection", None)
    server = getattr(getattr(client, "_viser_server", None), "_websock_server", None)
    start = getattr(conn, "get_message_serializer", None)
    lock = getattr(conn, "_record_lock", None)
    if conn is None or start is None or lock is None:
        return None
    buffers = [b for b in (getattr(server, "_broadcast_buffer", None), conn.get_message_buffer()) if b is not None]
    with lock:
        serializer = start(filter=lambda message: bool(getattr(message, "include_in_scene_serialization", False)))
        for buffer in buffers:
            with buffer.buffer_lock:
                messages = list(buffer.message_from_id.values())
            for message in messages:
                serializer._insert_message(message)
        _record_camera(client, serializer)
    return serializer


def _vec3(v: Any) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _record_camera(client: Any, serializer: Any) -> None:
    """Record the browser's camera, not sent again (the recording opens on the user's view; when it is known).

    (``viser._messages.SetCamera*Message``: the camera a ``.viser`` file starts with, put in with the
    serializer's ``_insert_message``, which sends nothing to the browser.)
    """
    from viser import _messages as M

    cam = client.camera
    try:
        position, look_at, up = (_vec3(x) for x in (cam.position, cam.look_at, cam.up_direction))
    except AssertionError:  # the browser has not reported its camera yet: the static viewer's own then
        return
    serializer._insert_message(M.SetCameraUpDirectionMessage(up))
    serializer._insert_message(M.SetCameraLookAtMessage(look_at))
    serializer._insert_message(M.SetCameraPositionMessage(position))


def close_connection(server: Any, client_id: int, code: int, reason: str, timeout: float = 5.0) -> bool:
    """Close one browser's websocket with ``code`` and ``reason`` once what was queued for it is sent.

    viser 1.1 offers only ``disconnect_all_clients``.  The messages queued for
    the browser (a notification saying why) go out first: the close waits,
    on viser's event loop, until the browser's message buffer has handed them
    to the connection (at most ``timeout`` seconds).  From any thread; False
    when the browser is gone already.  (It reaches the websocket server's
    ``_websock_server``, its ``_background_event_loop``, ``_client_state_from_id``
    (the browser's outgoing ``message_buffer``, whose ``message_counter`` and
    ``generator_cursors`` tell what has been handed on) and
    ``_live_connections`` (the browser's websocket): viser has no public way
    to close one browser.)
    """
    infra = server._websock_server
    loop = infra._background_event_loop
    state = infra._client_state_from_id.get(client_id)
    if loop is None or state is None:
        return False
    buffer = state.message_buffer
    target = buffer.message_counter - 1

    async def close() -> None:
        deadline = loop.time() + timeout
        while buffer.generator_cursors.get(client_id, -1) < target and loop.time() < deadline:
            await asyncio.sleep(0.01)
        for _ in range(3):  # the producer sends the window it was just handed
            await asyncio.sleep(0)
        connection = infra._live_connections.get(client_id)
        if connection is not None:
            await connection.close(code, reason[:120])

    asyncio.run_coroutine_threadsafe(close(), loop)
    return True


# ---- options of viser's websocket server

_lock = threading.Lock()
_pending: Callable[[dict[str, Any]], None] | None = None


def _dual_stack_socket(port: int) -> socket.socket:
    """Return a listening socket on ``[::]:port`` that takes IPv4 too (``IPV6_V6ONLY`` off); OSError if taken."""
    sock = socket.socket(socket.AF_INET6, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 0)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(("::", port))
        sock.listen(128)
    except OSError:
        sock.close()
        raise
    return sock


class _ServerModule:
    """``websockets.asyncio.server`` as viser's infra sees it: ``serve`` with the pending keywords added."""

    def __getattr__(self, name: str) -> Any:
        return getattr(websockets.asyncio.server, name)

    @staticmethod
    def serve(handler: Any, *args: Any, **kwargs: Any) -> Any:
        """Call ``websockets.asyncio.server.serve`` after the pending hook has edited its keywords."""
        if _pending is not None:
            _pending(kwargs)
        if kwargs.pop("dual_stack", False) and len(args) >= 2:  # the hook asked for IPv6 and IPv4 on one port
            return websockets.asyncio.server.serve(handler, sock=_dual_stack_socket(int(args[1])), **kwargs)
        return websockets.asyncio.server.serve(handler, *args, **kwargs)


class _AsyncioModule:
    server = _ServerModule()

    def __getattr__(self, name: str) -> Any:
        return getattr(websockets.asyncio, name)


class _WebsocketsModule:
    asyncio = _AsyncioModule()

    def __getattr__(self, name: str) -> Any:
        return getattr(websockets, name)


@contextlib.contextmanager
def serve_keywords(edit: Callable[[dict[str, Any]], None]) -> Iterator[None]:
    """Build a ``viser.ViserServer`` inside this block: ``edit`` changes the keywords of its websocket server.

    (``viser.infra._infra.websockets``: the module viser's infra calls
    ``websockets.asyncio.server.serve`` from; it is swapped, once, for a
    stand-in that passes the keywords through ``edit`` -- one server is built
    at a time.)
    """
    global _pending
    from viser.infra import _infra

    with _lock:
        if not isinstance(_infra.websockets, _WebsocketsModule):
            _infra.websockets = _WebsocketsModule()  # type: ignore[assignment]
        _pending = edit
        try:
            yield
        finally:
            _pending = None


__all__ = [
    "Handler",
    "Wrapper",
    "close_connection",
    "element_id",
    "input_handle",
    "message_kinds",
    "serve_keywords",
    "upload_states",
    "wrap_incoming",
]
