"""Placement search: every placement re-solved exactly, at least as good as random search, a dense map's best."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import solver
from benchmarks.cases import generated
from solver.mechanics.faces import faces_of
from solver.studies.placement import PLACEMENT_FORMAT, Placement, place, random_search
from solver.studies.stability_map import stability_map
from solver.studies.surface_points import StudyError
from tests.helpers import ROOT, SCENARIOS, box_scenario


def _replan(sc: solver.Scenario, result: Placement, k: int) -> solver.Plan:
    p = result.placements[k]
    moved = sc
    for i, point, normal in zip(result.fingers, p.points, p.normals):
        moved = moved.with_finger(i, np.array(point), np.array(normal))
    return solver.plan(moved)


def test_placements_are_re_solved_exactly() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    res = place(sc, budget=120, seed=1)
    assert 0 < len(res.placements) <= 10 and res.solves <= 120
    zs = [p.result.stability for p in res.placements]
    assert all(z is not None for z in zs) and zs == sorted(zs, reverse=True)  # type: ignore[type-var]
    faces = faces_of(sc.body)
    for k, p in enumerate(res.placements):
        ref = _replan(sc, res, k)
        assert ref.stable and ref.best.stability == p.result.stability  # exactly the plan's z
        assert tuple(m.value for m in ref.best.modes) == p.result.modes
        for point, f in zip(p.points, p.faces):  # on a face, the margin from its edges
            assert float(faces[f].edge_distance(np.array([point]))[0]) >= res.margin - 1e-12
        assert np.linalg.norm(np.subtract(p.points[0], p.points[1])) >= 2 * res.margin
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["format"] == PLACEMENT_FORMAT and d["fingers"] == [0, 1] and d["budget"] == 120
    assert set(d["placements"][0]) >= {"points", "stability", "modes", "f_com"}


def test_one_finger_reaches_the_best_of_a_dense_map() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    dense = stability_map(sc, 0, samples=600, seed=2)
    best = float(np.nanmax(dense.stability))
    res = place(sc, fingers=[0], budget=150, seed=0)
    assert res.solves <= 150
    assert res.placements[0].z >= best * (1 - 1e-6), (res.placements[0].z, best)


@pytest.mark.parametrize(
    "case",
    [
        generated(3),
        box_scenario([1.5, 1.0, 0.8], [[0.75, 0.0, 0.1], [-0.75, 0.2, 0.0]], linear=[0, 1, 0], mu=0.3),
        box_scenario([1.0, 2.0, 1.0], [[0.2, 1.0, 0.0], [0.0, -1.0, 0.2]], linear=[1, 1, 0], mu_env=0.4),
    ],
    ids=["generated-3", "box-y", "box-xy"],
)
def test_placement_beats_random_search_of_the_same_budget(case: dict[str, object]) -> None:
    # below ~200 solves the search is about as good as random sampling (benchmarks/bench_map.py)
    sc = solver.load_scenario(case)
    ours = place(sc, budget=250, seed=3)
    rand = random_search(sc, budget=250, seed=3)
    assert ours.solves <= 250 and rand.solves <= 250
    assert ours.best is not None
    assert rand.best is None or ours.best.z >= rand.best.z


def test_allowed_faces_and_fixed_fingers() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    res = place(sc, fingers=[1], budget=40, allow_faces=[0, 1])
    assert {f for p in res.placements for f in p.faces} <= {0, 1}
    for k in range(len(res.placements)):  # finger 0 stays where it is
        assert _replan(sc, res, k).best.stability == res.placements[k].result.stability


@pytest.mark.parametrize(
    ("kw", "key"),
    [
        ({"budget": 0}, "budget"),
        ({"budget": -3}, "budget"),
        ({"fingers": [2]}, "fingers"),
        ({"fingers": [0, 0]}, "fingers"),
        ({"fingers": []}, "fingers"),
        ({"allow_faces": [9]}, "allow_faces"),
        ({"margin": 1.5}, "margin"),
    ],
)
def test_bad_options_name_the_key(kw: dict[str, object], key: str) -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    with pytest.raises(StudyError) as e:
        place(sc, **kw)  # type: ignore[arg-type]
    assert e.value.key == key


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_cli_place(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    r = run(
        "place",
        str(SCENARIOS / "ex1-pinch.json"),
        "--fingers",
        "0",
        "--budget",
        "30",
        "--workers",
        "0",
        "--allow-faces",
        "2,3,4,5",
        "-o",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["format"] == PLACEMENT_FORMAT and data["fingers"] == [0] and data["solves"] <= 30
    assert "wrote" in r.stdout


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--budget", "0"], "--budget"),
        (["--fingers", "0,7"], "--fingers"),
        (["--fingers", "a"], "--fingers"),
        (["--allow-faces", "6"], "--allow-faces"),
        (["--margin", "3"], "--margin"),
    ],
)
def test_cli_place_errors_exit_2_and_write_nothing(tmp_path: Path, args: list[str], option: str) -> None:
    r = run("place", str(SCENARIOS / "ex1-pinch.json"), *args, "-o", str(tmp_path / "p.json"))
    assert r.returncode == 2 and option in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_global_stage_covers_every_combination_of_faces_alike() -> None:
    """Two fingers on a box: five faces off the floor, 25 combinations; 50 draws put two on each (the valid ones)."""
    from solver.studies.placement import _Search

    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    s = _Search(sc, (0, 1), 100, 0.04, None, 0, None, None)
    configs = s.stratified_configs(50)
    counts: dict[tuple[int, int], int] = {}
    for P, F in configs:
        assert s.valid(P)
        counts[(int(F[0]), int(F[1]))] = counts.get((int(F[0]), int(F[1])), 0) + 1
    assert len(counts) == 25 and set(counts.values()) == {2}
    assert all(2 not in combo for combo in counts)  # the face on the floor is never offered
    assert len(s.stratified_configs(20)) == 20  # fewer draws than combinations: uniform random


def test_a_run_that_solves_nothing_new_ends(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fingers that can never be far enough apart: every candidate is invalid and no solve is spent; each
    run ends after ``IDLE`` such generations (without the rule: 89 here, until CMA-ES's spread collapses)."""
    from solver.studies import placement as pl
    from solver.studies.cma_es import _cma

    es_class = _cma().CMAEvolutionStrategy
    asks = [0]
    ask = es_class.ask

    def counted(self: object, *args: object, **kwargs: object) -> object:
        asks[0] += 1
        return ask(self, *args, **kwargs)

    monkeypatch.setattr(es_class, "ask", counted)
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    s = pl._Search(sc, (0,), 50, 0.04, None, 0, None, None)
    pl._global(s, 10)
    runs = len({p.faces for p in s.seen.values() if p.result.stability is not None})
    assert runs >= 1
    s.sep = 1e9  # no placement is valid any more
    before = s.solves
    pl._local(s)
    assert s.solves == before
    assert 1 <= asks[0] <= runs * pl.IDLE


def test_a_seed_gives_one_placement_whatever_numpys_global_state() -> None:
    """The same seed, the same file (CMA-ES draws from the search's own generator, never numpy's global one);
    another seed, another search."""
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    np.random.seed(1)  # noqa: NPY002 (the legacy global state, on purpose)
    a = place(sc, budget=90, seed=4).to_dict()
    np.random.seed(2)  # noqa: NPY002 (the legacy global state, on purpose)
    b = place(sc, budget=90, seed=4).to_dict()
    c = place(sc, budget=90, seed=5).to_dict()
    assert json.dumps(a) == json.dumps(b)
    assert json.dumps(a) != json.dumps(c)
