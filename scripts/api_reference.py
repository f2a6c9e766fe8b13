"""Build the API reference of ``solver`` with pdoc, and check it: docstrings present, references resolved.

    python scripts/api_reference.py [-o build/api] [--check]

The reference is static HTML generated from the docstrings (numpy
convention, the paper's equations as the docstrings give them, math by
KaTeX): ``solver`` and every one of its modules, the package page listing
its public names (``solver.__all__``).  Checked, each a list in the report:

- ``undocumented``: a public name of ``solver.__all__``, a result type (a
  class of ``solver`` that a public function returns or a public class
  holds, followed transitively), or a public method or property of those
  classes, without a docstring of its own (a dataclass's generated
  signature, or a docstring inherited from a base, does not count);
- ``broken``: a name in a docstring written as ````solver.xxx```` that does
  not resolve, and a link of the generated HTML to a page or anchor that is
  not there;
- ``warnings``: what pdoc warned of while reading the modules (a module that
  does not import, a name in ``__all__`` that does not resolve).

``--check`` exits 1 when any list is not empty (CI runs the same check in
tests/unit/test_api_reference.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import pkgutil
import re
import sys
import types
import typing
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
#: A dotted name of the solver in a docstring's inline code: ``solver.io.paths.confine_mesh_path``.
REFERENCE = re.compile(r"``(solver(?:\.[A-Za-z_][A-Za-z0-9_]*)+)(?:\(\))?``")


@dataclass
class Report:
    """What a build found: the names without docstrings, the broken references, pdoc's warnings."""

    undocumented: list[str] = field(default_factory=list)
    broken: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    pages: int = 0

    @property
    def clean(self) -> bool:
        """No problem of any kind."""
        return not (self.undocumented or self.broken or self.warnings)


def own_docstring(obj: Any) -> str:
    """``obj``'s own docstring: empty for a dataclass's generated signature or a docstring it inherits."""
    doc = obj.__dict__.get("__doc__") if isinstance(obj, type) else getattr(obj, "__doc__", None)
    if isinstance(obj, property):
        doc = obj.__doc__ or (obj.fget.__doc__ if obj.fget else None)
    if not isinstance(doc, str):
        return ""
    if isinstance(obj, type) and dataclasses.is_dataclass(obj) and doc.startswith(f"{obj.__name__}("):
        return ""  # dataclasses write "Name(field: type, ...)" when there is no docstring
    return doc.strip()


def _solver_classes(annotation: Any) -> Iterator[type]:
    """Yield the classes of ``solver`` an annotation names (inside unions, tuples, containers)."""
    if isinstance(annotation, type):
        if annotation.__module__.startswith("solver"):
            yield annotation
        return
    for arg in typing.get_args(annotation):
        yield from _solver_classes(arg)


def _hints(obj: Any) -> dict[str, Any]:
    try:
        return typing.get_type_hints(obj)
    except Exception:  # an annotation that cannot be evaluated here names no result type
        return {}


def _public_members(cls: type) -> Iterator[tuple[str, Any]]:
    """Yield the public methods and properties ``cls`` defines itself (not its fields, not its bases')."""
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, (property, types.FunctionType, classmethod, staticmethod)):
            yield name, value.__func__ if isinstance(value, (classmethod, staticmethod)) else value


def _result_types(roots: Iterable[Any]) -> list[type]:
    """Find the classes of ``solver`` reachable from ``roots`` through return, field and property annotations."""
    seen: dict[type, None] = {}
    todo = list(roots)
    while todo:
        obj = todo.pop()
        found: list[type] = []
        if isinstance(obj, type):
            if obj in seen or not obj.__module__.startswith("solver"):
                continue
            seen[obj] = None
            for hint in _hints(obj).values():
                found += _solver_classes(hint)
            for _, member in _public_members(obj):
                fn = member.fget if isinstance(member, property) else member
                found += _solver_classes(_hints(fn).get("return"))
        elif callable(obj):
            found += _solver_classes(_hints(obj).get("return"))
        todo += [c for c in found if c not in seen]
    return list(seen)


def undocumented(package: types.ModuleType) -> list[str]:
    """List the public names, result types and their public methods and properties without a docstring."""
    exports: dict[str, str] = getattr(package, "_EXPORTS", {})
    missing: list[str] = []
    roots = []
    for name in package.__all__:
        value = getattr(package, name)
        if isinstance(value, type) or callable(value):
            roots.append(value)
            if not own_docstring(value):
                missing.append(f"{package.__name__}.{name}")
        elif not _variable_docstring(exports.get(name, package.__name__), name):
            missing.append(f"{package.__name__}.{name}")
    for cls in _result_types(roots):
        where = f"{cls.__module__}.{cls.__qualname__}"
        if cls not in roots and not own_docstring(cls):
            missing.append(where)
        missing += [f"{where}.{n}" for n, m in _public_members(cls) if not own_docstring(m)]
    return sorted(dict.fromkeys(missing))


def _variable_docstring(module_name: str, name: str) -> str:
    """Return a module-level constant's docstring as pdoc reads it (``#:`` comment or string after it)."""
    import pdoc.doc

    member = pdoc.doc.Module.from_name(module_name).members.get(name)
    return "" if member is None else member.docstring.strip()


def broken_references(package: types.ModuleType, modules: Iterable[types.ModuleType]) -> list[str]:
    """``solver.xxx`` names in docstrings (inline code) that do not resolve to a module or an object."""
    bad: list[str] = []
    for module in modules:
        for owner, doc in _docstrings(module):
            for ref in REFERENCE.findall(doc):
                if not _resolves(ref):
                    bad.append(f"{owner}: ``{ref}`` does not resolve")
    return sorted(dict.fromkeys(bad))


def _docstrings(module: types.ModuleType) -> Iterator[tuple[str, str]]:
    yield module.__name__, module.__doc__ or ""
    for name, value in vars(module).items():
        if getattr(value, "__module__", None) != module.__name__:
            continue
        if isinstance(value, type) or inspect.isfunction(value):
            yield f"{module.__name__}.{name}", value.__doc__ or ""
        if isinstance(value, type):
            for member_name, member in _public_members(value):
                yield f"{module.__name__}.{name}.{member_name}", getattr(member, "__doc__", None) or ""


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


class _Links(HTMLParser):
    """The ids and the local hrefs of one HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.hrefs: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(str(a["id"]))
        href = a.get("href") if tag == "a" else None
        if href and not href.startswith(("http://", "https://", "mailto:", "javascript:", "data:")):
            self.hrefs.append(href)


def broken_links(out: Path) -> list[str]:
    """Links of the generated pages to a page that is not there, or to an anchor missing from its page."""
    pages: dict[Path, _Links] = {}
    for page in out.rglob("*.html"):
        parser = _Links()
        parser.feed(page.read_text())
        pages[page.resolve()] = parser
    bad: list[str] = []
    for page, parsed in pages.items():
        for href in parsed.hrefs:
            path, _, anchor = href.partition("#")
            target = (page.parent / path).resolve() if path else page
            if target.suffix == ".html" and target not in pages:
                bad.append(f"{page.relative_to(out.resolve())}: {href}: no such page")
            elif anchor and target in pages and anchor not in pages[target].ids:
                bad.append(f"{page.relative_to(out.resolve())}: {href}: no such anchor")
    return sorted(dict.fromkeys(bad))


def build(out: Path, package_name: str = "solver") -> Report:
    """Render ``package_name`` and every submodule into ``out`` and check the reference (``Report``)."""
    import pdoc
    import pdoc.render

    package = importlib.import_module(package_name)
    for name in package.__all__:  # the lazy exports (PEP 562) bound, so that pdoc sees each as it is
        getattr(package, name)
    pdoc.render.configure(docformat="numpy", math=True, search=True, show_source=False)
    report = Report()
    # every module: pdoc follows only the submodules a package's __all__ names, and solver's names none
    names = [package_name, *(m.name for m in pkgutil.walk_packages(package.__path__, f"{package_name}."))]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc(*names, output_directory=out)
    # (pdoc notes that it walked a package's submodules itself as well: each page is written once)
    report.warnings = sorted(
        {
            f"{w.category.__name__}: {w.message}"
            for w in caught
            if "pdoc" in w.filename and "has already been added" not in str(w.message)
        }
    )
    modules = [m for n, m in sorted(sys.modules.items()) if n == package_name or n.startswith(f"{package_name}.")]
    report.undocumented = undocumented(package)
    report.broken = broken_references(package, modules) + broken_links(out)
    report.pages = sum(1 for _ in out.rglob("*.html"))
    return report


def main(argv: list[str] | None = None) -> int:
    """Build the reference; with ``--check``, exit 1 when a list of the report is not empty."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "build" / "api", help="folder (default build/api)")
    ap.add_argument("--check", action="store_true", help="exit 1 on an undocumented name or a broken reference")
    args = ap.parse_args(argv)
    report = build(args.output)
    lines = [f"wrote {report.pages} pages to {args.output}/ (open solver.html)"]
    for title, items in (
        ("public names without a docstring", report.undocumented),
        ("broken references", report.broken),
        ("pdoc warnings", report.warnings),
    ):
        if items:
            lines += [f"{title} ({len(items)}):", *(f"  {item}" for item in items)]
    sys.stdout.write("\n".join(lines) + "\n")
    return 1 if args.check and not report.clean else 0


if __name__ == "__main__":
    sys.exit(main())
