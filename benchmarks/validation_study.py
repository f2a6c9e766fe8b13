"""The validation study of docs/guide/validation.md: z and its bracket against MuJoCo's simulated thresholds.

    .venv/bin/python benchmarks/validation_study.py run --workers 2            # the study (pyramidal cones)
    .venv/bin/python benchmarks/validation_study.py run --variant elliptic     # the same with elliptic cones
    .venv/bin/python benchmarks/validation_study.py run --variant dt2 --paper  # sensitivity: half the time step
    .venv/bin/python benchmarks/validation_study.py run --variant stiff --paper  # sensitivity: stiffer contacts
    .venv/bin/python benchmarks/validation_study.py report                     # tables, correlations, the plot

Scenarios: the paper's seven (assets/scenarios/ex*.json) and generated ones (``generated``: boxes, pyramids
and meshes, slides, tumbles and holds, 2 to 6 fingers on random points of the faces, random masses, friction
and force limits, seeded), of which those with a stable plan are kept, up to ``--count``.  Each is
simulated with a 26-direction study and the other combinations (``graspless simulate --disturbances 26``;
the other combinations of scenarios up to ``--max-compared`` fingers, 4 by default: 16 runs, not 64);
one line per scenario and variant goes to ``benchmarks/results/validation-VARIANT.jsonl`` as soon as it is
done (a rerun skips what is there).  Nothing is tuned towards z: the simulation's settings are the
defaults, the variants change one setting each.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "benchmarks" / "results"
PAPER = sorted((ROOT / "assets" / "scenarios").glob("ex*.json"))
VARIANTS: dict[str, dict[str, Any]] = {
    "base": {},
    "elliptic": {"cone": "elliptic"},
    "dt2": {"step_factor": 0.5},
    "stiff": {"stiffness_factor": 2.0},
}
KINDS = [
    ("box", "slide"),
    ("box", "tumble"),
    ("pyramid", "slide"),
    ("pyramid", "tumble"),
    ("mesh", "slide"),
    ("box", "hold"),
]


def _prism(sides: int, radius: float, height: float) -> dict[str, Any]:
    """Build a right prism over a regular polygon, centred on the origin, as vertices and faces."""
    angles = 2 * math.pi * np.arange(sides) / sides
    ring = [[radius * math.cos(a), radius * math.sin(a)] for a in angles]
    vertices = [[x, y, z] for z in (-height / 2, height / 2) for x, y in ring]
    faces = []
    for i in range(sides):
        j = (i + 1) % sides
        faces += [[i, j, sides + j], [i, sides + j, sides + i]]
    faces += [[0, i + 1, i] for i in range(1, sides - 1)]
    faces += [[sides, sides + i, sides + i + 1] for i in range(1, sides - 1)]
    return {"vertices": vertices, "faces": faces}


def _shape(kind: str, rng: np.random.Generator) -> tuple[dict[str, Any], list[float]]:
    """(object.shape, [a, b, c] half-sizes used for the tumble's edge)."""
    if kind == "box":
        size = [float(x) for x in rng.uniform(0.6, 2.5, 3)]
        return {"box": size}, [s / 2 for s in size]
    if kind == "pyramid":
        base, h = [float(x) for x in rng.uniform(1.0, 2.5, 2)], float(rng.uniform(1.0, 2.5))
        return {"pyramid": {"base": base, "height": h}}, [base[0] / 2, base[1] / 2, h / 4]
    sides = int(rng.integers(5, 9))
    return _prism(sides, float(rng.uniform(0.6, 1.2)), float(rng.uniform(0.5, 1.5))), [0, 0, 0]


def _motion(kind: str, motion: str, half: list[float], rng: np.random.Generator) -> tuple[dict, dict]:
    """(pose, motion) of a slide (a random horizontal direction), a tumble about a bottom edge, or a hold."""
    if motion == "slide":
        t = float(rng.uniform(0, 2 * math.pi))
        return {}, {"linear": [math.cos(t), math.sin(t), 0.0]}
    if motion == "hold":
        return {}, {}
    tilt = float(rng.uniform(5.0, 30.0))
    about = [half[0], 0.0, -half[2]]
    return {"rotation": {"axis": [0, 1, 0], "angle_deg": tilt}}, {"angular": [0, 1, 0], "about": about}


def _fingers(data: dict[str, Any], n: int, rng: np.random.Generator) -> list[dict[str, Any]] | None:
    """``n`` fingertips on faces that do not face the floor, clear of it and of the faces' edges."""
    import solver
    from solver.studies.surface_points import surface_points

    probe: dict[str, Any] = {**data, "fingers": []}
    scenario = solver.load_scenario(probe)
    body, R, L = scenario.body, scenario.rotation, scenario.body.extent
    points = surface_points(body, 400, 0.08 * L, int(rng.integers(1 << 30)))
    low = float((body.hull_vertices @ R.T)[:, 2].min())
    keep = [
        (p, nrm)
        for p, nrm in zip(points.points, points.normal, strict=True)
        if (R @ nrm)[2] > -0.5 and (R @ p)[2] - low > 0.08 * L
    ]
    if len(keep) < n:
        return None
    chosen = rng.choice(len(keep), size=n, replace=False)
    return [
        {
            "point": [round(float(x), 6) for x in keep[k][0]],
            "normal": [round(float(x), 9) for x in -keep[k][1]],
            "mu": round(float(rng.uniform(0.3, 0.8)), 3),
            "f_max": round(float(rng.uniform(5.0, 20.0)), 2),
        }
        for k in chosen
    ]


def generated(count: int, seed: int = 0, attempts: int = 2000) -> list[tuple[str, str, dict[str, Any]]]:
    """(name, kind, scenario) of ``count`` generated scenarios with a stable plan (the others are skipped)."""
    import solver

    out: list[tuple[str, str, dict[str, Any]]] = []
    rng = np.random.default_rng(seed)
    for attempt in range(attempts):
        if len(out) >= count:
            break
        shape_kind, motion = KINDS[len(out) % len(KINDS)]
        n = 2 + len(out) % 5
        shape, half = _shape(shape_kind, rng)
        pose, twist = _motion(shape_kind, motion, half, rng)
        data: dict[str, Any] = {
            "format": "graspless-scenario/1",
            "name": f"generated {shape_kind} {motion}, {n} fingers",
            "object": {"shape": shape, "mass": round(float(rng.uniform(0.5, 3.0)), 3)},
            "pose": pose,
            "environment": {"floor": {"mu": round(float(rng.uniform(0.1, 0.5)), 3)}},
            "motion": twist,
        }
        fingers = _fingers(data, n, rng)
        if fingers is None:
            continue
        data["fingers"] = fingers
        try:
            plan = solver.plan(solver.load_scenario(data))
        except solver.GrasplessError:
            continue
        if plan.stable and plan.best.stability is not None and math.isfinite(plan.best.stability):
            out.append((f"gen-{len(out):02d}-a{attempt}", f"{shape_kind} {motion}", data))
    return out


def cases(count: int, paper_only: bool) -> list[tuple[str, str, dict[str, Any]]]:
    """List the paper's seven scenarios, then the generated ones."""
    paper = [(p.stem, "paper", json.loads(p.read_text())) for p in PAPER]
    return paper if paper_only else paper + generated(count)


def _row(name: str, kind: str, sim: Any, seconds: float) -> dict[str, Any]:
    d = sim.to_dict()
    run = d["runs"][0]
    study = run["disturbance"] or {}
    others = d["runs"][1:]
    return {
        "name": name,
        "kind": kind,
        "fingers": len(run["modes"]),
        "modes": run["modes"],
        "z": run["stability"],
        "bracket": run["stability_bracket"],
        "success": run["success"],
        "followed": run["followed"],
        "sim_min": study.get("min"),
        "sim_median": study.get("median"),
        "model_min": min((m for m in study.get("model_thresholds", []) if m is not None), default=None),
        "thresholds": study.get("thresholds"),
        "model_thresholds": study.get("model_thresholds"),
        "capped": study.get("capped"),
        "angle_to_limiting_deg": study.get("angle_to_limiting_deg"),
        "limiting_threshold": study.get("limiting_threshold"),
        "limiting_model": study.get("limiting_model_threshold"),
        "trials": study.get("runs"),
        "best_internal": run["peak_internal_force"],
        "others": [
            {
                "modes": r["modes"],
                "internal_force": r["internal_force"],
                "stability": r["stability"],
                "success": r["success"],
                "followed": r["followed"],
                "peak_internal_force": r["peak_internal_force"],
                "peak_finger_force": r["peak_finger_force"],
                "failure": r["failure"],
            }
            for r in others
        ],
        "seconds": seconds,
    }


def run_study(args: argparse.Namespace) -> int:
    import solver
    from solver.sim.simulate import SimOptions
    from solver.studies.executor import Executor

    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"validation-{args.variant}.jsonl"
    done = {json.loads(line)["name"] for line in path.read_text().splitlines()} if path.exists() else set()
    settings = solver.SimSettings().with_(**VARIANTS[args.variant], max_compared_fingers=args.max_compared)
    todo = [c for c in cases(args.count, args.paper) if c[0] not in done]
    print(f"{len(done)} done, {len(todo)} to go ({args.variant})", flush=True)
    with Executor(workers=args.workers) as ex:
        if ex.distributed:
            ex.preload("solver.sim.study")
        for name, kind, data in todo:
            t0 = time.perf_counter()
            options = SimOptions(disturbances=args.directions, seconds=args.seconds, name=name)
            sim = solver.simulate(solver.load_scenario(data), options=options, settings=settings, executor=ex)
            row = _row(name, kind, sim, time.perf_counter() - t0)
            row["scenario"] = data
            with path.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(
                f"{name:24s} {kind:16s} z={row['z']:.3f} sim min={row['sim_min']} ({row['seconds']:.0f} s)", flush=True
            )
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="simulate the scenarios (appends to benchmarks/results/validation-VARIANT.jsonl)")
    r.add_argument("--variant", choices=sorted(VARIANTS), default="base")
    r.add_argument("--paper", action="store_true", help="the paper's seven scenarios only")
    r.add_argument("--count", type=int, default=30, help="generated scenarios (default 30)")
    r.add_argument("--directions", type=int, default=26)
    r.add_argument("--seconds", type=float, default=1.0)
    r.add_argument("--workers", type=int, default=None)
    r.add_argument(
        "--max-compared",
        type=int,
        default=4,
        help="run the other combinations of scenarios up to this many fingers (default 4: 16 runs)",
    )
    r.set_defaults(func=run_study)
    p = sub.add_parser("report", help="tables, rank correlations and the plot of the results")
    p.add_argument("--plot", default=str(ROOT / "docs" / "validation.png"))
    p.set_defaults(func=lambda a: __import__("benchmarks.validation_report", fromlist=["report"]).report(a))
    args = ap.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
