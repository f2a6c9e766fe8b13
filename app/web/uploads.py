"""The guard in front of viser's handlers for what a browser sends: GUI updates and file uploads.

viser (1.1) collects every part of an upload in memory before ``on_upload``
fires, with no limit of its own; it casts a GUI update's value with the
type of the handle (its error message, logged, holds the whole value), and
sets any property a message names.  ``MessageGuard.install`` puts a check in
front of viser's own handlers on the browser's connection (through
``app.web.viser_adapter``; if viser's internals change, the planner logs a
warning and falls back to checking uploads once complete):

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

import viser

from app.state.uploads import MAX_UPLOAD_BYTES, MESH_TYPES, upload_limit_error
from app.web import viser_adapter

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
        """Bytes reserved now."""
        with self._lock:
            return sum(self._reserved.values())

    def reserve(self, owner: int, transfer: str, size: int) -> bool:
        """Reserve ``size`` bytes for a transfer; False if the budget would be exceeded."""
        with self._lock:
            if sum(self._reserved.values()) + size > self.limit:
                return False
            self._reserved[(owner, transfer)] = size
            return True

    def release(self, owner: int, transfer: str) -> None:
        """Give back a transfer's bytes (it finished or was dropped)."""
        with self._lock:
            self._reserved.pop((owner, transfer), None)

    def release_all(self, owner: int) -> None:
        """Give back every reservation of one browser."""
        with self._lock:
            for key in [k for k in self._reserved if k[0] == owner]:
                del self._reserved[key]


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _bool_problem(value: Any, current: bool) -> str | None:
    return None if isinstance(value, bool) else f"a {type(value).__name__} for a checkbox or button"


def _number_problem(value: Any, current: float) -> str | None:
    if not _is_number(value):
        return f"a {type(value).__name__} for a number"
    return None if math.isfinite(value) else "a number that is not finite"


def _text_problem(value: Any, current: str) -> str | None:
    if not isinstance(value, str):
        return f"a {type(value).__name__} for a text or menu"
    return None if len(value) <= MAX_GUI_CHARS else f"a text of {len(value)} characters (at most {MAX_GUI_CHARS})"


def _vector_problem(value: Any, current: tuple[Any, ...]) -> str | None:
    if not isinstance(value, (list, tuple)) or len(value) != len(current) or len(value) > MAX_GUI_ITEMS:
        return f"not {len(current)} numbers"
    return None if all(_is_number(v) and math.isfinite(v) for v in value) else "not all finite numbers"


#: The check of a GUI value by the type of the handle's current value (bool before int: a bool is an int).
_VALUE_CHECKS: tuple[tuple[type | tuple[type, ...], Callable[[Any, Any], str | None]], ...] = (
    (bool, _bool_problem),
    ((int, float), _number_problem),
    (str, _text_problem),
    (tuple, _vector_problem),
)


def gui_update_problem(current: Any, updates: Any) -> str | None:
    """Say why a browser's GUI update must not reach viser (None when it may): property names, type, size."""
    if not isinstance(updates, dict):
        return f"updates must be a mapping, got {type(updates).__name__}"
    for name in updates:
        if name not in GUI_PROPS:
            return f"property {str(name)[:40]!r} may not be set from the browser"
    if "value" not in updates:
        return None
    check = next((c for kind, c in _VALUE_CHECKS if isinstance(current, kind)), None)
    if check is None:
        return f"the browser may not set a value of type {type(current).__name__}"
    return check(updates["value"], current)


def upload_start_problem(size: Any, parts: Any) -> str | None:
    """Say why an announced upload (``size_bytes``, ``part_count``) is refused before any part is buffered."""
    if not (isinstance(size, int) and isinstance(parts, int)) or isinstance(size, bool) or isinstance(parts, bool):
        return "the upload announces no valid size"
    checks = (
        (size < 0 or parts < 0, f"the upload announces a negative size ({size} bytes in {parts} parts)"),
        (size == 0, "the file is empty"),
        (parts == 0, f"the upload announces {size} bytes in 0 parts"),
        (size > MAX_UPLOAD_BYTES, upload_limit_error("file", "file", size).reason),
        (parts > size, f"the upload announces {parts} parts for {size} bytes"),
    )
    return next((reason for refused, reason in checks if refused), None)


class MessageGuard:
    """One browser's checks in front of viser's GUI and upload handlers (see the module's docstring)."""

    def __init__(self, client: viser.ClientHandle, budget: UploadBudget, notify: Notify) -> None:
        self.client = client
        self.budget = budget
        self.notify = notify
        self.refused_gui_updates = 0
        self._states: dict[str, Any] | None = None
        self._mine: dict[str, int] = {}  # transfer -> announced size

    def install(self) -> bool:
        """Wrap viser's handlers on this browser's connection; False if viser's internals changed."""
        states = viser_adapter.upload_states(self.client.gui)
        missing = viser_adapter.wrap_incoming(
            self.client,
            {
                "_handle_gui_updates": self._gui_wrapper,
                "_handle_file_transfer_start": self._start_wrapper,
                "_handle_file_transfer_part": self._part_wrapper,
            },
        )
        if states is None or missing is None:
            log.warning("viser internals changed: uploads are only size-checked once complete")
            return False
        self._states = states
        for name in missing:
            log.warning("viser internals changed: no %s handler to guard", name)
        return True

    def close(self) -> None:
        """Give back the budget of this browser's unfinished uploads."""
        self.budget.release_all(id(self))

    # ---- GUI updates

    def _gui_wrapper(self, original: Callable[..., Any]) -> Callable[..., Any]:
        async def guarded(client_id: int, message: Any) -> None:
            handle = viser_adapter.input_handle(self.client.gui, message.uuid)
            if handle is not None:
                problem = gui_update_problem(handle.value, message.updates)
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
