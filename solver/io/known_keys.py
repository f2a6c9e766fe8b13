"""The keys a scenario file may hold, and the ones a file holds that this version does not know.

    unknown_keys({"format": "graspless-scenario/1", "pose": {"axis": [0, 1, 0]}})   # ("pose.axis",)

A reader skips keys it does not know (the format grows by optional keys), so a
misspelt key (``pose.rotation.angle`` for ``angle_deg``) would silently leave
its default in place.  ``unknown_keys`` lists them by path so that the
commands and the planner can say so; nothing is refused.  The table is that of
``docs/schemas/scenario.schema.json`` (a test keeps them the same).
``object.shape`` is not listed here: its keys are checked, strictly, by
``solver.io.shapes``.  Imports only the standard library.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

#: Known keys of each object of a scenario, by its path (``[]``: every element of a list).
KNOWN_KEYS: dict[str, frozenset[str]] = {
    "": frozenset(
        {
            "format",
            "name",
            "object",
            "pose",
            "environment",
            "motion",
            "gravity",
            "external_wrench",
            "finger_defaults",
            "fingers",
            "model",
        }
    ),
    "object": frozenset({"shape", "mass", "inertia"}),
    "pose": frozenset({"rotation"}),
    "pose.rotation": frozenset({"axis", "angle_deg"}),
    "environment": frozenset({"floor", "contacts"}),
    "environment.floor": frozenset({"mu"}),
    "environment.contacts[]": frozenset({"point", "normal", "mu"}),
    "motion": frozenset({"linear", "angular", "about"}),
    "finger_defaults": frozenset({"mu", "f_max"}),
    "fingers[]": frozenset({"point", "normal", "mu", "f_max"}),
    "model": frozenset({"cone_edges", "cone_phase_deg", "sphere", "scaling"}),
}

#: Lists whose elements are objects with known keys (the table's ``[]`` paths).
_LISTS = frozenset(path[:-2] for path in KNOWN_KEYS if path.endswith("[]"))


def unknown_keys(data: Mapping[str, Any]) -> tuple[str, ...]:
    """Return the paths of ``data``'s keys that a scenario does not have, in file order.

    Paths as errors name them: ``pose.axis``, ``fingers[1].force``.  Values that are not objects where
    an object belongs are left to the reader (it refuses them, naming the key).
    """
    found: list[str] = []
    _walk(data, "", "", found)
    return tuple(found)


def skipped_keys_text(keys: Sequence[str], shown: int = 8) -> str:
    """Say, in words, that ``keys`` were skipped (the first ``shown`` of them named)."""
    names = ", ".join(keys[:shown]) + (f" and {len(keys) - shown} more" if len(keys) > shown else "")
    return f"keys this version does not know were skipped (a misspelt key keeps its default): {names}"


def _walk(node: Mapping[str, Any], table: str, path: str, found: list[str]) -> None:
    """Add ``node``'s unknown keys (``table``: its row of ``KNOWN_KEYS``; ``path``: its name) to ``found``."""
    known = KNOWN_KEYS[table]
    for key, value in node.items():
        name = f"{path}.{key}" if path else str(key)
        sub = f"{table}.{key}" if table else str(key)
        if key not in known:
            found.append(name)
        elif sub in _LISTS and isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, Mapping):
                    _walk(item, f"{sub}[]", f"{name}[{i}]", found)
        elif sub in KNOWN_KEYS and isinstance(value, Mapping):
            _walk(value, sub, name, found)


__all__ = ["KNOWN_KEYS", "skipped_keys_text", "unknown_keys"]
