"""The app's layers hold: the state knows nothing of the web, viser's private parts are reached in one module,
the web features take narrow protocols, and no class of ours inherits from another to borrow its methods."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT

APP = ROOT / "app"
STATE = sorted((APP / "state").glob("*.py"))
ADAPTER = APP / "web" / "viser_adapter.py"


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def _imported(tree: ast.AST) -> set[str]:
    """Every module an ``import`` or ``from ... import`` names, at any depth (lazy imports too)."""
    out: set[str] = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.Import):
            out |= {a.name for a in n.names}
        elif isinstance(n, ast.ImportFrom) and n.module:
            out.add(n.module)
            out |= {f"{n.module}.{a.name}" for a in n.names}
    return out


def _private_viser_uses(tree: ast.AST) -> list[str]:
    """Private attributes reached on anything but ``self`` / ``cls``, and imports of viser's private modules."""
    hits = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Attribute) and n.attr.startswith("_") and not n.attr.startswith("__"):
            if not (isinstance(n.value, ast.Name) and n.value.id in ("self", "cls")):
                hits.append(ast.unparse(n))
        elif isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id in ("getattr", "setattr"):
            name = n.args[1] if len(n.args) > 1 else None
            if isinstance(name, ast.Constant) and isinstance(name.value, str) and name.value.startswith("_"):
                if not name.value.startswith("__"):
                    hits.append(ast.unparse(n))
    for m in _imported(tree):
        parts = m.split(".")
        if parts[0] == "viser" and any(p.startswith("_") or p == "infra" for p in parts[1:]):
            hits.append(f"import {m}")
    return hits


def test_there_is_a_state_layer() -> None:
    """The checks below look at something (a moved package would make them pass vacuously)."""
    assert len(STATE) >= 10 and ADAPTER.is_file()


@pytest.mark.parametrize("path", STATE, ids=lambda p: p.name)
def test_no_module_of_the_state_imports_the_web_or_viser(path: Path) -> None:
    bad = {m for m in _imported(_tree(path)) if m.split(".")[0] == "viser" or m.startswith(("app.web", "app.cli"))}
    assert not bad, f"{path.name} imports {sorted(bad)}"


def test_importing_the_state_loads_neither_viser_nor_the_web() -> None:
    names = [f"app.state.{p.stem}" for p in STATE if p.stem != "__init__"]
    code = (
        "import importlib, json, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    loaded = set(json.loads(r.stdout.splitlines()[-1]))
    assert "app.state.planner_state" in loaded
    assert not {m for m in loaded if m == "viser" or m.startswith(("viser.", "app.web", "app.cli"))}


def test_private_viser_parts_are_reached_only_through_the_adapter() -> None:
    elsewhere = {
        str(p.relative_to(ROOT)): hits
        for p in sorted(APP.rglob("*.py"))
        if p != ADAPTER and (hits := _private_viser_uses(_tree(p)))
    }
    assert not elsewhere, elsewhere
    assert _private_viser_uses(_tree(ADAPTER)), "the adapter reaches viser's private parts (or the check is blind)"


def test_each_private_use_in_the_adapter_says_what_it_reaches_and_why() -> None:
    """Every function of the adapter that reaches a private part has a docstring naming it."""
    tree = _tree(ADAPTER)
    for fn in [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]:
        hits = _private_viser_uses(fn)
        private = {h.split("'")[1] for h in hits if "'" in h} | {h.split(".")[-1] for h in hits if "'" not in h}
        doc = ast.get_docstring(fn) or ""
        for name in private:
            assert name in doc, f"viser_adapter.{fn.name} reaches {name} without saying so"


def test_web_parts_take_protocols_not_any() -> None:
    """No parameter naming a session (``session``, ``host``) is annotated ``Any``."""
    loose = []
    for p in sorted((APP / "web").glob("*.py")):
        for n in ast.walk(_tree(p)):
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef):
                for a in n.args.args + n.args.kwonlyargs:
                    if a.arg in ("session", "host") and (a.annotation is None or ast.unparse(a.annotation) == "Any"):
                        loose.append(f"{p.name}:{n.lineno} {n.name}({a.arg})")
    assert not loose, loose


def test_no_class_of_ours_inherits_from_another() -> None:
    """Composition over mixins: a class of the app derives from library classes only (Exception, Protocol...).

    A protocol may combine protocols (an interface of interfaces borrows no code).
    """
    classes = {p: [n for n in ast.walk(_tree(p)) if isinstance(n, ast.ClassDef)] for p in APP.rglob("*.py")}
    ours = {c.name for cs in classes.values() for c in cs}
    inherit = [
        f"{p.relative_to(ROOT)}: {c.name}({ast.unparse(b)})"
        for p, cs in classes.items()
        for c in cs
        if "Protocol" not in {ast.unparse(b) for b in c.bases}
        for b in c.bases
        if ast.unparse(b).split("[")[0].split(".")[-1] in ours
    ]
    assert len(ours) >= 30
    assert not inherit, inherit
