"""How a browser's event on a panel handle becomes an action: guard, hold, debounce, run, solve, report.

``Wiring`` connects a handle to an action (a function of no arguments that
reads the handle's value, parses it and applies one edit of the state):

- ``pick`` (menus, checkboxes): the action runs at once; the input is *held*
  from the moment viser stored the browser's value until the action read it;
- ``on`` (typed numbers): the action runs once the typing stops
  (``app.web.debounce``); the input is held and marked as typed in;
- ``click`` / ``upload`` (buttons): the action runs at once.

``safe`` runs an action: an edit (it returns a version) or a ``Request`` is
solved; an error becomes a notification and the panel goes back to the
scenario on screen.  Only the browser's own events start actions: values the
program sets reach the callbacks with ``event.client is None``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, Protocol

from app.web.debounce import Debouncer
from app.web.in_flight import InputsInFlight
from app.web.notifier import NoteColor
from app.web.request import Request
from solver import GrasplessError

log = logging.getLogger(__name__)

Action = Callable[[], Any]


class WiringHost(Protocol):
    """What the wiring uses of its browser's session."""

    @property
    def closed(self) -> bool:
        """Whether the browser has left (its events start nothing then)."""
        ...

    def request(self, req: Request) -> None:
        """Solve the state again, for ``req``."""
        ...

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        """Show a notification."""
        ...

    def show_history(self) -> None:
        """Grey out Undo / Redo or show them again, as the history and the typing now allow."""
        ...


class Resync(Protocol):
    """Puts the panel back to the scenario on screen (after a refused edit)."""

    def resync(self) -> None:
        """Now."""
        ...

    def resync_later(self) -> None:
        """Once the typing grace is over (a field typed in just now is left alone until then)."""
        ...


class Wiring:
    """Connects one browser's panel handles to actions (see the module's docstring)."""

    def __init__(self, host: WiringHost, in_flight: InputsInFlight, inputs: Debouncer, resync: Resync) -> None:
        self.host = host
        self.in_flight = in_flight
        self.inputs = inputs
        self.resync = resync

    def guard(self, action: Action, handle: Any = None) -> Callable[[Any], None]:
        """Return a callback that runs ``action`` (``safe``) on the browser's own events only."""

        def cb(event: Any) -> None:
            if getattr(event, "client", None) is None or self.host.closed:
                return  # set by the program (panel sync), not by the user
            self.safe(action, handle)

        return cb

    def click(self, button: Any, action: Action) -> None:
        """Run ``action`` when ``button`` is pressed."""
        button.on_click(self.guard(action))

    def upload(self, button: Any, action: Action) -> None:
        """Run ``action`` when a file has arrived through the upload ``button``."""
        button.on_upload(self.guard(action))

    def pick(self, handle: Any, action: Action) -> None:
        """Run ``action`` at once when the browser changes ``handle`` (menus, checkboxes, sliders)."""

        async def hold(event: Any) -> None:
            # On the event loop, right after viser stored the browser's value and before it hands the
            # callback below to a thread: until that callback has read the value, panel syncs keep off.
            if getattr(event, "client", None) is not None and not self.host.closed:
                self.in_flight.hold(handle)

        handle.on_update(hold)
        handle.on_update(self.guard(action, handle))

    def on(self, handle: Any, action: Action) -> None:
        """Run ``action`` once the browser has stopped changing ``handle`` for a moment (typed numbers)."""

        async def typed(event: Any) -> None:
            # On the event loop: hold the input (panel syncs keep off it) until its value is applied.
            if getattr(event, "client", None) is None or self.host.closed:
                return
            self.in_flight.hold(handle)
            self.in_flight.typing(handle)
            if not self.inputs.touch(id(handle), lambda: self.safe(action, handle)):
                self.in_flight.release(handle)  # held once already, by the value it replaces
            else:
                self.host.show_history()  # the typing can be taken back: Undo is on

        handle.on_update(typed)

    def drop_typing(self) -> bool:
        """Forget the typed values not applied yet and put their fields back; True if there were any.

        What Ctrl+Z in a field does before anything is undone: the typing is
        taken back, and no part of it is ever applied.
        """
        keys = self.inputs.drop()
        for key in keys:
            if isinstance(key, int):
                self.in_flight.release_id(key)
        if not keys:
            return False
        self.in_flight.forget_typing()
        self.resync.resync()
        return True

    def safe(self, action: Action, handle: Any = None) -> None:
        """Run an action; an edit (returns a version) or a ``Request`` is solved; errors become notifications."""
        held = handle is not None and self.in_flight.is_held(handle)
        try:
            out = action()
            if held:
                held = False
                self.in_flight.release(handle)
            if isinstance(out, Request):
                self.host.request(out)
            elif isinstance(out, int) and not isinstance(out, bool):
                self.host.request(Request("edit"))
        except GrasplessError as exc:
            if held:
                held = False
                self.in_flight.release(handle)
            self.host.notify("Cannot apply this change", str(exc), "red")
            self.resync.resync()
            self.resync.resync_later()
        except Exception as exc:
            if held:
                held = False
                self.in_flight.release(handle)
            log.exception("panel action failed")
            self.host.notify("Something went wrong", f"{type(exc).__name__}: {exc}", "red")
            self.resync.resync()
        finally:
            if held:
                self.in_flight.release(handle)
            self.host.show_history()  # an undo, a dropped or refused value: Undo / Redo may change


__all__ = ["Action", "Resync", "Wiring", "WiringHost"]
