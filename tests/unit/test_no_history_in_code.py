"""Comments and docstrings say why the code is as it is: no tracker numbers, no benchmark diary.

The measurements live in docs/dev/performance.md; the code's comments give the reason.  Checked
in solver/ and in the docstrings and comments of benchmarks/ (their printed tables are not looked at).
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

from tests.helpers import ROOT

DIARY = [
    r"\bissues? \d+",
    r"\bitem \d+\b",
    r"\b(?:was|were) measured\b",
    r"\bmeasured (?:worse|better|no better|too)\b",
    r"\d+(?:\.\d+)? ?% (?:faster|slower)\b",
    r"\d+(?:\.\d+)? ?x (?:faster|slower)\b",
    r"\bthe fastest of\b",
    r"\bpaired median\b",
    r"\b20\d\d-\d\d-\d\d\b",
]
FILES = sorted([*(ROOT / "solver").rglob("*.py"), *(ROOT / "benchmarks").glob("*.py")])


def prose(source: str) -> list[tuple[int, str]]:
    """(line, text) of every comment and docstring of ``source``."""
    tokens = tokenize.generate_tokens(io.StringIO(source).readline)
    out = [(t.start[0], t.string) for t in tokens if t.type == tokenize.COMMENT]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                out.append((getattr(node, "lineno", 1), doc))
    return out


def diary(source: str) -> list[str]:
    """Return the diary entries (tracker numbers, measurements) in the comments and docstrings of ``source``."""
    return [f"line {n}: {m.group(0)!r}" for n, text in prose(source) for p in DIARY for m in re.finditer(p, text)]


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_tracker_numbers_nor_measurements_in_comments(path: Path) -> None:
    """The file's comments and docstrings carry no diary entry."""
    assert diary(path.read_text()) == []


@pytest.mark.parametrize(
    "source",
    [
        "# keep this (issue 15, item 10)\nx = 1\n",
        '"""Done as asked in issue 28."""\n',
        "#: 5 was the fastest of 2 to 6\nP = 5\n",
        "def f():\n    '''0.45 was measured worse.'''\n",
        "x = 1  # about 10 % faster on two pinches\n",
        '"""Measured 2026-12-17, evening."""\n',
    ],
)
def test_the_check_sees_a_diary(source: str) -> None:
    """Each kind of diary entry is seen."""
    assert diary(source)


def test_the_check_leaves_reasons_and_code_alone() -> None:
    """A reason with a figure of the spec, and code that counts issues, are no diary."""
    ok = '#: The default margin (spec: 2 %).\nM = 0.02\ns = f"{k % 3} issues"  # a string, not prose\n'
    assert diary(ok) == []
