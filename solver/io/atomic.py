"""Atomic file writes: every result file of the solver and of the CLI (``app.cli.common`` re-exports it).

A write goes to a hidden temporary file beside its target, ``.NAME.PID.XXXXXXXX.tmp`` (PID: the
writer's process), then is renamed over the target: never half-written.  A writer killed before
the rename (SIGKILL, a power cut) leaves its temporary file behind; the next write of the same
NAME removes it, as soon as its writer's process is gone (or, whatever the process, after
``STALE_SECONDS``).  Temporary files of the older form ``.NAME.XXXXXXXX`` are removed after
``STALE_SECONDS``.  Files of other names are never touched.

Standard library only, so that ``graspless --help``, which imports ``app.cli.common``, loads no numpy.
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from pathlib import Path

#: A temporary file older than this is stale whoever wrote it [s] (no write takes an hour).
STALE_SECONDS = 3600.0
_RANDOM = r"[A-Za-z0-9_]{8}"


def _writer_alive(pid: int) -> bool:
    """Whether process ``pid`` exists (one of another user counts as alive)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def remove_stale_temporaries(path: Path, now: float | None = None) -> list[Path]:
    """Remove the temporary files that earlier writes of ``path`` left behind; return those removed."""
    name = re.escape(path.name)
    ours = re.compile(rf"\.{name}\.(\d+)\.{_RANDOM}\.tmp")
    older = re.compile(rf"\.{name}\.{_RANDOM}")
    now = time.time() if now is None else now
    removed: list[Path] = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        m = ours.fullmatch(entry.name)
        if m is None and older.fullmatch(entry.name) is None:
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            old = now - entry.stat(follow_symlinks=False).st_mtime > STALE_SECONDS
            if old or (m is not None and int(m.group(1)) != os.getpid() and not _writer_alive(int(m.group(1)))):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            continue  # gone already, or not ours to remove
    return removed


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename: never half-written.

    The file gets the permissions the umask allows (as ``open`` would give),
    not ``mkstemp``'s 0600.  The temporary file is ``.NAME.PID.XXXXXXXX.tmp``,
    removed on failure; stale ones of earlier, killed writes are removed first.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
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
