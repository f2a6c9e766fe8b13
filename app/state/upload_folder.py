"""One browser's upload folder: where its uploaded meshes are kept, one upload read at a time.

The folder is the browser's own (created here, deleted by ``close``, or when
the folder object is garbage-collected or the interpreter exits) unless one
was given; at most ``MAX_UPLOAD_FILES`` meshes not in use are kept.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import threading
import weakref
from collections.abc import Iterator
from pathlib import Path

from app.state.uploads import MAX_UPLOAD_FILES, file_stem
from solver import ScenarioError


class UploadFolder:
    """The folder of one browser's uploads, its one-at-a-time slot and the names of stored files."""

    def __init__(self, path: Path | None = None) -> None:
        self._own = path is None
        self.path = path if path is not None else Path(tempfile.mkdtemp(prefix="graspless-upload-"))
        self._cleanup = weakref.finalize(self, shutil.rmtree, str(self.path), True) if self._own else None
        #: only one upload of this browser is read at a time (a second one meanwhile is refused)
        self.lock = threading.Lock()
        self._stored = 0
        self._count_lock = threading.Lock()
        self.closed = False

    @contextlib.contextmanager
    def slot(self) -> Iterator[None]:
        """Hold the browser's upload slot while an upload is read; ``ScenarioError`` if it is taken or closed."""
        if self.closed:
            raise ScenarioError("file", "this browser's session has ended")
        if not self.lock.acquire(blocking=False):
            raise ScenarioError("file", "another upload of this browser is still being read; try again when it is done")
        try:
            yield
        finally:
            self.lock.release()

    def store(self, filename: str, ext: str, content: bytes) -> str:
        """Keep an uploaded file under a fresh safe name (``STEM-K.EXT``); its name in the folder."""
        with self._count_lock:
            self._stored += 1
            safe = f"{file_stem(filename)[:64]}-{self._stored}.{ext}"
        try:
            (self.path / safe).write_bytes(content)
        except OSError as exc:
            raise ScenarioError("object.shape.mesh", f"could not store the upload: {exc.strerror or exc}") from None
        return safe

    def discard(self, name: str) -> None:
        """Delete the stored file ``name`` (an upload the scenario did not take)."""
        (self.path / name).unlink(missing_ok=True)

    def prune(self, keep: set[str | None]) -> None:
        """Delete stored files beyond the newest ``MAX_UPLOAD_FILES``, except those named in ``keep``."""
        try:
            files = sorted((p for p in self.path.iterdir() if p.is_file()), key=lambda p: p.stat().st_mtime_ns)
        except OSError:
            return
        for p in files[:-MAX_UPLOAD_FILES]:
            if p.name not in keep:
                p.unlink(missing_ok=True)

    def close(self) -> None:
        """Refuse later uploads; delete the folder if it is this object's own."""
        self.closed = True
        if self._cleanup is not None:
            self._cleanup()


__all__ = ["UploadFolder"]
