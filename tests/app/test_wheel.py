"""The sdist and the wheel (``python -m build``, the Dockerfile's build stage): complete metadata, the presets
inside, and, installed in a virtual environment and run from a folder outside the checkout, ``graspless
--version``, ``graspless solve`` of a packaged preset (by name and by its packaged path) and ``import solver``.

The build and the install are the Docker replay's (``tests.installed``): one per test session.
"""

from __future__ import annotations

import email.parser
import json
import tarfile
import zipfile
from pathlib import Path

import pytest

from solver._version import __version__
from tests.helpers import ROOT
from tests.installed import Installed, installed

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def image(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    return installed(tmp_path_factory.mktemp("image"))


@pytest.fixture
def outside(tmp_path: Path) -> Path:
    """A working folder outside the checkout."""
    assert not tmp_path.resolve().is_relative_to(ROOT)
    return tmp_path


def _metadata(wheel: Path) -> email.message.Message:
    with zipfile.ZipFile(wheel) as z:
        name = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        return email.parser.Parser().parsestr(z.read(name).decode())


def test_the_wheel_has_complete_metadata(image: Installed) -> None:
    meta = _metadata(image.wheel)
    assert meta["Name"] == "graspless" and meta["Version"] == __version__
    assert meta["License-Expression"] == "MIT" and meta.get_all("License-File") == ["LICENSE"]
    assert meta["Requires-Python"] == ">=3.11" and meta["Summary"]
    classifiers = set(meta.get_all("Classifier") or [])
    assert {"Typing :: Typed", "Intended Audience :: Science/Research", "Programming Language :: Python :: 3.11"} <= (
        classifiers
    )
    for url in meta.get_all("Project-URL") or []:  # none, or relative links (the project has no public address)
        assert "://" not in url, url
    requires = meta.get_all("Requires-Dist") or []
    assert any(r.startswith("cma") for r in requires) and any(r.startswith("highspy") for r in requires)
    assert meta["Description-Content-Type"] == "text/markdown" and "# graspless" in meta.get_payload()


def test_the_wheel_carries_the_packages_the_presets_and_the_license(image: Installed) -> None:
    with zipfile.ZipFile(image.wheel) as z:
        names = set(z.namelist())
        dist = next(n.split("/")[0] for n in names if n.endswith(".dist-info/METADATA"))
        assert {"solver/py.typed", "app/py.typed", "solver/__init__.py", "app/cli/main.py"} <= names
        assert f"{dist}/licenses/LICENSE" in names
        assert "[console_scripts]\ngraspless = app.cli:main" in z.read(f"{dist}/entry_points.txt").decode()
        shipped = {n.removeprefix("solver/assets/"): z.read(n) for n in names if n.startswith("solver/assets/")}
    files = [p for p in (ROOT / "assets").rglob("*") if p.is_file()]
    checkout = {p.relative_to(ROOT / "assets").as_posix(): p.read_bytes() for p in files}
    assert shipped == checkout, "the wheel's presets are the checkout's assets/, byte for byte"
    assert not any(n.startswith(("tests/", "benchmarks/", "examples/", "assets/")) for n in names)
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)


def test_the_sdist_builds_the_wheel_from_what_it_holds(image: Installed) -> None:
    with tarfile.open(image.sdist) as t:
        top = f"graspless-{__version__}/"
        names = {m.name.removeprefix(top) for m in t.getmembers()}
    assert {"PKG-INFO", "pyproject.toml", "LICENSE", "README.md", "solver/py.typed", "app/py.typed"} <= names
    assert {f"assets/{p.relative_to(ROOT / 'assets').as_posix()}" for p in (ROOT / "assets").rglob("*.json")} <= names
    assert "assets/meshes/wedge.stl" in names


def test_version_from_outside_the_checkout(image: Installed, outside: Path) -> None:
    r = image.run("graspless", "--version", cwd=outside)
    assert r.returncode == 0 and r.stdout.strip() == f"graspless {__version__}", r.stdout + r.stderr


def test_solve_a_packaged_preset_by_name(image: Installed, outside: Path) -> None:
    r = image.run("graspless", "solve", "ex1-pinch", "-q", "-o", "pinch.plan.json", cwd=outside)
    assert r.returncode == 0, r.stdout + r.stderr
    plan = json.loads((outside / "pinch.plan.json").read_text())
    assert plan["status"] == "stable" and plan["best"]["modes"] == ["force", "position"]
    assert abs(plan["best"]["stability"] - 2.372) < 1e-3
    r = image.run("graspless", "solve", "ex1-pinhc", "-q", cwd=outside)
    assert r.returncode == 2 and "ex1-pinhc" in r.stderr and "not found" in r.stderr, r.stderr


def test_solve_a_packaged_preset_by_its_path(image: Installed, outside: Path) -> None:
    """The mesh preset names ``../meshes/wedge.stl``: the mesh confinement holds inside the installed presets."""
    r = image.run("python", "-c", "import solver; print(solver.preset('mesh-wedge'))", cwd=outside)
    assert r.returncode == 0, r.stderr
    path = Path(r.stdout.strip())
    assert path.is_relative_to(image.venv) and path.is_file(), path
    r = image.run("graspless", "solve", str(path), "-q", "-o", "wedge.plan.json", cwd=outside)
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads((outside / "wedge.plan.json").read_text())["status"] == "stable"


def test_import_solver_from_outside_the_checkout(image: Installed, outside: Path) -> None:
    code = (
        "import solver, sys; p = solver.plan(solver.load_scenario(solver.preset('ex2-pinch'))); "
        "print(solver.__file__); print(p.status.value, round(p.best.stability, 4)); "
        "print(sorted(solver.presets('sweep')))"
    )
    r = image.run("python", "-c", code, cwd=outside)
    assert r.returncode == 0, r.stderr
    where, outcome, sweeps = r.stdout.splitlines()
    assert Path(where).is_relative_to(image.venv), where
    assert outcome == "stable 2.5496"
    assert sweeps == "['ex1-pinch-slide', 'ex2-tumble']"
