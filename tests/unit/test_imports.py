"""The import graph of the command line and of a plan (issue 21): what is loaded, not how long it takes.

Each case runs in a fresh interpreter (``sys.modules`` of this one is full of
everything the other tests loaded) and prints the modules it ended with.
"""

from __future__ import annotations

import json

import pytest

from tests.helpers import ROOT, SCENARIOS, modules_after

HEAVY = ("numpy", "scipy", "trimesh", "highspy", "osqp", "viser", "dask", "distributed", "plotly", "tqdm")
#: scipy's packages that the default method never needs: their imports (scipy._lib's array-API layer
#: pulls in numpy.f2py and numpy.testing) cost more than a small study.
SLOW_SCIPY = ("scipy.sparse", "scipy.linalg", "scipy._lib._util", "scipy.optimize")


def top_level(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


def slow_scipy(modules: set[str]) -> set[str]:
    """The modules of ``SLOW_SCIPY`` (or under them) among ``modules``."""
    return {m for m in modules if any(m == s or m.startswith(s + ".") for s in SLOW_SCIPY)}


def cli(*args: str) -> str:
    """Code that runs ``graspless ARGS`` as the entry point does, and survives argparse's exit."""
    return f"from app.cli import main\ntry:\n    main({list(args)!r})\nexcept SystemExit:\n    pass"


@pytest.mark.parametrize(
    "args", [["--version"], ["--help"], ["solve", "--help"], ["serve", "--help"], ["simulate", "--help"]]
)
def test_version_and_help_import_nothing_heavy(args: list[str]) -> None:
    mods = modules_after(cli(*args))
    assert not top_level(mods) & set(HEAVY), sorted(top_level(mods) & set(HEAVY))
    assert {m for m in mods if m.startswith("solver")} <= {"solver", "solver._version", "solver.io", "solver.io.atomic"}


@pytest.mark.parametrize("command", ["solve", "map", "sweep"])
def test_a_subcommand_builds_its_own_parser_alone(command: str) -> None:
    """``graspless map ...`` imports no other subcommand's module (``serve``'s pulls in the planner's admission)."""
    mods = modules_after(cli(command, "--help"))
    assert f"app.cli.{command}" in mods
    others = {f"app.cli.{c}" for c in ("solve", "serve", "sweep", "map", "place", "batch", "task", "simulate")}
    assert not (others - {f"app.cli.{command}"}) & mods, sorted((others - {f"app.cli.{command}"}) & mods)
    assert "app.web.admission" not in mods


def test_version_builds_no_subcommand_parser() -> None:
    mods = modules_after(cli("--version"))
    assert not {m for m in mods if m.startswith("app.cli.") and m not in ("app.cli.main",)}, sorted(mods)


def test_import_solver_is_cheap_and_complete() -> None:
    """``import solver`` loads no numpy; every public name is still there, and ``solver.plan`` is the function."""
    mods = modules_after("import solver")
    assert not top_level(mods) & set(HEAVY)
    code = (
        "import solver, types\n"
        "missing = [n for n in solver.__all__ if not hasattr(solver, n)]\n"
        "assert not missing, missing\n"
        "assert type(solver) is types.ModuleType, type(solver)  # no class swap for the function plan\n"
        "import solver.planning\n"
        "assert isinstance(solver.plan, types.FunctionType), solver.plan\n"
        "from solver.planning import choose_best\n"
        "assert solver.__version__\n"
    )
    modules_after(code)


@pytest.mark.parametrize("name", ["ex1-pinch", "ex3-pinch-x"])
def test_plan_of_a_box_or_pyramid_imports_no_trimesh_nor_scipy_optimize(name: str) -> None:
    mods = modules_after(
        "import solver\n"
        f"p = solver.plan(solver.load_scenario({str(SCENARIOS / (name + '.json'))!r}))\n"
        "assert p.status is solver.PlanStatus.STABLE\n"
        "p.to_json()\n"
    )
    assert "numpy" in mods and "solver.exact.block_simplex" in mods  # the case really solved
    assert "trimesh" not in mods
    assert not {m for m in mods if m == "scipy.optimize" or m.startswith("scipy.optimize.")}
    assert not top_level(mods) & {"viser", "dask", "distributed", "plotly", "rtree"}


@pytest.mark.parametrize("name", ["ex1-pinch", "ex3-pinch-x"])
def test_a_plan_by_the_default_method_imports_no_scipy_sparse_nor_linalg(name: str) -> None:
    """The fast method builds no sparse matrix here, and its LAPACK routines come without scipy.linalg."""
    mods = modules_after(
        "import solver\n"
        f"p = solver.plan(solver.load_scenario({str(SCENARIOS / (name + '.json'))!r}))\n"
        "assert p.status is solver.PlanStatus.STABLE\n"
    )
    assert "solver.exact.block_simplex" in mods and "solver.backends.lapack" in mods  # the path that needs LAPACK
    assert not slow_scipy(mods), sorted(slow_scipy(mods))


def test_the_reference_method_still_loads_scipy_sparse() -> None:
    """The lazy imports are where the sparse matrices are built: the reference's LPs (so the test above can fail)."""
    mods = modules_after(
        "import solver\n"
        f"p = solver.plan(solver.load_scenario({str(SCENARIOS / 'ex1-pinch.json')!r}), method='reference')\n"
        "assert p.status is solver.PlanStatus.STABLE\n"
    )
    assert "scipy.sparse" in mods


def test_cli_solve_of_a_box_imports_no_trimesh(tmp_path) -> None:
    """No trimesh nor scipy.linalg; scipy.sparse comes with OSQP (the plan file's nominal forces need it)."""
    out = tmp_path / "p.json"
    mods = modules_after(cli("solve", str(SCENARIOS / "ex1-pinch.json"), "-o", str(out), "-q"))
    assert json.loads(out.read_text())["status"] == "stable"
    assert "trimesh" not in mods and "scipy.optimize" not in mods
    assert "osqp" in mods and not {m for m in mods if m == "scipy.linalg" or m.startswith("scipy.linalg.")}


def test_map_and_sweep_of_a_box_import_no_trimesh_nor_osqp(tmp_path) -> None:
    """A map's faces of a box come without trimesh, and neither study computes nominal forces (OSQP)."""
    out = tmp_path / "m.json"
    args = ("map", str(SCENARIOS / "ex1-pinch.json"), "--finger", "0", "--samples", "20", "-o", str(out), "-q")
    mods = modules_after(cli(*args))
    assert len(json.loads(out.read_text())["points"]) == 20
    assert not top_level(mods) & {"trimesh", "osqp", "jinja2", "distributed"}
    sweep = ROOT / "assets" / "sweeps" / "ex2-tumble.json"
    mods = modules_after(cli("sweep", str(sweep), "-o", str(tmp_path / "s.json"), "-q", "--workers", "0"))
    assert json.loads((tmp_path / "s.json").read_text())["format"] == "graspless-schedule/1"
    assert not top_level(mods) & {"trimesh", "osqp", "jinja2", "distributed"}


@pytest.mark.parametrize("extra", [[], ["--workers", "0"]])
def test_quiet_map_and_sweep_of_a_box_import_no_slow_scipy_nor_tqdm(tmp_path, extra: list[str]) -> None:
    """As typed (default options, ``-q``): no scipy.sparse, scipy.linalg nor tqdm before the answer."""
    out = tmp_path / "m.json"
    mods = modules_after(cli("map", str(SCENARIOS / "ex1-pinch.json"), "--finger", "0", "-o", str(out), "-q", *extra))
    assert len(json.loads(out.read_text())["points"]) > 0
    assert not slow_scipy(mods) and "tqdm" not in mods, sorted(slow_scipy(mods) | ({"tqdm"} & mods))
    sweep = ROOT / "assets" / "sweeps" / "ex2-tumble.json"
    mods = modules_after(cli("sweep", str(sweep), "-o", str(tmp_path / "s.json"), "-q", *extra))
    assert json.loads((tmp_path / "s.json").read_text())["format"] == "graspless-schedule/1"
    assert not slow_scipy(mods) and "tqdm" not in mods, sorted(slow_scipy(mods) | ({"tqdm"} & mods))


#: What the study commands of a box need on none of their paths: HiGHS (the block simplex and the master
#: problem's own dual simplex settle every LP of these maps and sweeps; HiGHS is the fallback), numpy.ma
#: (numpy 2.4's ``np.unique`` imports it), ``importlib.resources`` with ``zipfile`` (the assets folder), and
#: what only a plan file needs (its writer, the nominal forces).
NOT_FOR_STUDIES = (
    "highspy",
    "numpy.ma",
    "importlib.resources",
    "zipfile",
    "solver.plan_writer",
    "solver.backends.nominal",
)
#: What a study in this process (``--workers 0``) needs besides: nothing of the local processes.
NOT_IN_PROCESS = ("multiprocessing", "concurrent.futures", "logging")


@pytest.mark.parametrize("extra", [[], ["--workers", "0"]])
def test_map_and_sweep_of_a_box_import_no_highs_nor_numpy_ma(tmp_path, extra: list[str]) -> None:
    """As typed (``-q``): nothing of ``NOT_FOR_STUDIES``; with ``--workers 0`` nothing of ``NOT_IN_PROCESS``."""
    unwanted = set(NOT_FOR_STUDIES) | (set(NOT_IN_PROCESS) if extra else set())
    out = tmp_path / "m.json"
    mods = modules_after(cli("map", str(SCENARIOS / "ex1-pinch.json"), "--finger", "0", "-o", str(out), "-q", *extra))
    assert sum(p["status"] == "stable" for p in json.loads(out.read_text())["points"]) > 0  # plans were made
    assert not mods & unwanted, sorted(mods & unwanted)
    sweep = ROOT / "assets" / "sweeps" / "ex2-tumble.json"
    mods = modules_after(cli("sweep", str(sweep), "-o", str(tmp_path / "s.json"), "-q", *extra))
    assert json.loads((tmp_path / "s.json").read_text())["status"] != "no-stable-mode"
    assert not mods & unwanted, sorted(mods & unwanted)


def test_highspy_is_imported_at_the_first_lp_highs_solves() -> None:
    """The lazy import is where it is needed (so the test above can fail): an LP through the HiGHS backend."""
    mods = modules_after("import solver.backends.highs, solver.exact.warm, solver.planning\n")
    assert "highspy" not in mods
    mods = modules_after(
        "import numpy as np, scipy.sparse as sp\n"
        "from solver.backends import highs\n"
        "from solver.formulation.lp import LinearProgram, LPStatus\n"
        "lp = LinearProgram(np.ones(2), sp.csc_matrix(np.array([[1.0, 2.0]])), np.array([2.0]),\n"
        "    np.array([np.inf]), np.zeros(2), np.full(2, np.inf), False)\n"
        "assert highs.solve(lp).status is LPStatus.OPTIMAL\n"
    )
    assert "highspy" in mods


def test_a_mesh_scenario_still_loads_trimesh() -> None:
    """The lazy import is where it is needed: a mesh file is read by trimesh (so this test can fail)."""
    mods = modules_after(f"import solver\nsolver.load_scenario({str(SCENARIOS / 'mesh-wedge.json')!r})\n")
    assert "trimesh" in mods
