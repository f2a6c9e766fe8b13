"""The API reference (pdoc, ``scripts/api_reference.py``) builds, links only to what is there, and every public
name of ``solver`` and of its result types has a docstring.

The names that lack a docstring today, and pdoc's warnings today, are listed
below, exactly: a new gap fails the test, and so does a listed one that has
been filled (then strike it from the list).  The checker itself is tested on
a small package with a planted gap and a planted broken reference.
"""

from __future__ import annotations

import importlib.util
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from tests.helpers import ROOT

_spec = importlib.util.spec_from_file_location("api_reference", ROOT / "scripts" / "api_reference.py")
assert _spec is not None and _spec.loader is not None
api_reference: Any = importlib.util.module_from_spec(_spec)
sys.modules["api_reference"] = api_reference  # (dataclasses look their module up)
_spec.loader.exec_module(api_reference)

#: pdoc's warnings: it evaluates the postponed annotations of a NamedTuple's generated constructor in the
#: namespace of ``collections``, where the module's own aliases are unknown (the classes are named tuples
#: because they are built every round of the fast method; their fields are documented in the docstring).
KNOWN_WARNINGS = {
    "UserWarning: Error parsing type annotation ForwardRef('BlockBases') for "
    "solver.exact.cutting_run.CheckRequest.__init__. Import of BlockBases failed: name 'BlockBases' is not defined",
    "UserWarning: Error parsing type annotation ForwardRef('BoolArray') for "
    "solver.exact.block_simplex.BlockAnswer.__init__. Import of BoolArray failed: name 'BoolArray' is not defined",
    "UserWarning: Error parsing type annotation ForwardRef('FloatArray') for "
    "solver.exact.block_simplex.BlockAnswer.__init__. Import of FloatArray failed: name 'FloatArray' is not defined",
    "UserWarning: Error parsing type annotation ForwardRef('FloatArray') for "
    "solver.exact.cutting_run.CheckRequest.__init__. Import of FloatArray failed: name 'FloatArray' is not defined",
    "UserWarning: Error parsing type annotation ForwardRef('FloatArray') for "
    "solver.exact.shared_block.Prepared.__init__. Import of FloatArray failed: name 'FloatArray' is not defined",
    "UserWarning: Error parsing type annotation ForwardRef('IntArray | None') for "
    "solver.exact.block_simplex.BlockAnswer.__init__. Import of IntArray failed: name 'IntArray' is not defined",
    "UserWarning: Error parsing type annotation ForwardRef('LPResult') for "
    "solver.formulation.method.Stability.__init__. Import of LPResult failed: name 'LPResult' is not defined",
}


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    out = tmp_path_factory.mktemp("api")
    return out, api_reference.build(out)


def test_the_reference_covers_every_public_name_and_module(built: tuple[Path, Any]) -> None:
    import solver

    out, report = built
    page = (out / "solver.html").read_text()
    for name in solver.__all__:
        assert f'id="{name}"' in page, f"solver.html has no entry for {name}"
    modules = {p.relative_to(out).with_suffix("").as_posix().replace("/", ".") for p in out.rglob("*.html")}
    assert {"solver.planning", "solver.formulation.internal_force", "solver.studies.placement"} <= modules
    # the paper's equations, as the docstrings give them, are on the pages
    assert "(8)" in (out / "solver" / "formulation" / "internal_force.html").read_text()
    assert report.pages == len(list(out.rglob("*.html")))


def test_no_broken_reference(built: tuple[Path, Any]) -> None:
    _, report = built
    assert report.broken == []
    assert set(report.warnings) == KNOWN_WARNINGS


def test_every_public_name_has_a_docstring_but_the_known_gaps(built: tuple[Path, Any]) -> None:
    _, report = built
    assert report.undocumented == [], f"public names without a docstring: {report.undocumented}"


def test_the_checker_finds_a_planted_gap_and_a_broken_reference(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A package ``solver_planted`` whose result type has an undocumented property and whose docstring names a
    missing function; ``solver`` prefixes are what the checker follows, so the package is named like it."""
    pkg = tmp_path / "solver_planted"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(
        textwrap.dedent(
            '''
            """A planted package: see ``solver_planted.core.missing``."""

            from solver_planted.core import Result, run

            __all__ = ["Result", "run", "undocumented"]


            def undocumented() -> None:
                pass
            '''
        )
    )
    (pkg / "core.py").write_text(
        textwrap.dedent(
            '''
            """Core."""

            from dataclasses import dataclass


            @dataclass(frozen=True)
            class Result:
                value: float

                @property
                def doubled(self) -> float:
                    return 2 * self.value


            def run() -> Result:
                """Run (``solver_planted.core.Result`` resolves)."""
                return Result(1.0)
            '''
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(api_reference, "REFERENCE", api_reference.re.compile(r"``(solver_planted(?:\.\w+)+)``"))
    report = api_reference.build(tmp_path / "out", "solver_planted")
    assert report.undocumented == [
        "solver_planted.Result",  # a dataclass's generated signature is no docstring
        "solver_planted.core.Result.doubled",
        "solver_planted.undocumented",
    ]
    assert report.broken == ["solver_planted: ``solver_planted.core.missing`` does not resolve"]
    assert not report.clean
