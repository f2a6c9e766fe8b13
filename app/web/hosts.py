"""What the parts of a browser's session may see of it: small protocols, combined by each part.

A part (the drag pipeline, the map, the sweep tab, ...) declares its own host
protocol from these pieces, with what it uses and nothing more; the session
(``app.web.session.ClientSession``) satisfies them all.  Protocols only: no
part knows the session's class.
"""

from __future__ import annotations

from typing import Protocol

import viser

from app.state.planner_state import PlannerState
from app.web.notifier import NoteColor
from app.web.request import Request
from app.web.scene import SceneView
from app.web.ui_state import UiState
from solver import Plan
from solver.analysis import PlanAnalysis


class BrowserHost(Protocol):
    """The browser, its scenario being edited, whether it has left, and its notifications."""

    @property
    def client(self) -> viser.ClientHandle:
        """The browser (its panel, scene, camera and downloads)."""
        ...

    @property
    def state(self) -> PlannerState:
        """The browser's scenario being edited and its plan on screen."""
        ...

    @property
    def closed(self) -> bool:
        """Whether the browser has left (nothing is solved or drawn for it then)."""
        ...

    def notify(self, title: str, body: str, color: NoteColor = "red") -> None:
        """Show a notification."""
        ...


class HasView(Protocol):
    """The browser's scene."""

    @property
    def view(self) -> SceneView:
        """The scene (its lock orders every drawing of it)."""
        ...


class HasUi(Protocol):
    """The browser's choices besides its scenario."""

    @property
    def ui(self) -> UiState:
        """The selected and dragged finger, the motion menu, the floor edges on screen."""
        ...


class HasAnalysis(Protocol):
    """The analysis the panel computed."""

    def plan_analysis(self, plan: Plan) -> PlanAnalysis | None:
        """Return what has been computed of ``plan``'s analysis (None: nothing, or not that plan's)."""
        ...


class CanRequest(Protocol):
    """Asks for a solve."""

    def request(self, req: Request) -> None:
        """Solve the state again, for ``req``."""
        ...


__all__ = ["BrowserHost", "CanRequest", "HasUi", "HasView"]
