"""The presets: the scenarios, sweeps and meshes shipped in the assets folder, by name.

``preset("ex1-pinch")`` is the path of ``scenarios/ex1-pinch.json`` in the
assets folder (``solver.io.paths.ASSETS_DIR``: the installed wheel's copy, or
the checkout's ``assets/``), so scripts and the CLI reach the paper's examples
from anywhere, not only from a checkout; ``presets()`` lists them.
"""

from __future__ import annotations

from pathlib import Path

from solver.errors import ScenarioError
from solver.io.fields import clip
from solver.io.paths import ASSETS_DIR

#: Kind of preset -> (its folder in the assets folder, its file suffix).
KINDS: dict[str, tuple[str, str]] = {
    "scenario": ("scenarios", ".json"),
    "sweep": ("sweeps", ".json"),
    "mesh": ("meshes", ""),
}


def _kind(kind: str) -> tuple[str, str]:
    if kind not in KINDS:
        raise ScenarioError("kind", f"must be one of {', '.join(KINDS)}, got {clip(repr(kind), 40)}")
    return KINDS[kind]


def presets(kind: str = "scenario") -> dict[str, Path]:
    """Return every preset of ``kind`` (``"scenario"``, ``"sweep"`` or ``"mesh"``) by name, sorted.

    A scenario's or sweep's name is its file name without ``.json``
    (``ex1-pinch``); a mesh's is its file name (``wedge.stl``).
    """
    folder, suffix = _kind(kind)
    files = sorted(p for p in (ASSETS_DIR / folder).glob(f"*{suffix}") if p.is_file())
    return {(p.name[: -len(suffix)] if suffix else p.name): p for p in files}


def preset(name: str, kind: str = "scenario") -> Path:
    """Return the file of the preset ``name`` of ``kind`` (``ex1-pinch`` or ``ex1-pinch.json``).

    Raises ``ScenarioError`` with key ``preset`` naming the presets there are
    when there is none of that name.
    """
    found = presets(kind)
    suffix = KINDS[kind][1]
    key = name[: -len(suffix)] if suffix and isinstance(name, str) and name.endswith(suffix) else name
    if not isinstance(key, str) or key not in found:
        names = ", ".join(found) or "none"
        raise ScenarioError("preset", f"no {kind} preset named {clip(repr(name), 60)} (the presets: {names})")
    return found[key]


def preset_name(text: str, kind: str = "scenario") -> str | None:
    """Return ``text`` as the name of a preset of ``kind`` (a bare name, no folder), or None when it is not one."""
    if not text or "/" in text or "\\" in text:
        return None
    suffix = KINDS[kind][1]
    key = text[: -len(suffix)] if suffix and text.endswith(suffix) else text
    return key if key in presets(kind) else None


__all__ = ["KINDS", "preset", "preset_name", "presets"]
