"""The core of one browser's planner state: the desired scenario dict, its versions, the last good solve.

Thread safety: edits and snapshots take ``lock``; solving happens outside the
lock on a snapshot, so a long solve never blocks an edit.  The desired dict is
never changed in place: an edit works on a copy (``copy_data``) and replaces
it, so a snapshot can hand out the dict itself without copying it.
"""

from __future__ import annotations

import copy
import dataclasses
import shutil
import tempfile
import threading
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any, Self

import solver
from app.state.solving import Solved, copy_data, solve_data
from app.state.uploads import file_stem, preset_paths
from solver import ScenarioError


class StateCore:
    """One browser's scenario being edited, and its last good solve (the edits: ``app.state.edits``).

    ``data`` is the desired scenario dict (edits apply to it at once);
    ``good`` is the last ``Solved`` the solver accepted (what is on screen).
    ``version`` counts edits, so a solve can tell whether it is still current.
    """

    def __init__(self, data: dict[str, Any], base_dir: Path | None, name: str, upload_dir: Path | None = None) -> None:
        self.lock = threading.RLock()
        self.data: dict[str, Any] = copy.deepcopy(data)
        self.base_dir = base_dir
        self.name = name
        self.hints: dict[int, list[float]] = {}
        self.version = 0
        self.good: Solved | None = None
        self.good_version = -1
        self.uploaded_mesh: tuple[str, int] | None = None  # (file name, faces) of the current upload
        #: LP bases of earlier solves of this browser; only one solve at a time uses it
        self.warm = solver.WarmStart()
        self._uploads = 0
        #: only one upload of this browser is read at a time (a second one meanwhile is refused)
        self.upload_lock = threading.Lock()
        #: the upload folder is this state's own (created here, deleted by ``close``, or when the state is
        #: garbage-collected or the interpreter exits) unless one was given
        self._own_upload_dir = upload_dir is None
        self.upload_dir = upload_dir if upload_dir is not None else Path(tempfile.mkdtemp(prefix="graspless-upload-"))
        self._cleanup = (
            weakref.finalize(self, shutil.rmtree, str(self.upload_dir), True) if self._own_upload_dir else None
        )
        self.closed = False

    # ---- construction and lifetime

    @classmethod
    def from_file(cls, path: Path, upload_dir: Path | None = None) -> Self:
        sc = solver.load_scenario(path)
        return cls(sc.to_dict(), sc.base_dir, file_stem(path.name), upload_dir)

    def close(self) -> None:
        """Delete this browser's upload folder (if it is this state's own); later uploads are refused."""
        self.closed = True
        if self._cleanup is not None:
            self._cleanup()

    # ---- solving

    def snapshot(self) -> tuple[int, dict[str, Any], Path | None, dict[int, list[float]], str, tuple[str, int] | None]:
        """The desired dict as it is (not copied: it is never changed in place) and what a solve needs."""
        with self.lock:
            return (self.version, self.data, self.base_dir, dict(self.hints), self.name, self.uploaded_mesh)

    def solve_current(self) -> tuple[int, Solved]:
        """Solve a snapshot of the desired state (outside the lock).  Raises ``GrasplessError``."""
        version, data, base, hints, name, mesh = self.snapshot()
        solved = solve_data(data, base, hints, self.warm)
        return version, dataclasses.replace(solved, name=name, uploaded_mesh=mesh)

    def accept(self, version: int, solved: Solved) -> None:
        """Record a successful solve of ``version`` as the state on screen."""
        with self.lock:
            if version < self.good_version:
                return
            self.good, self.good_version = solved, version
            if version == self.version:
                # The hinted normals are now part of the accepted dict.
                self.data = copy_data(solved.data)

    def revert(self, version: int) -> bool:
        """Go back to the last good scenario after ``version`` failed, unless newer edits came meanwhile."""
        with self.lock:
            if version != self.version or self.good is None:
                return False
            self.data = copy_data(self.good.data)
            self.base_dir, self.name = self.good.base_dir, self.good.name
            self.uploaded_mesh = self.good.uploaded_mesh
            self.hints = {}
            self.version += 1
            self.good_version = self.version
            return True

    def solve_now(self) -> Solved:
        """Solve and accept synchronously (tests, first load).  Raises ``GrasplessError``."""
        version, solved = self.solve_current()
        self.accept(version, solved)
        return solved

    def _require_good(self) -> Solved:
        if self.good is None:
            raise ScenarioError("scenario", "no scenario has been solved yet")
        return self.good

    # ---- edits (each returns the new version)

    def edit(self, fn: Callable[[dict[str, Any]], dict[str, Any] | None]) -> int:
        """Apply ``fn`` to a copy of the desired dict (``fn`` may mutate it or return a new one)."""
        with self.lock:
            d = copy_data(self.data)
            out = fn(d)
            self.data = d if out is None else out
            self.version += 1
            return self.version

    def replace(self, data: dict[str, Any], base_dir: Path | None, name: str, *, fresh: bool = False) -> int:
        """Start over from another scenario (preset or upload).  ``fresh``: ``data`` is a copy we may keep."""
        data = data if fresh else copy.deepcopy(data)  # outside the lock: it may hold a big mesh
        with self.lock:
            self.data = data
            self.base_dir = base_dir
            self.name = name
            self.hints = {}
            self.uploaded_mesh = None
            self.version += 1
            return self.version

    def load_preset(self, stem: str) -> int:
        path = preset_paths().get(stem)
        if path is None:
            raise ScenarioError("preset", f"no preset named {stem!r}")
        sc = solver.load_scenario(path)
        return self.replace(sc.to_dict(), sc.base_dir, stem, fresh=True)
