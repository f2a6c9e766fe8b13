"""The architecture page against the code: a row for every module, the imports between packages as they are.

``docs/dev/architecture.md`` is the one map of ``solver/`` and ``app/``. A module added, moved or removed
without its row, or an import between packages added or dropped without the import table, fails here with
the rows to write.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from tests.helpers import ROOT

PAGE = ROOT / "docs" / "dev" / "architecture.md"
TOPS = ("solver", "app")
#: A table row whose first cell is one backticked path of a Python file: ``| `solver/plan.py` | ... |``.
MODULE_ROW = re.compile(r"^\| `((?:solver|app)/[\w/]+\.py)` \|", flags=re.M)
#: A backticked dotted name of the project: ``solver.io``, ``app.web``, ``solver``.
DOTTED = re.compile(r"`((?:solver|app)(?:\.\w+)*)`")
IMPORT_HEADING = "## Which package imports which"


def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Map every module of ``solver/`` and ``app/`` under ``root`` by its dotted name to its file.

    Parameters
    ----------
    root : Path
        The checkout to read.

    Returns
    -------
    dict[str, Path]
        ``"solver.io.scenario"`` -> ``root/solver/io/scenario.py``; a package is named by its
        ``__init__.py`` (``"solver.io"``).
    """
    found = {}
    for top in TOPS:
        for path in sorted((root / top).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def group(name: str, root: Path = ROOT) -> str:
    """Name the unit of the import table that holds module ``name``.

    Parameters
    ----------
    name : str
        A dotted module name of the project.
    root : Path
        The checkout, to tell subpackages from modules.

    Returns
    -------
    str
        The subpackage (``solver.io`` for ``solver.io.scenario``), a top-level module of ``solver``
        itself (``solver.plan``), ``solver`` for the package, or ``app`` for ``app`` and ``app.__main__``.
    """
    parts = name.split(".")
    if len(parts) > 1 and (root / parts[0] / parts[1]).is_dir():
        return ".".join(parts[:2])
    if parts[0] == "app":
        return "app"
    return name


def imported(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """List the project modules that module ``name`` imports, wherever the import statement stands.

    Parameters
    ----------
    name : str
        The importing module's dotted name.
    path : Path
        Its file.
    known : dict[str, Path]
        Every module of the project (``module_files``).

    Returns
    -------
    set[str]
        Dotted names of project modules: module-level, function-level and ``TYPE_CHECKING`` imports
        alike, each resolved to the longest module it names.
    """
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: list[str] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            targets += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, *([node.module] if node.module else [])])
            targets += [f"{base}.{alias.name}" for alias in node.names]
    found = set()
    for target in targets:
        while target not in known and "." in target:
            target = target.rpartition(".")[0]
        if target in known:
            found.add(target)
    return found


def code_imports(root: Path = ROOT) -> dict[str, set[str]]:
    """Map each unit of the import table to the other units it imports from.

    Parameters
    ----------
    root : Path
        The checkout to read.

    Returns
    -------
    dict[str, set[str]]
        Every unit (``group``) of ``solver/`` and ``app/``, with the set of other units that any of its
        modules imports (possibly empty).
    """
    known = module_files(root)
    table: dict[str, set[str]] = {group(name, root): set() for name in known}
    for name, path in known.items():
        here = group(name, root)
        table[here] |= {group(t, root) for t in imported(name, path, known)} - {here}
    return table


def page_modules(text: str) -> set[str]:
    """Read the module paths that the page's rows name in their first cell.

    Parameters
    ----------
    text : str
        The page's markdown.

    Returns
    -------
    set[str]
        Paths such as ``solver/io/scenario.py``.
    """
    return set(MODULE_ROW.findall(text))


def page_imports(text: str) -> dict[str, set[str]]:
    """Read the page's import table: each unit and the units its row says it imports from.

    Parameters
    ----------
    text : str
        The page's markdown.

    Returns
    -------
    dict[str, set[str]]
        Unit -> the backticked names of the row's second cell.
    """
    assert IMPORT_HEADING in text, f"the page has no section {IMPORT_HEADING!r}"
    section = text[text.index(IMPORT_HEADING) :]
    section = section[: section.index("\n## ", 1)]
    table = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and (unit := DOTTED.fullmatch(cells[0])):
            table[unit.group(1)] = set(DOTTED.findall(cells[1]))
    return table


def test_the_readers_find_what_they_are_given() -> None:
    """The page's readers pick module rows and import rows, and nothing from other tables."""
    text = (
        "| `solver/a.py` | holds a |\n| `docs/x.md` | not a module |\n| `solver/b/c.py` | c |\n"
        f"{IMPORT_HEADING}\n\n| package | imports from | notes |\n|---|---|---|\n"
        "| `solver.b` | `solver.errors`, `solver` | on `solver.c` |\n| `solver.errors` | | |\n\n## Next\n"
        "| `solver.z` | `solver.y` | |\n"
    )
    assert page_modules(text) == {"solver/a.py", "solver/b/c.py"}
    assert page_imports(text) == {"solver.b": {"solver.errors", "solver"}, "solver.errors": set()}


def test_the_import_reader_sees_every_kind_of_import(tmp_path: Path) -> None:
    """Module-level, relative, function-level and type-checking imports all count; outside ones do not."""
    (tmp_path / "solver" / "io").mkdir(parents=True)
    (tmp_path / "app").mkdir()
    for rel in ("solver/__init__.py", "solver/errors.py", "solver/plan.py", "solver/io/__init__.py", "app/__init__.py"):
        (tmp_path / rel).write_text("")
    (tmp_path / "solver" / "io" / "scenario.py").write_text(
        "import numpy\nfrom typing import TYPE_CHECKING\nfrom ..errors import ScenarioError\n"
        "if TYPE_CHECKING:\n    from solver.plan import Plan\n"
        "def f():\n    import app\n"
    )
    known = module_files(tmp_path)
    assert imported("solver.io.scenario", known["solver.io.scenario"], known) == {"solver.errors", "solver.plan", "app"}
    assert code_imports(tmp_path)["solver.io"] == {"solver.errors", "solver.plan", "app"}
    assert code_imports(tmp_path)["solver.errors"] == set()


def test_every_module_has_a_row_and_every_row_a_module() -> None:
    """One row per module of solver/ and app/: none missing, none left over from a module that went."""
    rows = page_modules(PAGE.read_text())
    files = {path.relative_to(ROOT).as_posix() for path in module_files().values()}
    missing, stale = sorted(files - rows), sorted(rows - files)
    assert not missing and not stale, f"{PAGE.name}: rows to add {missing}, rows naming no module {stale}"


def test_the_import_table_is_the_codes() -> None:
    """The page's table of imports between packages lists exactly what the code imports."""
    page, code = page_imports(PAGE.read_text()), code_imports()
    assert set(page) == set(code), (
        f"units to add {sorted(set(code) - set(page))}, to drop {sorted(set(page) - set(code))}"
    )
    wrong = {
        unit: {"add": sorted(code[unit] - page[unit]), "drop": sorted(page[unit] - code[unit])}
        for unit in code
        if page[unit] != code[unit]
    }
    assert not wrong, f"{PAGE.name}, import table rows to correct: {wrong}"
