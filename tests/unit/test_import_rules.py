"""The import rules of the solver's packages: who may import whom, read from the code with ``ast``.

Every import counts: at the top of a module, inside a function, under ``if TYPE_CHECKING:``.  The rules
(each package's docstring says the same in words), lowest layer first:

- core (``solver._version``, ``errors``, ``tolerances``, ``modes``, ``kept``): nothing else of the solver;
- ``io`` and ``mechanics``, one layer (a scenario holds its object's geometry, a model is built from a
  scenario): core and each other, through the named modules only;
- ``formulation`` (the paper): core, ``mechanics``, and of ``backends`` the one LP interface
  ``backends.highs``; never ``exact``, ``analysis``, ``studies``;
- ``backends``: core, ``mechanics`` and ``formulation.lp``, nothing else above;
- ``exact`` (the fast method): core, ``mechanics``, ``formulation``, ``backends``;
- ``methods`` (the table): ``formulation``, ``exact`` and what they may;
- ``analysis``: ``formulation``, ``exact``, ``backends`` and below;
- ``planning`` and ``plan_writer``: everything above but ``studies``;
- ``studies``: everything in the solver but ``task``;
- ``task`` (whole manipulations): everything in the solver;
- ``sim`` (the physics check in MuJoCo): everything in the solver but ``task``;
- nothing in the solver imports ``app``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.helpers import ROOT

CORE = frozenset({"solver._version", "solver.errors", "solver.tolerances", "solver.modes", "solver.kept"})


@dataclass(frozen=True)
class Rule:
    """What a unit (package or top-level module) may import: whole ``units``, and single ``modules``."""

    units: frozenset[str]
    modules: frozenset[str] = frozenset()


def _rule(*units: str, modules: tuple[str, ...] = ()) -> Rule:
    return Rule(CORE | {f"solver.{u}" for u in units}, frozenset(f"solver.{m}" for m in modules))


ABOVE_FORMULATION = ("io", "mechanics", "formulation", "backends", "exact", "methods", "analysis")
PLANNING = ("planning", "plan_writer")

RULES: dict[str, Rule] = {
    **{core: _rule() for core in CORE},
    "solver.io": _rule(
        "io", modules=("mechanics.geometry", "mechanics.solids", "mechanics.contacts", "mechanics.rotation")
    ),
    "solver.mechanics": _rule("mechanics", modules=("io.limits", "io.scenario")),
    "solver.formulation": _rule("mechanics", "formulation", modules=("backends.highs",)),
    "solver.backends": _rule("mechanics", "backends", modules=("formulation.lp",)),
    "solver.exact": _rule("mechanics", "formulation", "backends", "exact"),
    "solver.methods": _rule("mechanics", "formulation", "backends", "exact", "methods"),
    "solver.analysis": _rule("mechanics", "formulation", "backends", "exact", "analysis"),
    "solver.planning": _rule(*ABOVE_FORMULATION, *PLANNING),
    "solver.plan_writer": _rule(*ABOVE_FORMULATION, *PLANNING),
    "solver.studies": _rule(*ABOVE_FORMULATION, *PLANNING, "studies"),
    "solver.task": _rule(*ABOVE_FORMULATION, *PLANNING, "studies", "task"),
    "solver.sim": _rule(*ABOVE_FORMULATION, *PLANNING, "studies", "sim"),
}


def is_module(name: str) -> bool:
    """Whether ``name`` (dotted) is a module or package of the checkout."""
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def module_name(path: Path) -> str:
    """Return the dotted module name of a file of the checkout."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def unit_of(module: str) -> str:
    """Return the unit of a module: its package below ``solver`` (``solver.io``), or itself (``solver.methods``)."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) >= 2 else module


def imports_of(source: str, module: str) -> set[str]:
    """Every module of the checkout that ``source`` (the text of ``module``) imports, anywhere in it."""
    out: set[str] = set()
    package = module if is_module(module) and ROOT.joinpath(*module.split("."), "__init__.py").is_file() else None
    base_parts = (package or module.rpartition(".")[0]).split(".")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the importing module's package
                parts = base_parts[: len(base_parts) - (node.level - 1)]
                base = ".".join([*parts, node.module] if node.module else parts)
            else:
                base = node.module or ""
            for alias in node.names:
                candidate = f"{base}.{alias.name}"
                out.add(candidate if is_module(candidate) else base)
    return {m for m in out if m.split(".")[0] in ("solver", "app")}


def violations(source: str, module: str) -> list[str]:
    """Return the imports of ``module`` that its unit's rule forbids."""
    bad = []
    for target in sorted(imports_of(source, module)):
        if target.split(".")[0] == "app":
            bad.append(f"{module} imports {target}: nothing in the solver imports the app")
            continue
        unit = unit_of(module)
        if unit == "solver" or target == "solver" or unit_of(target) == unit:
            continue  # the package's table of public names; a unit's own modules
        rule = RULES[unit]
        if unit_of(target) in rule.units or any(target == m or target.startswith(m + ".") for m in rule.modules):
            continue
        bad.append(f"{module} imports {target}")
    return bad


SOLVER = sorted((ROOT / "solver").rglob("*.py"))


@pytest.mark.parametrize("path", SOLVER, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_solver_module_keeps_its_packages_import_rule(path: Path) -> None:
    """No import of the module breaks its package's rule."""
    assert violations(path.read_text(), module_name(path)) == []


def test_every_unit_has_a_rule_and_the_rules_look_at_something() -> None:
    """A new package gets a rule, and the checker sees the imports it should."""
    units = {unit_of(module_name(p)) for p in SOLVER} - {"solver"}
    assert units <= set(RULES), sorted(units - set(RULES))
    assert len(SOLVER) >= 60
    assert imports_of((ROOT / "solver/formulation/search.py").read_text(), "solver.formulation.search") >= {
        "solver.formulation.admissibility",
        "solver.formulation.method",
    }


@pytest.mark.parametrize(
    "line",
    [
        "from solver.exact.lattice import InternalForceLattice",
        "from solver.exact import warm",
        "import solver.exact.fast",
        "from solver.backends.nnls import nnls",
        "from solver.studies.sweep import sweep",
        "from solver.analysis import analyse_plan",
        "from solver.methods import method_for",
        "from app.cli import main",
        "from ..exact.lattice import bits",
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from solver.exact.warm import WarmStart",
        "def f():\n    from solver.exact.lattice import InternalForceLattice\n    return InternalForceLattice",
    ],
)
def test_the_rule_catches_an_import_of_the_fast_method_into_formulation(line: str) -> None:
    """Every form of import of the fast method (or above) into formulation/ is caught."""
    assert violations(line, "solver.formulation.search"), line


@pytest.mark.parametrize(
    ("line", "module"),
    [
        ("from solver.backends import highs", "solver.formulation.reference"),
        ("from solver.backends.highs import solve_dense", "solver.formulation.reference"),
        ("from solver.formulation.lp import LPStatus", "solver.backends.highs"),
        ("from solver.mechanics.geometry import Body", "solver.io.shapes"),
        ("from solver.exact.warm import WarmStart", "solver.studies.sweep"),
        ("from . import lp", "solver.formulation.search"),
    ],
)
def test_the_rule_allows_what_it_names(line: str, module: str) -> None:
    """The named exceptions (the LP interface, formulation.lp, the geometry) pass."""
    assert violations(line, module) == []


@pytest.mark.parametrize(
    ("line", "module"),
    [
        ("from solver.formulation.stability import build_stability_lp", "solver.backends.highs"),
        ("from solver.formulation.search import Combination", "solver.io.plan_file"),
        ("from solver.planning import Plan", "solver.io.plan_file"),
        ("from solver.formulation.lp import LPStatus", "solver.mechanics.model"),
        ("from solver.mechanics.model import GraspModel", "solver.io.scenario"),
        ("from solver.io.plan_file import read_plan", "solver.mechanics.model"),
        ("from solver.studies.batch import batch", "solver.planning"),
        ("from solver.io.scenario import Scenario", "solver.errors"),
        ("from solver.analysis import analyse_plan", "solver.exact.fast"),
    ],
)
def test_the_rule_forbids_the_other_layers(line: str, module: str) -> None:
    """Imports up the layers are caught in every package."""
    assert violations(line, module), (line, module)


PACKAGES = sorted(p.parent for p in (ROOT / "solver").glob("*/__init__.py"))


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.name)
def test_each_package_says_what_it_holds_and_may_import(package: Path) -> None:
    """The package's docstring lists each of its modules (one line each) and says what it may import."""
    doc = ast.get_docstring(ast.parse((package / "__init__.py").read_text())) or ""
    assert "May import" in doc, f"{package.name}: no 'May import' paragraph"
    for module in sorted(p.stem for p in package.glob("*.py") if p.stem != "__init__"):
        assert f"``{module}``" in doc, f"{package.name}: the docstring does not name the module {module}"
