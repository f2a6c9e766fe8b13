"""What a solve of one browser's scenario is for, and how a pending one merges with a newer one."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

RequestKind = Literal["load", "edit", "drag", "drag-end", "undo"]


@dataclass(frozen=True)
class Request:
    """What a solve is for.  ``t_event``: perf_counter() when the drag event arrived."""

    kind: RequestKind
    t_event: float | None = None
    notify: bool = True
    final: bool = False
    camera: bool = False
    preset_label: str | None = None


def merge_requests(old: Request, new: Request) -> Request:
    """Merge a pending request into a newer one: the newer keeps the older one's duties."""
    return Request(
        kind=new.kind if new.t_event is not None or old.t_event is None else old.kind,
        t_event=new.t_event if new.t_event is not None else old.t_event,
        notify=old.notify or new.notify,
        final=old.final or new.final,
        camera=old.camera or new.camera,
        preset_label=new.preset_label or old.preset_label,
    )
