"""What the subcommands share: atomic writes and the plan file's name.

Light on purpose: ``graspless --help`` imports this module, and of the solver only ``solver.io.atomic``
(the standard library alone).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from solver.io.atomic import atomic_write as atomic_write  # the one atomic write (re-exported for the subcommands)


def bad_path_name(path: Path) -> str | None:
    """Why ``path`` cannot be used (None when it can): a name that is not UTF-8, such as a lone surrogate.

    (Python hands such bytes of a file name over as lone surrogates; they could
    not be printed, nor written into a plan.)  The message shows the name in ASCII.
    """
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        return f"{str(path)!a}: the file name is not valid UTF-8 (it holds a lone surrogate); rename the file"
    return None


def warn_skipped_keys(source: object, keys: Sequence[str]) -> None:
    """Print ``skipped_keys_text`` for ``source`` (a file or a preset's name) on stderr, if there are any."""
    if keys:
        from solver.io.known_keys import skipped_keys_text

        print(f"graspless: warning: {source}: {skipped_keys_text(keys)}", file=sys.stderr)


def result_name(input_path: Path, kind: str) -> str:
    """``NAME.<kind>.json`` for ``NAME.json`` (``kind`` is ``plan``, ``schedule``, ...)."""
    name = input_path.name
    stem = name[: -len(".json")] if name.endswith(".json") else input_path.stem
    return f"{stem}.{kind}.json"


def plan_name(scenario_path: Path) -> str:
    """``NAME.plan.json`` for ``NAME.json``."""
    return result_name(scenario_path, "plan")


def input_path(text: str, kind: str = "scenario") -> Path:
    """Return the file a command-line argument names: the path itself, or a preset's file for a preset's name.

    A bare name that is no file here but the name of a ``kind`` preset
    (``ex1-pinch``, ``ex2-tumble.json``) is the preset's file in the assets
    folder (``solver.io.presets``), so the presets work from any folder and
    from an installed wheel; anything else is taken as a path.
    """
    path = Path(text)
    if path.exists():
        return path
    from solver.io.presets import preset, preset_name

    name = preset_name(text, kind)
    return path if name is None else preset(name, kind)
