"""The house's size limits hold in solver/ and app/: no function over 80 lines, no class over 300, no file
over 600; and the solver's numerics (solver/formulation, solver/exact, solver/backends) have no knots."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT

ROOMS = ("solver/formulation", "solver/exact", "solver/backends")
FILES = sorted(p for package in ("solver", "app") for p in (ROOT / package).rglob("*.py"))


def _spans(tree: ast.AST) -> list[tuple[str, str, int]]:
    """(kind, name, lines) of every function and class in ``tree``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            kind = "class" if isinstance(node, ast.ClassDef) else "function"
            out.append((kind, node.name, (node.end_lineno or node.lineno) - node.lineno + 1))
    return out


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_size_limits(path: Path) -> None:
    text = path.read_text()
    assert len(text.splitlines()) <= 600, f"{path.name}: {len(text.splitlines())} lines"
    limit = {"function": 80, "class": 300}
    too_big = [(k, n, lines) for k, n, lines in _spans(ast.parse(text)) if lines > limit[k]]
    assert not too_big, f"{path.name}: {too_big}"


def test_the_rooms_have_files() -> None:
    """The test looks at something (a moved room would make it pass vacuously)."""
    assert len(FILES) >= 60


def test_complexity_limits() -> None:
    """No function in those rooms is a knot: McCabe complexity <= 10, at most 6 returns, 12 branches and 50
    statements (ruff's C901 and PLR0911/0912/0915 at their defaults)."""
    here = os.pathsep.join([str(ROOT / ".venv" / "bin"), str(Path(sys.executable).parent)])
    exe = shutil.which("ruff", path=here) or shutil.which("ruff")
    if exe is None:
        pytest.fail("ruff is not installed (pip install -e '.[test]')")
    r = subprocess.run(
        [exe, "check", "--isolated", "--select", "C901,PLR0911,PLR0912,PLR0915", "--output-format", "concise", *ROOMS],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
