"""The house's size limits hold in the solver's numerics (solver/formulation, solver/exact, solver/backends):
no function over 80 lines, no class over 300, no file over 600."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.helpers import ROOT

ROOMS = ("solver/formulation", "solver/exact", "solver/backends")
FILES = sorted(p for room in ROOMS for p in (ROOT / room).glob("*.py"))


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
    assert len(FILES) >= 15
