"""Atomic file writes: every result file of the solver and of the CLI (``app.cli.common`` re-exports it).

Standard library only, so that ``graspless --help``, which imports ``app.cli.common``, loads no numpy.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename: never half-written.

    The file gets the permissions the umask allows (as ``open`` would give),
    not ``mkstemp``'s 0600.  The temporary file is ``.NAME.XXXX``, removed on failure.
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
