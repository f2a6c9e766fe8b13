"""``simulate``: execute a plan in MuJoCo and measure it against z.

    import solver
    scenario = solver.load_scenario("assets/scenarios/ex1-pinch.json")
    sim = solver.simulate(scenario, disturbances=26)
    run = sim.executed
    run.success, run.stability, run.disturbance.minimum, run.measures.rollout

What runs (all through the project's executor, so a study runs on Dask):

1. the combination asked for: the plan's best (planned here when no plan is
   given), a plan file's best (``plan=``, checked against the scenario), or
   ``combination=`` with its commands from problem (5); measured in full,
   with its rollout;
2. with ``compare``, every combination of the scenario (up to
   ``max_compared_fingers`` fingers) with the position fingers' targets
   ``offset`` (1 mm) inside the surface: what problem (8) guards against,
   measured (their internal forces and success beside the best one's);
3. with ``disturbances`` N > 0, the study of the first: N directions spread
   evenly in the norm of eq. (6), each threshold found by bisection
   (``study``), beside the model's own value in that direction, z and the
   certified bracket.  When the undisturbed run does not follow the plan,
   every threshold is 0 (no run is made).

``progress(done, total)`` is called after each job; ``cancel()`` is looked at
between jobs (and, in this process, within runs): when it says stop, the
result so far comes back with status ``cancelled``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.io.plan_file import PlanStatus
from solver.io.scenario import Scenario
from solver.mechanics.model import GraspModel
from solver.modes import Mode, mask_of
from solver.planning import Plan, plan
from solver.sim.controller import Command
from solver.sim.directions import spread_directions, wrenches
from solver.sim.errors import SimulationError
from solver.sim.executed import Executed, comparison_runs, executed_choice
from solver.sim.measures import RunMeasures, rule_text
from solver.sim.mjcf import compile_model, model_xml, physics_of
from solver.sim.motion import screw_of
from solver.sim.result import Disturbances, Engine, SimRun, SimStatus, Simulation
from solver.sim.scene import Scene, scene_of
from solver.sim.settings import DEFAULT_SIM, SimSettings
from solver.sim.study import RunJob, Threshold, ThresholdJob, run_job
from solver.tolerances import DEFAULT, Tolerances

FloatArray = NDArray[np.float64]

#: Most directions of a study, and the longest motion [s] a run may ask for.
MAX_DIRECTIONS = 1000
MAX_SECONDS = 60.0

NOTES = (
    "time step {dt:.3g} s: 0.5 / sqrt(k / m) of a fingertip's stiff PD on its own mass; contacts soft over "
    "{tc:.3g} s (solref[0], {soft:g} time steps, damping ratio {dr:g}) with MuJoCo's default solimp and "
    "impratio {ir:g} (keeps static contacts from creeping); pyramidal cones of condim 3: MuJoCo's have 4 edges "
    "along its own contact axes where the scenario's have {s} (results may differ by up to 1 - 1/sqrt(2) in "
    "the diagonal directions of the 4 edges); fingertips: spheres of radius {r:.3g} m and mass {mt:.3g} kg "
    "(weight compensated), PD {kp:.4g} N/m; desired motion: the scenario's twist at {v:.3g} m/s at the "
    "fastest hull vertex after a {load:g} s load phase"
)


def _check_options(disturbances: int, seconds: float, seed: int) -> None:
    if isinstance(disturbances, bool) or not isinstance(disturbances, int) or not 0 <= disturbances <= MAX_DIRECTIONS:
        raise SimulationError(
            "disturbances", f"must be a whole number from 0 to {MAX_DIRECTIONS}, got {disturbances!r}"
        )
    if not isinstance(seconds, (int, float)) or not 0.1 <= float(seconds) <= MAX_SECONDS:
        raise SimulationError("seconds", f"must be from 0.1 to {MAX_SECONDS:g} seconds of motion, got {seconds!r}")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise SimulationError("seed", f"must be a whole number, got {seed!r}")


def _engine(scene: Scene, scenario: Scenario, settings: SimSettings) -> Engine:
    ph = physics_of(scene, settings)
    import mujoco

    notes = NOTES.format(
        dt=ph.timestep,
        tc=ph.timeconst,
        soft=settings.softness,
        dr=settings.damping_ratio,
        ir=settings.impratio,
        s=scenario.model.cone_edges,
        r=ph.tip_radius,
        mt=ph.tip_mass,
        kp=ph.kp,
        v=screw_of(scene, settings).speed,
        load=settings.load_time,
    )
    return Engine(
        version=str(mujoco.__version__),
        timestep=ph.timestep,
        cone=settings.cone,
        integrator="implicitfast",
        solref=(ph.timeconst, settings.damping_ratio),
        solimp=tuple(settings.solimp),
        impratio=settings.impratio,
        geometry=scene.geometry_note,
        notes=notes,
    )


@dataclass
class _Jobs:
    """The jobs of a check, run through the executor in two rounds (the executed run, then the rest)."""

    executor: Any
    progress: Callable[[int, int], None] | None
    cancel: Callable[[], bool] | None
    total: int
    done: int = 0
    cancelled: bool = False

    def run(self, jobs: Sequence[RunJob | ThresholdJob]) -> list[Any]:
        """Run ``jobs``; their outcomes in their order (None for those not done when cancelled)."""
        out: list[Any] = [None] * len(jobs)
        if self.cancelled or not jobs:
            return out
        cancel = self.cancel
        fn: Callable[[Any], Any] = run_job
        if not self.executor.distributed and cancel is not None:

            def fn(job: Any) -> Any:
                return run_job(job, cancel)

        for outcome in self.executor.map(fn, jobs, chunk_size=1):
            if outcome.error is not None:
                if outcome.error.startswith("Cancelled") or (cancel is not None and cancel()):
                    self.cancelled = True
                    break
                raise SimulationError("engine", f"a run failed: {outcome.error}")
            out[outcome.index] = outcome.value
            self.done += 1
            if self.progress is not None:
                self.progress(self.done, self.total)
            if cancel is not None and cancel():
                self.cancelled = True
                break
        return out


def _model_thresholds(model: GraspModel, ex: Executed, E: FloatArray, cap: float, tol: Tolerances) -> FloatArray:
    """Compute the quasi-static model's threshold in each direction of ``E`` (N, 6) at the executed commands.

    It is the radial value of the resisted set towards -e (the held wrench balances the disturbance);
    NaN where unknown.
    """
    from solver.analysis.radial import build_radial_lp
    from solver.backends import highs

    f = np.array([0.0 if v is None else v for v in ex.f_com])
    lp, _ = build_radial_lp(model, mask_of(ex.modes), f, -E, cap)
    res = highs.solve(lp, tol)
    if not res.ok:
        return np.full(len(E), np.nan)
    return np.clip(res.x[: len(E)], 0.0, cap)


def _study_jobs(
    scene: Scene, command: Command, seconds: float, E: FloatArray, guesses: FloatArray, settings: SimSettings
) -> list[ThresholdJob]:
    W = wrenches(E, scene.R_half)
    return [ThresholdJob(scene, command, seconds, W[j], float(guesses[j]), settings) for j in range(len(E))]


def _disturbances(
    thresholds: list[Threshold | None],
    E: FloatArray,
    guesses: FloatArray,
    ex: Executed,
    scene: Scene,
    cap: float,
    seed: int,
    n: int,
) -> Disturbances | None:
    """Study the ``n`` evenly spread directions, and of the plan's limiting one (row ``n``, if any)."""
    if any(t is None for t in thresholds):
        return None
    done = [t for t in thresholds if t is not None]
    limiting = done[n] if len(done) > n else None
    return Disturbances(
        directions=wrenches(E[:n], scene.R_half),
        thresholds=np.array([t.value for t in done[:n]]),
        capped=tuple(t.capped for t in done[:n]),
        model=guesses[:n],
        cap=cap,
        seed=seed,
        trials=sum(len(t.trials) for t in done),
        limiting=ex.limiting_applied(scene.R_half),
        limiting_threshold=None if limiting is None else limiting.value,
        limiting_model=float(guesses[n]) if len(guesses) > n else None,
    )


@dataclass(frozen=True, eq=False)
class Request:
    """Everything a check runs, resolved and checked before any run (``prepare``)."""

    scenario: Scenario
    scene: Scene
    planned: Plan
    executed: Executed
    others: tuple[Executed, ...]
    directions: FloatArray
    guesses: FloatArray
    limiting: FloatArray | None
    limiting_guess: float
    cap: float
    seconds: float
    seed: int
    name: str
    settings: SimSettings

    @property
    def jobs(self) -> int:
        """How many jobs the check runs: the executed run, the others, the directions (and the limiting one)."""
        study = len(self.directions) + (self.limiting is not None and len(self.directions) > 0)
        return 1 + len(self.others) + study


def _sim_run(ex: Executed, measures: RunMeasures, stable: bool, offset: float, study: Disturbances | None) -> SimRun:
    success = measures.followed and stable
    return SimRun(
        ex.modes,
        ex.f_com,
        ex.source,
        ex.stability,
        ex.bracket,
        ex.internal_force,
        offset,
        measures,
        success,
        study,
        ex.limiting,
    )


def _execute(req: Request, jobs: _Jobs) -> list[SimRun]:
    """Make the runs of ``req``.

    The executed one first, then the study and the others (so that a failing first run skips the study).
    """
    sc, st, ex = req.scene, req.settings, req.executed
    stable = req.planned.status is PlanStatus.STABLE
    first = jobs.run([RunJob(sc, ex.command(0.0), req.seconds, st, rollout=True)])[0]
    if first is None:
        return []
    E, guesses, cap = req.directions, req.guesses, req.cap
    if req.limiting is not None:  # the plan's own weakest direction, beside the evenly spread ones
        E, guesses = np.vstack([E, req.limiting]), np.append(guesses, req.limiting_guess)
    study_jobs = _study_jobs(sc, ex.command(0.0), req.seconds, E, guesses, st) if first.followed else []
    other_jobs = [RunJob(sc, o.command(st.offset), req.seconds, st) for o in req.others]
    if not first.followed and len(E):
        jobs.total -= len(E)
    n = len(req.directions)
    outcomes = jobs.run([*study_jobs, *other_jobs])
    study: Disturbances | None = None
    if n:
        found = outcomes[: len(study_jobs)] if first.followed else [Threshold(0.0, False, (), 0.0)] * len(E)
        study = _disturbances(found, E, guesses, ex, sc, cap, req.seed, n)
    runs = [_sim_run(ex, first, stable, 0.0, study)]
    for o, m in zip(req.others, outcomes[len(study_jobs) :], strict=True):
        if m is not None:
            runs.append(_sim_run(o, m, stable, st.offset, None))
    return runs


@dataclass(frozen=True)
class SimOptions:
    """What a check does beyond the one run.

    disturbances : int
        Directions of the disturbance study (0: no study).
    seconds : float
        Seconds of desired motion in each run.
    compare : bool
        Also run every combination with the calibration offset.
    seed : int
        Seed of the study's directions (the same seed, the same result).
    name : str or None
        The result's ``scenario`` (default: the scenario's name).
    """

    disturbances: int = 0
    seconds: float = 1.0
    compare: bool = True
    seed: int = 0
    name: str | None = None


def prepare(
    scenario: Scenario,
    *,
    plan_file: Mapping[str, Any] | None = None,
    combination: Sequence[Mode | str] | str | None = None,
    options: SimOptions = SimOptions(),
    settings: SimSettings = DEFAULT_SIM,
    tol: Tolerances = DEFAULT,
) -> Request:
    """Check and resolve a check before anything runs (the scene, the plan, the combinations, the directions).

    ``ScenarioError`` for a scenario MuJoCo cannot represent, ``SimulationError`` for a bad option or a plan
    of another scenario.
    """
    _check_options(options.disturbances, options.seconds, options.seed)
    if plan_file is not None and combination is not None:
        raise SimulationError("combination", "give a plan or a combination, not both")
    if settings.cone not in ("pyramidal", "elliptic"):
        raise SimulationError("cone", f"must be pyramidal or elliptic, got {settings.cone!r}")
    scene = scene_of(scenario, settings, tol)
    ph = physics_of(scene, settings)
    compile_model(model_xml(scene, (Mode.POSITION,) * scene.n, ph, settings, settings.cone))  # refusals now
    planned = plan(scenario, exhaustive=True, tol=tol)
    ex = executed_choice(scenario, planned, plan_file, combination, tol, settings.bracket_seconds)
    compare = options.compare and scene.n <= settings.max_compared_fingers
    others = comparison_runs(scenario, planned, tol) if compare else []
    N = options.disturbances
    E = spread_directions(N, options.seed) if N else np.zeros((0, 6))
    cap = settings.cap * scene.scales.force
    weakest = ex.limiting_applied(scene.R_half)
    e_lim = scene.R_half @ weakest if N and weakest is not None else None
    both = E if e_lim is None else np.vstack([E, e_lim])
    found = _model_thresholds(planned.model, ex, both, cap, tol) if N else np.zeros(0)
    guesses, lim_guess = found[:N], (float(found[N]) if e_lim is not None else float("nan"))
    label = options.name if options.name is not None else (scenario.name or "scenario")
    return Request(
        scenario,
        scene,
        planned,
        ex,
        tuple(others),
        E,
        guesses,
        e_lim,
        lim_guess,
        cap,
        float(options.seconds),
        options.seed,
        label,
        settings,
    )


def execute(
    req: Request,
    executor: Any = None,
    progress: Callable[[int, int], None] | None = None,
    cancel: Callable[[], bool] | None = None,
) -> Simulation:
    """Run a prepared check (``executor``: an entered ``Executor``, None for this process)."""
    t0 = time.perf_counter()
    total = req.jobs
    if executor is None:
        from solver.studies.executor import Executor

        with Executor(workers=0) as local:
            jobs = _Jobs(local, progress, cancel, total)
            runs = _execute(req, jobs)
    else:
        jobs = _Jobs(executor, progress, cancel, total)
        runs = _execute(req, jobs)
    complete = not jobs.cancelled and len(runs) == 1 + len(req.others)
    settings = req.settings
    return Simulation(
        status=SimStatus.COMPLETE if complete else SimStatus.CANCELLED,
        scenario=req.name,
        scenario_data=req.scenario.to_dict(),
        plan_status=req.planned.status.value,
        engine=_engine(req.scene, req.scenario, settings),
        runs=tuple(runs),
        rule=rule_text(req.scene, settings),
        tolerance=(
            settings.tolerance * req.scene.scales.length,
            settings.gap * req.scene.scales.length,
            settings.lost_time,
        ),
        R_half=req.scene.R_half,
        speed=screw_of(req.scene, settings).speed,
        seconds=req.seconds,
        wall_seconds=time.perf_counter() - t0,
    )


def simulate(
    scenario: Scenario,
    *,
    plan_file: Mapping[str, Any] | None = None,
    combination: Sequence[Mode | str] | str | None = None,
    options: SimOptions = SimOptions(),
    settings: SimSettings = DEFAULT_SIM,
    executor: Any = None,
    progress: Callable[[int, int], None] | None = None,
    cancel: Callable[[], bool] | None = None,
) -> Simulation:
    """Execute ``scenario``'s plan in MuJoCo (see the module docstring): ``prepare`` then ``execute``.

    ``plan_file``: a ``graspless-plan/1`` dict whose ``best`` is executed; ``combination``: modes to execute
    instead (``["force", "position"]`` or ``"F,P"``); neither: the plan's best.  ``options``: the study,
    the duration, the comparison runs, the seed (``SimOptions``).  ``executor``: a
    ``solver.studies.executor.Executor`` already entered (None: this process).  ``ScenarioError`` for a
    scenario MuJoCo cannot represent, ``SimulationError`` for a bad option or a plan of another scenario;
    nothing runs before every check has passed.
    """
    req = prepare(scenario, plan_file=plan_file, combination=combination, options=options, settings=settings)
    return execute(req, executor, progress, cancel)
