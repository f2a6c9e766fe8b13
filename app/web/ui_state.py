"""What one browser has chosen besides the scenario: the selected and the dragged finger, the motion menu.

Set by the browser's callbacks (the action table, the drag pipeline), read
when the panel is drawn; plain values, read and written from several threads
one field at a time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from app.state.motion import FloorEdge


@dataclass
class UiState:
    """One browser's choices that are not part of its scenario.

    Attributes
    ----------
    selected : int
        The finger selected in the panel (the Fingers tab, the map).
    dragging : int or None
        The finger being dragged, if any.
    custom_motion : bool
        The user chose "custom twist": its inputs stay shown even while the twist is a plain slide.
    edges : list of FloorEdge
        The floor edges of the plan on screen, as the Motion tab's Edge menu lists them.
    """

    selected: int = 0
    dragging: int | None = None
    custom_motion: bool = False
    edges: list[FloorEdge] = field(default_factory=list)


__all__ = ["UiState"]
