"""Stability maps: points on the faces and off their edges, spread by area, each the plan of the moved scenario."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import solver
from solver.mechanics.faces import faces_of
from solver.mechanics.geometry import closest_faces
from solver.studies.executor import Executor
from solver.studies.stability_map import MAP_FORMAT, moved, stability_map
from solver.studies.surface_points import StudyError, candidates, surface_points
from tests.helpers import ROOT, SCENARIOS, asset, box_scenario


def _check_on_faces(scenario: solver.Scenario, sp: object) -> None:
    body = scenario.body
    faces = faces_of(body)
    for p, f, n in zip(sp.points, sp.face, sp.normal):  # type: ignore[attr-defined]
        d_min, _ = closest_faces(body, p)
        assert d_min <= 1e-9 * body.extent  # on the surface (spec: within 1e-3 of the extent)
        assert float(faces[f].edge_distance(p[None, :])[0]) >= sp.margin - 1e-12  # type: ignore[attr-defined]
        assert abs(float((p - faces[f].triangles[0, 0]) @ faces[f].normal)) <= 1e-9 * body.extent  # in its plane
        assert np.allclose(n, faces[f].normal)


@pytest.mark.parametrize("name", ["ex1-pinch", "ex3-pinch-x", "mesh-wedge"])
def test_points_on_the_faces_and_off_the_edges(name: str) -> None:
    sc = solver.load_scenario(SCENARIOS / f"{name}.json")
    sp = surface_points(sc.body, 300, seed=3)
    assert len(sp) == 300 and sp.margin == pytest.approx(0.02 * sc.body.extent)
    _check_on_faces(sc, sp)


def test_box_faces_are_six_rectangles() -> None:
    faces = faces_of(solver.load_scenario(SCENARIOS / "ex1-pinch.json").body)
    assert sorted(round(f.area, 9) for f in faces) == [2, 2, 2, 2, 4, 4]
    assert all(len(f.edges) == 4 for f in faces)


@settings(max_examples=15, deadline=None)
@given(
    size=st.lists(st.floats(0.2, 3.0), min_size=3, max_size=3),
    rel=st.floats(0.0, 0.08),
    n=st.integers(1, 60),
    seed=st.integers(0, 2**31),
)
def test_points_property(size: list[float], rel: float, n: int, seed: int) -> None:
    sc = solver.load_scenario(box_scenario(size, [[size[0] / 2, 0, 0]]))
    margin = rel * min(size)
    a = surface_points(sc.body, n, margin, seed)
    _check_on_faces(sc, a)
    assert len(a) == n
    b = surface_points(sc.body, n, margin, seed)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.face, b.face)  # deterministic for a seed


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_counts_per_face_proportional_to_usable_area(seed: int) -> None:
    sc = solver.load_scenario(box_scenario([3.0, 2.0, 1.0], [[1.5, 0, 0]]))
    n, m = 600, 0.06
    sp = surface_points(sc.body, n, m, seed)
    dims = {0: (2.0, 1.0), 1: (3.0, 1.0), 2: (3.0, 2.0)}  # the sides of the faces normal to x, y, z
    usable = []
    for f in faces_of(sc.body):
        a, b = dims[int(np.argmax(np.abs(f.normal)))]
        usable.append((a - 2 * m) * (b - 2 * m))
    expected = n * np.array(usable) / sum(usable)
    counts = np.bincount(sp.face, minlength=len(usable))
    # a binomial count lies within 3.5 standard deviations; farthest-point picking is more even still
    assert np.all(np.abs(counts - expected) <= 3.5 * np.sqrt(expected) + 1), (counts, expected)


@pytest.mark.parametrize("warm", [False, True])
def test_every_map_point_is_the_plan_of_the_moved_scenario(warm: bool) -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    m = stability_map(sc, 0, samples=30, seed=5, warm=warm)
    assert len(m.results) == 30
    statuses = set()
    for p, n, r in zip(m.surface.points, m.surface.normal, m.results):
        ref = solver.plan(sc.with_finger(0, p))  # normal from the face, read from scratch, cold
        statuses.add(ref.status)
        assert r.status is ref.status
        if not warm or r.stability is None:  # cold: exactly; warm-started: the same LP optima, to rounding
            assert r.stability == (ref.best.stability if ref.stable else None)
        else:
            assert r.stability == pytest.approx(ref.best.stability, rel=1e-12)
        assert r.modes == (tuple(x.value for x in ref.best.modes) if ref.stable else None)
        assert moved(sc, [(0, p, -n)]).to_dict() == sc.with_finger(0, p, -n).to_dict()
    assert statuses == {solver.PlanStatus.STABLE, solver.PlanStatus.NO_STABLE_MODE}  # both kinds seen


def test_map_file_and_determinism() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex2-pinch.json")
    a = stability_map(sc, 1, samples=12, seed=7).to_dict()
    b = stability_map(sc, 1, samples=12, seed=7, warm=False).to_dict()
    text = json.dumps(a, allow_nan=False)
    assert a["format"] == MAP_FORMAT and a["finger"] == 1 and len(a["points"]) == 12
    assert [p["point"] for p in a["points"]] == [p["point"] for p in b["points"]]
    za = [p["stability"] or 0.0 for p in a["points"]]
    assert za == pytest.approx([p["stability"] or 0.0 for p in b["points"]], rel=1e-12)  # warm = cold
    first = json.loads(text)["points"][0]
    assert set(first) >= {"point", "face", "normal", "status", "stability", "modes"}
    c = stability_map(sc, 1, samples=12, seed=8).to_dict()
    assert [p["point"] for p in a["points"]] != [p["point"] for p in c["points"]]


def test_map_on_dask_equals_in_process(monkeypatch: pytest.MonkeyPatch) -> None:
    from solver.studies import stability_map as sm

    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    here = stability_map(sc, 1, samples=20, chunk=7)
    monkeypatch.setattr(sm, "TASK_MOST", 6)  # 20 points: four tasks, the points dealt to them in turn
    monkeypatch.setattr(sm, "WARM_RUN", 3)
    with Executor(workers=1) as ex:
        there = stability_map(sc, 1, samples=20, chunk=7, executor=ex)
        dealt = stability_map(sc, 1, samples=20, executor=ex)
        warm = stability_map(sc, 1, samples=20, executor=ex, warm=True)
        assert len(sm.task_points(20, ex.threads, False)) == 4
        assert ex.distributed and not Executor(workers=0).distributed
        profiling = ex._client.run(lambda: __import__("dask").config.get("distributed.worker.profile.enabled"))
        assert list(profiling.values()) == [False]  # the local workers' profiler is off (LOCAL_WORKER_CONFIG)
    assert here.results == there.results == dealt.results  # every point back in its place, exactly
    assert any(r.stability is not None for r in here.results) and any(r.stability is None for r in here.results)
    assert [r.status for r in warm.results] == [r.status for r in here.results]
    assert [r.stability or 0.0 for r in warm.results] == pytest.approx(
        [r.stability or 0.0 for r in here.results], rel=1e-12
    )


def test_bad_options_name_the_key() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    with pytest.raises(StudyError) as e:
        stability_map(sc, 2)
    assert e.value.key == "finger" and "0 .. 1" in e.value.reason
    with pytest.raises(StudyError) as e:
        stability_map(sc, 0, margin=1.2)  # the widest faces are 2 m x 2 m: no room 1.2 m from the edges
    assert e.value.key == "margin"
    with pytest.raises(StudyError) as e:
        stability_map(sc, 0, samples=0)
    assert e.value.key == "samples"
    with pytest.raises(StudyError) as e:
        candidates(sc.body, 10, 0.01, np.random.default_rng(0), [6])
    assert e.value.key == "allow_faces"


def test_a_margin_too_large_for_some_faces_keeps_the_others() -> None:
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    sp = surface_points(sc.body, 50, margin=0.6)
    assert {abs(round(float(n[2]))) for n in sp.normal} == {1}  # only the 2 x 2 top and bottom have room


# ------------------------------------------------------------------------------------------------- CLI


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app", *args], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_cli_map_writes_the_file_and_a_plot(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    r = run(
        "map",
        str(SCENARIOS / "ex1-pinch.json"),
        "--finger",
        "1",
        "--samples",
        "16",
        "--workers",
        "0",
        "-q",
        "--plot",
        str(tmp_path / "m.html"),
        "-o",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["format"] == MAP_FORMAT and len(data["points"]) == 16 and data["finger"] == 1
    assert "plotly" in (tmp_path / "m.html").read_text()[:200000].lower()
    assert r.stderr == ""  # -q: no progress bar


def test_cli_map_draws_its_points_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The command draws the points to check its options, and the map is made of those (not drawn again)."""
    from app.cli.main import main
    from solver.studies import stability_map as sm
    from solver.studies import surface_points as points

    drawn = []

    def counted(*args: object, **kwargs: object) -> object:
        drawn.append(args)
        return surface_points(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(points, "surface_points", counted)
    monkeypatch.setattr(sm, "surface_points", counted)
    out = tmp_path / "m.json"
    args = ["map", str(SCENARIOS / "ex1-pinch.json"), "--finger", "0", "--samples", "30", "-q", "--workers", "0"]
    assert main([*args, "-o", str(out)]) == 0
    assert len(drawn) == 1
    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    again = stability_map(sc, 0, samples=30).to_dict()
    data = json.loads(out.read_text())
    assert [p["point"] for p in data["points"]] == [p["point"] for p in again["points"]]
    assert [p["stability"] for p in data["points"]] == [p["stability"] for p in again["points"]]


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--finger", "2"], "--finger"),
        (["--finger", "-1"], "--finger"),
        (["--finger", "0", "--margin", "5"], "--margin"),
        (["--finger", "0", "--samples", "0"], "--samples"),
        (["--finger", "0", "--plot", "x.svg"], "--plot"),
        (["--finger", "0", "--workers", "-2"], "--workers"),
    ],
)
def test_cli_map_errors_exit_2_and_write_nothing(tmp_path: Path, args: list[str], option: str) -> None:
    out = tmp_path / "m.json"
    r = run("map", str(SCENARIOS / "ex1-pinch.json"), *args, "-o", str(out))
    assert r.returncode == 2 and option in r.stderr, r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_cli_map_bad_scenario_exit_2(tmp_path: Path) -> None:
    bad = asset("ex1-pinch")
    bad["fingers"][0]["point"] = [0, 3, 0]
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    r = run("map", str(tmp_path / "bad.json"), "--finger", "0", "-o", str(tmp_path / "m.json"))
    assert r.returncode == 2 and "fingers[0].point" in r.stderr
    assert not (tmp_path / "m.json").exists()
    assert math.isfinite(0.0)


@given(st.integers(0, 10_000), st.integers(1, 40))
@settings(max_examples=25, deadline=None)
def test_farthest_points_is_greedy_farthest_point_sampling(seed: int, n: int) -> None:
    """Each pick is the point farthest from the picks before it (the definition, with norms)."""
    from solver.studies.surface_points import farthest_points

    pts = np.random.default_rng(seed).normal(size=(60, 3))
    pick = farthest_points(pts, n)
    assert len(pick) == min(n, 60) and len(set(pick.tolist())) == len(pick)
    centre = pts.mean(axis=0)
    assert pick[0] == int(np.argmax(np.linalg.norm(pts - centre, axis=1)))
    for k in range(1, len(pick)):
        d = np.min(np.linalg.norm(pts[:, None, :] - pts[pick[:k]][None, :, :], axis=2), axis=1)
        assert d[pick[k]] == pytest.approx(d.max(), rel=1e-12)


@pytest.mark.parametrize("name", ["ex1-pinch", "ex2-pinch", "mesh-wedge"])
def test_a_model_from_a_base_equals_the_model_from_scratch(name: str) -> None:
    """``build_model(..., base=)`` (a map's points) gives every array of the model built from scratch."""
    from solver.mechanics.model import build_model

    sc = solver.load_scenario(SCENARIOS / f"{name}.json")
    base = build_model(sc)
    sp = surface_points(sc.body, 6, seed=1)
    for p, n in zip(sp.points, sp.normal):
        s = moved(sc, [(0, p, -n)])
        fresh, quick = build_model(s), build_model(s, base=base)
        for field in (
            "W_env",
            "C_env",
            "G_env",
            "W_rob",
            "C_rob",
            "N_rob",
            "G_rob",
            "rob_edges_normal",
            "Q_known",
            "R_half",
            "f_max",
            "l",
        ):
            assert np.array_equal(getattr(fresh, field), getattr(quick, field)), field
        assert quick.fingers[1] is base.fingers[1]  # the finger that stayed: its contact reused
        assert np.array_equal(quick.fingers[0].edges, fresh.fingers[0].edges)
    with pytest.raises(solver.ScenarioError, match="fingers"):
        build_model(sc, base=build_model(solver.load_scenario(box_scenario([1, 1, 1], [[0.5, 0, 0]]))))


def test_points_without_equilibrium_skip_the_search_with_the_plans_answer() -> None:
    """A map point the all-position block refutes at z = 0 is the plan's NO_STABLE_MODE, every
    combination of its plan infeasible; the check never fires where the plan is stable."""
    from solver.exact.shared_block import model_without_equilibrium
    from solver.mechanics.model import build_model

    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    sp = surface_points(sc.body, 40, seed=3)
    fired = 0
    for p, n in zip(sp.points, sp.normal):
        s = moved(sc, [(0, p, -n)])
        model = build_model(s)
        ref = solver.plan(s)
        if model_without_equilibrium(model):
            fired += 1
            assert ref.status is solver.PlanStatus.NO_STABLE_MODE
            assert all(c.stability is None or c.stability <= ref.tol.stable_z for c in ref.combinations)
        assert model_without_equilibrium(model) is model_without_equilibrium(model)  # remembered per model
    assert 0 < fired < len(sp.points)


def test_the_workers_scenario_cache() -> None:
    from solver.studies import stability_map as sm

    sc = solver.load_scenario(SCENARIOS / "ex1-pinch.json")
    data = sc.to_dict()
    key = sm._digest(data, None)
    pts = np.zeros((0, 1, 3))
    a = sm._read(sm._Chunk(data, None, (0,), pts, pts, False, key))
    b = sm._read(sm._Chunk(data, None, (0,), pts, pts, False, key))
    assert a is b  # read and built once
    other = sc.with_finger(1, np.array(sc.fingers[0].point)).to_dict()
    assert sm._digest(other, None) != key  # another finger placement: another scenario
    assert len(sm._READ) <= sm._READ_KEEP


@pytest.mark.parametrize(
    "points, threads, warm, chunk",
    [
        (500, None, False, None),
        (500, None, True, 16),
        (500, 2, False, None),
        (500, 2, True, None),
        (2000, 2, False, None),
        (2000, 2, True, None),
        (3, 4, False, None),
        (0, 2, False, None),
        (500, 2, False, 7),
        (37, 1, True, None),
    ],
)
def test_task_points_cover_every_point_once(points: int, threads: int | None, warm: bool, chunk: int | None) -> None:
    from solver.studies import stability_map as sm

    tasks = sm.task_points(points, threads, warm, chunk)
    if not points:
        assert tasks == []
        return
    assert sorted(np.concatenate([np.zeros(0, dtype=np.int64), *tasks]).tolist()) == list(range(points))
    assert all(len(t) for t in tasks)
    if threads is None or chunk is not None:  # consecutive chunks, in order
        size = chunk or sm.CHUNK
        assert [t.tolist() for t in tasks] == [list(range(a, min(a + size, points))) for a in range(0, points, size)]
        return
    want = threads * -(-points // (threads * sm.TASK_MOST))
    assert len(tasks) == min(want, points)  # one per thread up to TASK_MOST points each
    assert max(map(len, tasks)) - min(map(len, tasks)) <= (sm.WARM_RUN if warm else 1)  # dealt evenly
    run = sm.WARM_RUN if warm else 1
    for t in tasks:  # whole runs of consecutive points (a warm start follows a path), in order
        assert np.all(np.diff(t) > 0)
        for r in np.unique(t // run):
            assert t[t // run == r].tolist() == list(range(r * run, min((r + 1) * run, points)))
    if points >= 4 * threads:  # every task spans the surface, not one face of it
        assert all(t.min() < points // 4 and t.max() >= 3 * points // 4 for t in tasks)


def test_task_points_reject_a_chunk_of_no_points() -> None:
    from solver.studies import stability_map as sm

    with pytest.raises(StudyError, match="chunk"):
        sm.task_points(10, None, False, 0)
