"""The examples run as a researcher runs them, assert what they show, and write only into the folder given.

Each script of ``examples/`` runs in a fresh process from an empty working
folder, with its output folder as its argument and the temporary folder
pointed into the test's own; the notebook (a jupytext script) is turned into
a notebook and executed headless by nbclient on a Python kernel.  Afterwards
the working folder is still empty, the checkout has no new or changed file,
and every example is listed in ``examples/README.md``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT

EXAMPLES = ROOT / "examples"
SCRIPTS = sorted(p for p in EXAMPLES.glob("*.py") if not p.name.startswith("notebook_"))
NOTEBOOKS = sorted(EXAMPLES.glob("notebook_*.py"))


def _checkout_state() -> str:
    r = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all", "--", "."],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return r.stdout


@pytest.fixture
def folders(tmp_path: Path) -> tuple[Path, Path, dict[str, str]]:
    """(an empty working folder, the output folder, an environment whose temporary folder is the test's)."""
    cwd, out, tmp = tmp_path / "cwd", tmp_path / "out", tmp_path / "tmp"
    for d in (cwd, out, tmp):
        d.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("GRASPLESS_EXAMPLES_OUT", "PYTHONPATH")}
    env.update({"TMPDIR": str(tmp), "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "Agg"})
    return cwd, out, env


def test_there_are_the_examples_the_readme_lists() -> None:
    names = {p.name for p in [*SCRIPTS, *NOTEBOOKS]}
    assert {
        "solve_a_scenario.py",
        "read_the_analysis.py",
        "sweep_a_tumble.py",
        "map_and_place.py",
        "batch_on_dask.py",
    } <= names and NOTEBOOKS
    readme = (EXAMPLES / "README.md").read_text()
    missing = [n for n in sorted(names) if f"({n})" not in readme]
    assert not missing, f"examples/README.md does not link {missing}"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_the_example_runs_and_writes_only_into_its_folder(
    script: Path, folders: tuple[Path, Path, dict[str, str]]
) -> None:
    cwd, out, env = folders
    before = _checkout_state()
    r = subprocess.run(
        [sys.executable, str(script), str(out)], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert r.stdout.strip(), "an example shows what it computes"
    assert sorted(out.iterdir()), "the example wrote nothing into its output folder"
    assert list(cwd.iterdir()) == [], "the example wrote into its working folder"
    assert _checkout_state() == before, "the example changed the checkout"


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_notebook_runs_headless(
    notebook: Path, folders: tuple[Path, Path, dict[str, str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    import jupytext
    from nbclient import NotebookClient

    cwd, out, env = folders
    for key, value in env.items():  # the kernel inherits this process's environment
        monkeypatch.setenv(key, value)
    monkeypatch.setenv("GRASPLESS_EXAMPLES_OUT", str(out))
    before = _checkout_state()
    nb = jupytext.read(notebook)
    assert len(nb.cells) >= 4 and any(c.cell_type == "markdown" for c in nb.cells)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert any("application/vnd.plotly.v1+json" in o.get("data", {}) for o in outputs), "the chart is shown"
    assert sorted(p.name for p in out.iterdir()) == ["ex1-pinch-slide.html"]
    assert list(cwd.iterdir()) == [] and _checkout_state() == before


def test_the_examples_follow_the_house_rules() -> None:
    """ruff's full rule set (docstrings included) and its format: the examples are meant to be copied."""
    ruff = str(Path(sys.executable).parent / "ruff")
    for args in (["check", "examples"], ["format", "--check", "examples"]):
        r = subprocess.run([ruff, *args], cwd=ROOT, capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
