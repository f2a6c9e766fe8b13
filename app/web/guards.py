"""A tab's callbacks guarded: run for the browser's own events only, a refused request notified, never raised.

``tab_action(host, title, action)`` wraps ``action`` for a GUI handle's
``on_update`` / ``on_click``: events the program caused (``event.client`` None)
and events after the browser left are ignored; a ``ValueError`` or
``GrasplessError`` (a refused request: it names the field and the reason) is
shown as a red notification titled ``title``; any other exception is logged
with its traceback as well.  The planner never dies of a bad request.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from app.web.hosts import BrowserHost
from solver import GrasplessError

log = logging.getLogger(__name__)


def tab_action(host: BrowserHost, title: str, action: Callable[[], Any]) -> Callable[[Any], None]:
    """Return the guarded callback of ``action`` (see the module's docstring)."""

    def cb(event: Any) -> None:
        if getattr(event, "client", None) is None or host.closed:
            return
        try:
            action()
        except Exception as exc:  # a bad request never ends the planner
            if not isinstance(exc, (ValueError, GrasplessError)):
                log.exception("%s action failed", title)
            host.notify(title, str(exc), "red")

    return cb


__all__ = ["tab_action"]
