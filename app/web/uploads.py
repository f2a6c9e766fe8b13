"""The guard in front of viser's handlers for what a browser sends: GUI updates and file uploads.

viser (1.1) collects every part of an upload in memory before ``on_upload``
fires, with no limit of its own; it casts a GUI update's value with the
type of the handle (its error message, logged, holds the whole value), and
sets any property a message names.  ``MessageGuard.install`` puts a check in
front of viser's own handlers on the browser's connection (viser's private
``_incoming_handlers``; if they change, the planner logs a warning and falls
back to checking uploads once complete):

- a GUI update may only set ``value``, with the handle's type, at most
  ``MAX_GUI_ITEMS`` numbers or a string of at most ``MAX_GUI_CHARS``; anything
  else is dropped with a short log line;
- an upload must announce a size from 1 byte to ``MAX_UPLOAD_BYTES`` and a
  part count that fits it; a browser has at most ``MAX_ACTIVE_UPLOADS``
  unfinished, and all browsers together at most ``MAX_BUFFERED_UPLOAD_BYTES``
  (``UploadBudget``); a transfer that sends more than it announced is dropped.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app.state.uploads import MAX_UPLOAD_BYTES, MESH_TYPES, upload_limit_error

log = logging.getLogger(__name__)

#: Uploads one browser may have in flight at once (each is buffered in memory until complete).
MAX_ACTIVE_UPLOADS = 2
#: Bytes of unfinished uploads buffered for all browsers together.
MAX_BUFFERED_UPLOAD_BYTES = 4 * MAX_UPLOAD_BYTES
#: Numbers in one GUI value (a vector input has 3), characters in a string value (a menu entry).
MAX_GUI_ITEMS = 16
MAX_GUI_CHARS = 1000
#: The one GUI property a browser sets (viser's client sends only ``value``).
GUI_PROPS = frozenset({"value"})

Notify = Callable[[str, str], None]


def _mib(n: int) -> str:
    return f"{n / (1024 * 1024):.3g} MiB"


class UploadBudget:
    """The bytes of unfinished uploads of all browsers, reserved at the start of each transfer."""

    def __init__(self, limit: int = MAX_BUFFERED_UPLOAD_BYTES) -> None:
        self.limit = limit
        self._lock = threading.Lock()
        self._reserved: dict[tuple[int, str], int] = {}

    @property
    def used(self) -> int:
        with self._lock:
            return sum(self._reserved.values())

    def reserve(self, owner: int, transfer: str, size: int) -> bool:
        with self._lock:
            if sum(self._reserved.values()) + size > self.limit:
                return False
            self._reserved[(owner, transfer)] = size
            return True

    def release(self, owner: int, transfer: str) -> None:
        with self._lock:
            self._reserved.pop((owner, transfer), None)

    def release_all(self, owner: int) -> None:
        with self._lock:
            for key in [k for k in self._reserved if k[0] == owner]:
                del self._reserved[key]


def gui_update_problem(current: Any, updates: Any) -> str | None:
    """Why a browser's GUI update must not reach viser (None when it may): property names, type, size."""
    if not isinstance(updates, dict):
        return f"updates must be a mapping, got {type(updates).__name__}"
    for name in updates:
        if name not in GUI_PROPS:
            return f"property {str(name)[:40]!r} may not be set from the browser"
    if "value" not in updates:
        return None
    value = updates["value"]
    if isinstance(current, bool):
        return None if isinstance(value, bool) else f"a {type(value).__name__} for a checkbox or button"
    if isinstance(current, (int, float)):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok and not math.isfinite(value):
            return "a number that is not finite"
        return None if ok else f"a {type(value).__name__} for a number"
    if isinstance(current, str):
        if not isinstance(value, str):
            return f"a {type(value).__name__} for a text or menu"
        return None if len(value) <= MAX_GUI_CHARS else f"a text of {len(value)} characters (at most {MAX_GUI_CHARS})"
    if isinstance(current, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(current) or len(value) > MAX_GUI_ITEMS:
            return f"not {len(current)} numbers"
        ok = all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        return None if ok else "not all finite numbers"
    return f"the browser may not set a value of type {type(current).__name__}"


def upload_start_problem(size: Any, parts: Any) -> str | None:
    """Why an announced upload (``size_bytes``, ``part_count``) is refused before any part is buffered."""
    if not (isinstance(size, int) and isinstance(parts, int)) or isinstance(size, bool) or isinstance(parts, bool):
        return "the upload announces no valid size"
    if size < 0 or parts < 0:
        return f"the upload announces a negative size ({size} bytes in {parts} parts)"
    if size == 0:
        return "the file is empty"
    if parts == 0:
        return f"the upload announces {size} bytes in 0 parts"
    if size > MAX_UPLOAD_BYTES:
        return upload_limit_error("file", "file", size).reason
    if parts > size:
        return f"the upload announces {parts} parts for {size} bytes"
    return None


class MessageGuard:
    """One browser's checks in front of viser's GUI and upload handlers (see the module's docstring)."""

    def __init__(self, client: Any, budget: UploadBudget, notify: Notify) -> None:
        self.client = client
        self.budget = budget
        self.notify = notify
        self.refused_gui_updates = 0
        self._states: dict[str, Any] | None = None
        self._mine: dict[str, int] = {}  # transfer -> announced size

    def install(self) -> bool:
        """Wrap viser's handlers on this browser's connection; False if viser's internals changed."""
        from viser import _messages as M

        conn = getattr(self.client, "_websock_connection", None)
        gui = self.client.gui
        states = getattr(gui, "_current_file_upload_states", None)
        handlers = getattr(conn, "_incoming_handlers", None)
        wrappers = {
            M.GuiUpdateMessage: ("_handle_gui_updates", self._gui_wrapper),
            M.FileTransferStartUpload: ("_handle_file_transfer_start", self._start_wrapper),
            M.FileTransferPart: ("_handle_file_transfer_part", self._part_wrapper),
        }
        if not isinstance(states, dict) or not isinstance(handlers, dict):
            log.warning("viser internals changed: uploads are only size-checked once complete")
            return False
        self._states = states
        for cls, (name, wrap) in wrappers.items():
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
                log.warning("viser internals changed: no %s handler to guard", name)
                continue
            cbs[k] = wrap(cbs[k])
        return True

    def close(self) -> None:
        self.budget.release_all(id(self))

    # ---- GUI updates

    def _gui_wrapper(self, original: Callable[..., Any]) -> Callable[..., Any]:
        async def guarded(client_id: int, message: Any) -> None:
            handle = getattr(self.client.gui, "_gui_input_handle_from_uuid", {}).get(message.uuid)
            if handle is not None:
                problem = gui_update_problem(handle._impl.value, message.updates)
                if problem is not None:
                    self.refused_gui_updates += 1
                    log.warning("ignored a GUI update of browser %s: %s", client_id, problem[:200])
                    return
            await original(client_id, message)

        return guarded

    # ---- uploads

    def _refuse(self, filename: Any, reason: str) -> None:
        name = str(filename)[:80]
        what = "mesh file" if Path(name).suffix.lower().lstrip(".") in MESH_TYPES else "file"
        self.notify("Upload refused", f"{what} {name!r}: {reason}")

    def _start_wrapper(self, original: Callable[..., Any]) -> Callable[..., Any]:
        def guarded(client_id: int, message: Any) -> None:
            size, parts = message.size_bytes, message.part_count
            problem = upload_start_problem(size, parts)
            active = [k for k in self._mine if self._states is not None and k in self._states]
            self._mine = {k: self._mine[k] for k in active}
            if problem is None and len(active) >= MAX_ACTIVE_UPLOADS:
                problem = f"more than {MAX_ACTIVE_UPLOADS} uploads at once"
            if problem is None and not self.budget.reserve(id(self), str(message.transfer_uuid), int(size)):
                problem = (
                    f"the planner is receiving other uploads ({_mib(self.budget.used)} buffered, at most "
                    f"MAX_BUFFERED_UPLOAD_BYTES = {_mib(self.budget.limit)}); try again shortly"
                )
            if problem is not None:
                self._refuse(message.filename, problem)
                return
            self._mine[str(message.transfer_uuid)] = int(size)
            original(client_id, message)

        return guarded

    def _part_wrapper(self, original: Callable[..., Any]) -> Callable[..., Any]:
        def guarded(client_id: int, message: Any) -> None:
            transfer = str(message.transfer_uuid)
            states = self._states if self._states is not None else {}
            st = states.get(transfer)
            size = self._mine.get(transfer)
            if st is not None and size is not None:
                content = message.content
                got = int(st.get("transferred_bytes", 0)) + (len(content) if isinstance(content, bytes) else 0)
                if got > size:
                    states.pop(transfer, None)
                    self._finished(transfer)
                    self._refuse(st.get("filename", ""), f"it sends more than the {size} bytes it announced")
                    return
            original(client_id, message)
            if transfer in self._mine and transfer not in states:
                self._finished(transfer)

        return guarded

    def _finished(self, transfer: str) -> None:
        self._mine.pop(transfer, None)
        self.budget.release(id(self), transfer)


__all__ = [
    "MAX_ACTIVE_UPLOADS",
    "MAX_BUFFERED_UPLOAD_BYTES",
    "MessageGuard",
    "UploadBudget",
    "gui_update_problem",
    "upload_start_problem",
]
