"""One atomic write: the CLI's ``atomic_write`` is the solver's, and it never leaves a file half-written."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from app.cli import common
from solver.io import atomic


def test_the_cli_uses_the_solvers_atomic_write() -> None:
    """The CLI re-exports the solver's function: one definition."""
    assert common.atomic_write is atomic.atomic_write


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    """A write that fails half-way leaves the old file as it was and no temporary file."""
    target = tmp_path / "a.json"
    atomic.atomic_write(target, "old\n")

    with pytest.raises(TypeError):
        atomic.atomic_write(target, 3)  # type: ignore[arg-type]  # not text: the write fails half-way
    assert target.read_text() == "old\n"
    assert sorted(os.listdir(tmp_path)) == ["a.json"]
