"""What the subcommands share: atomic writes and the plan file's name.

Light on purpose: ``graspless --help`` imports this module, never the solver.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and a rename: never half-written.

    The file gets the permissions the umask allows (as ``open`` would give), not
    ``mkstemp``'s 0600.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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


def result_name(input_path: Path, kind: str) -> str:
    """``NAME.<kind>.json`` for ``NAME.json`` (``kind`` is ``plan``, ``schedule``, ...)."""
    name = input_path.name
    stem = name[: -len(".json")] if name.endswith(".json") else input_path.stem
    return f"{stem}.{kind}.json"


def plan_name(scenario_path: Path) -> str:
    """``NAME.plan.json`` for ``NAME.json``."""
    return result_name(scenario_path, "plan")
