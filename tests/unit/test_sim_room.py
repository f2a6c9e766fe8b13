"""The physics check has a room of its own: nothing else in solver/ imports it, and ``import solver`` (or a plan)
loads no MuJoCo."""

from __future__ import annotations

import ast

from tests.helpers import ROOT, SCENARIOS, modules_after

SIM = ROOT / "solver" / "sim"


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node of ``tree`` except those under ``if TYPE_CHECKING:`` (imports for the type checker only)."""
    out: list[ast.AST] = []
    todo = [tree]
    while todo:
        node = todo.pop()
        out.append(node)
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))
    return out


def imported_modules(path) -> set[str]:
    """Every module a file imports when it runs (``import a.b``, ``from a.b import c``, relative ones resolved)."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out = set()
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base]) if base else ".".join(parts)
            out.add(base)
            out |= {f"{base}.{alias.name}" for alias in node.names}
    return out


def test_no_module_of_solver_outside_its_room_imports_the_physics_check() -> None:
    outside = [p for p in sorted((ROOT / "solver").rglob("*.py")) if SIM not in p.parents]
    assert len(outside) > 60  # the scan looks at the solver
    offenders = {
        str(p.relative_to(ROOT)): sorted(
            m for m in imported_modules(p) if m == "solver.sim" or m.startswith("solver.sim.")
        )
        for p in outside
    }
    assert not {k: v for k, v in offenders.items() if v}


def test_the_scan_would_see_an_import_of_the_room() -> None:
    probe = ROOT / "solver" / "_probe_for_the_room_test.py"
    probe.write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import solver.sim.result\n"
        "from solver.sim import simulate\nimport solver.sim.run\nfrom .sim.scene import scene_of\n"
        "def f():\n    import solver.sim.study\n"
    )
    try:
        found = imported_modules(probe)
        assert {"solver.sim", "solver.sim.run", "solver.sim.scene", "solver.sim.study"} <= found
        assert "solver.sim.result" not in found  # for the type checker only
    finally:
        probe.unlink()


def test_import_solver_and_a_plan_load_no_mujoco() -> None:
    mods = modules_after(
        "import solver\n"
        "assert callable(solver.simulate)\n"  # the name resolves lazily
        f"solver.plan(solver.load_scenario({str(SCENARIOS / 'ex1-pinch.json')!r}))\n"
    )
    assert "mujoco" not in mods


def test_a_simulation_does_load_mujoco() -> None:
    """The lazy import is where it is needed (so the test above can fail)."""
    mods = modules_after(
        "import solver\n"
        f"s = solver.load_scenario({str(SCENARIOS / 'ex1-push.json')!r})\n"
        "from solver.sim.scene import scene_of\n"
        "from solver.sim.mjcf import compile_model, model_xml, physics_of\n"
        "from solver.modes import Mode\n"
        "sc = scene_of(s)\n"
        "compile_model(model_xml(sc, (Mode.POSITION,) * sc.n, physics_of(sc)))\n"
    )
    assert "mujoco" in mods
