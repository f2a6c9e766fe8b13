"""Share the suite's fixtures, and mark every test with the group its folder stands for.

Every test is marked with its folder's group (``unit``, ``property``, ``golden``, ``app``, ``browser``,
``quality``), so ``pytest -m "unit or golden"`` picks groups across folders.  Long hunts run only with
``GRASPLESS_LONG_TESTS=1`` (``tests.helpers.LONG_TESTS``): tests marked ``long`` are skipped without it,
and the tests that shrink by default (the fuzzing, the many-browsers test) grow to their full size.
"""

from __future__ import annotations

import json
import logging
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

import solver
from tests.helpers import LONG_TESTS, STRICT

GROUPS = ("unit", "property", "golden", "app", "browser", "quality")
HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark every test with its folder's group; skip the ``long`` ones unless GRASPLESS_LONG_TESTS is set."""
    skip_long = pytest.mark.skip(reason="a long hunt: set GRASPLESS_LONG_TESTS=1 to run it")
    for item in items:
        try:
            group = item.path.resolve().relative_to(HERE).parts[0]
        except ValueError:
            continue
        if group in GROUPS:
            item.add_marker(group)
        if not LONG_TESTS and item.get_closest_marker("long") is not None:
            item.add_marker(skip_long)


@pytest.fixture
def strict() -> solver.Tolerances:
    """Return the tolerances with every post-condition check on (wrench balance, cone membership)."""
    return STRICT


@pytest.fixture
def scenario_file(tmp_path: Path) -> Callable[..., Path]:
    """Make ``scenario_file(data, name="scenario.json")``: ``data`` written as JSON into the test's folder."""

    def write(data: dict[str, Any], name: str = "scenario.json") -> Path:
        path = tmp_path / name
        path.write_text(json.dumps(data))
        return path

    return write


@pytest.fixture(scope="session")
def dask_scheduler() -> Iterator[str]:
    """Start the run's one local Dask cluster for the first test that asks; yield its address.

    Two worker processes of one thread each, with the project's local worker settings (no profiler).
    """
    import dask.config
    from distributed import LocalCluster

    from solver.studies.executor import LOCAL_WORKER_CONFIG

    with warnings.catch_warnings(), dask.config.set(LOCAL_WORKER_CONFIG):
        warnings.filterwarnings("ignore", message="Port .* is already in use")  # another cluster's, not ours
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
        )
    with cluster:
        yield str(cluster.scheduler_address)
