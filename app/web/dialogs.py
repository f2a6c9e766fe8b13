"""The planner's modal dialogs of one browser: the help, and a question before edits would be lost."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

from app.web.help import HELP_MARKDOWN
from app.web.plan_html import legend_html


class Dialogs:
    """Opens one browser's modals; ``pending_confirm`` is the "yes" of the question on screen (tests press it)."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.gui = gui
        self.help_modals = 0
        self.pending_confirm: Callable[[], None] | None = None

    def open_help(self) -> None:
        """Show the help and the legend in a modal."""
        with self.gui.add_modal("Help") as modal:
            self.gui.add_markdown(HELP_MARKDOWN)
            self.gui.add_html(legend_html())
            self.gui.add_button("Close").on_click(lambda _: modal.close())
        self.help_modals += 1

    def confirm(self, title: str, text: str, ok: str, on_ok: Callable[[], None]) -> None:
        """Ask ``text`` in a modal; ``on_ok()`` runs (on a thread) if the user presses ``ok``."""
        with self.gui.add_modal(title) as modal:
            self.gui.add_markdown(text)
            yes = self.gui.add_button(ok, color="red")
            no = self.gui.add_button("Cancel")

            def accept(_: Any = None) -> None:
                self.pending_confirm = None
                modal.close()
                on_ok()

            def cancel(_: Any = None) -> None:
                self.pending_confirm = None
                modal.close()

            yes.on_click(accept)
            no.on_click(cancel)
        self.pending_confirm = accept


__all__ = ["Dialogs"]
