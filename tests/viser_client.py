"""A bare websocket client of a viser server, for tests that need many browsers without Chromium.

It speaks viser's wire protocol (the one the browser speaks): it connects
with the ``viser-v<version>`` subprotocol, reports a camera (viser counts a
client as connected after its first camera message), reads and decodes every
window of messages the server sends, and can send any client -> server
message (drags, GUI updates, file uploads) exactly as the browser would.

It keeps what a test needs to check: the latest content of every GUI element
by uuid (the plan panel's HTML, for instance), every notification shown, and
how many messages arrived.
"""

from __future__ import annotations

import functools
import threading
import time
import uuid as uuid_mod
from collections.abc import Callable
from typing import Any, Literal

import msgspec
import numpy as np
import viser
import zstandard
from viser import _messages as M
from websockets.sync.client import ClientConnection, connect

#: A camera looking at the origin from the front right, above (like the planner's own view).
DEFAULT_CAMERA = dict(
    wxyz=(1.0, 0.0, 0.0, 0.0),
    position=(3.0, -4.4, 2.9),
    fov=0.785,
    near=0.01,
    far=1000.0,
    image_height=900,
    image_width=1400,
    look_at=(0.0, 0.0, 0.0),
    up_direction=(0.0, 0.0, 1.0),
)


def encode(message: M.Message) -> bytes:
    """The bytes the browser sends for ``message`` (msgpack of its serializable dict)."""
    return msgspec.msgpack.encode(message.as_serializable_dict())


def decode_window(raw: bytes) -> list[dict[str, Any]]:
    """The messages of one server -> client window (binary arrays left as placeholders)."""
    inner_len = int.from_bytes(raw[0:8], "little")
    comp_len = int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + comp_len], max_output_size=inner_len)
    return list(msgspec.msgpack.decode(inner)["messages"])


class ViserWsClient:
    """One fake browser.  ``ViserWsClient(port)`` connects; ``close()`` disconnects."""

    def __init__(
        self,
        port: int,
        *,
        camera: dict[str, Any] | None = None,
        host: str = "127.0.0.1",
        on_message: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        self.url = f"ws://{host}:{port}"
        self.lock = threading.Lock()
        self.contents: dict[str, str] = {}  # GUI uuid -> latest "content" (HTML, markdown)
        self.notifications: list[tuple[str, str]] = []
        self.messages = 0
        self.windows = 0
        self.bytes = 0
        self.last_message_time = 0.0
        self.error: BaseException | None = None
        #: notified after every window received (``wait_for`` wakes on it)
        self._arrived = threading.Condition()
        self._on_message = on_message
        self._ws: ClientConnection = connect(
            self.url,
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None,
            open_timeout=10,
        )
        self._send_lock = threading.Lock()
        self._closed = False
        self._thread = threading.Thread(target=self._reader, daemon=True, name="viser-ws-client")
        self._thread.start()
        self.send(M.ViewerCameraMessage(**(camera or DEFAULT_CAMERA)))

    # ---- sending

    def send(self, message: M.Message) -> None:
        with self._send_lock:
            self._ws.send(encode(message))

    def send_raw(self, data: bytes) -> None:
        with self._send_lock:
            self._ws.send(data)

    def drag(self, name: str, phase: Literal["start", "update", "end"], point: Any, owner: str) -> None:
        """A drag message on scene node ``name`` with the pointer at world ``point``."""
        x, y, z = (float(v) for v in np.asarray(point, dtype=float))
        p = (x, y, z)
        self.send(
            M.SceneNodeDragMessage(
                phase=phase,
                name=name,
                instance_index=None,
                start_position=p,
                start_screen_pos=(0.0, 0.0),
                end_position=p,
                end_screen_pos=(0.0, 0.0),
                button="left",
                modifier=None,
                owner=owner,
            )
        )

    def gui_update(self, uuid: str, **updates: Any) -> None:
        self.send(M.GuiUpdateMessage(uuid, updates))

    def upload(
        self,
        component_uuid: str,
        filename: str,
        content: bytes,
        *,
        declared_size: int | None = None,
        part_size: int = 512 * 1024,
        parts: int | None = None,
    ) -> str:
        """Upload a file through an upload button, in parts like the browser (sizes may be lied about)."""
        transfer = uuid_mod.uuid4().hex
        chunks = [content[i : i + part_size] for i in range(0, len(content), part_size)]
        self.send(
            M.FileTransferStartUpload(
                source_component_uuid=component_uuid,
                transfer_uuid=transfer,
                filename=filename,
                mime_type="application/octet-stream",
                part_count=len(chunks) if parts is None else parts,
                size_bytes=len(content) if declared_size is None else declared_size,
            )
        )
        for k, c in enumerate(chunks):
            self.send(
                M.FileTransferPart(
                    source_component_uuid=component_uuid, transfer_uuid=transfer, part_index=k, content=c
                )
            )
        return transfer

    # ---- receiving

    def _reader(self) -> None:
        try:
            for raw in self._ws:
                assert isinstance(raw, bytes)
                msgs = decode_window(raw)
                with self.lock:
                    self.windows += 1
                    self.bytes += len(raw)
                    self.messages += len(msgs)
                    self.last_message_time = time.monotonic()
                    for m in msgs:
                        self._record(m)
                if self._on_message is not None:
                    for m in msgs:
                        self._on_message(m)
                with self._arrived:
                    self._arrived.notify_all()
        except Exception as exc:  # connection closed by either side
            if not self._closed:
                self.error = exc
        with self._arrived:
            self._arrived.notify_all()

    def _record(self, m: dict[str, Any]) -> None:
        t = m.get("type")
        if t == "GuiUpdateMessage" and "content" in m.get("updates", {}):
            self.contents[m["uuid"]] = m["updates"]["content"]
        elif isinstance(m.get("props"), dict) and "content" in m["props"] and "uuid" in m:
            self.contents[m["uuid"]] = m["props"]["content"]
        if t in ("NotificationShowMessage", "NotificationUpdateMessage"):
            self.notifications.append((m["props"]["title"], m["props"]["body"]))

    def content(self, uuid: str) -> str:
        with self.lock:
            return self.contents.get(uuid, "")

    def wait_for(self, predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
        """True once ``predicate()`` holds, False after ``timeout`` seconds.

        Woken by every window this browser receives; a predicate on the server's side (a worker busy, a
        session's state) changes without a message, so it is also looked at again every 20 ms.  The
        timeout only bounds a failing test.
        """
        deadline = time.monotonic() + timeout
        while not predicate():
            left = deadline - time.monotonic()
            if left <= 0:
                return bool(predicate())
            with self._arrived:
                seen = self.windows
                self._arrived.wait_for(functools.partial(self._another_window, seen), min(left, 0.02))
        return True

    def _another_window(self, seen: int) -> bool:
        return self.windows != seen

    def close(self) -> None:
        self._closed = True
        try:
            self._ws.close()
        except Exception:
            pass
        self._thread.join(5)
