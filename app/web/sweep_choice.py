"""What the Sweep tab sweeps: the kinds, their ranges in the user's frame, the ``graspless-sweep/1`` dict, words.

``SweepChoice`` is what the tab's inputs ask for; ``sweep_file`` turns it into
the sweep file the solver reads.  A tilt is typed (and plotted) in degrees
*relative to the current pose*: the sweep file itself carries the absolute
pose angles.  ``x_values`` / ``sample_words`` give the plot's axis and a
sample's one-line description in those same words; ``default_kind`` is the
kind that fits a scenario's motion (a tumble: the tilt; otherwise finger μ).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.state.rotations import turned_about
from app.state.solving import Solved
from app.web.fields import Field
from solver import Choice, PlanStatus, SweepResult
from solver.io.scenario import rotation_matrix

MU = "\N{GREEK SMALL LETTER MU}"
KINDS = {
    "tilt": "tilt [deg] relative to the current pose (tumble about the floor edge)",
    "path": "finger path (marked start → end)",
    "mu": f"finger {MU} (every finger)",
    "f_max": "finger f_max [N] (every finger)",
    "gravity": "gravity g [m/s²]",
}
LABEL_TO_KIND = {v: k for k, v in KINDS.items()}
#: The plot's x axis, in the words and frame of the range typed.
AXIS_TITLES = {
    "tilt": "tilt relative to the current pose [deg]",
    "path": "finger path: t (0 at the marked start, 1 at the end)",
    "mu": f"finger {MU} (every finger)",
    "f_max": "finger f_max [N] (every finger)",
    "gravity": "gravity g [m/s²]",
}
#: Most samples the tab runs (the CLI takes up to 10,000).
MAX_TAB_SAMPLES = 400
#: The range by what varies, checked in words (``app.web.fields``).
RANGES = {
    "tilt": Field("From, to [deg] (relative to the current pose)", lo=-360.0, hi=360.0),
    "path": Field("From, to"),
    "mu": Field(f"From, to (finger {MU})", lo=0.0, hi=lambda lim: lim.max_mu),
    "f_max": Field("From, to (finger f_max [N])", lo=0.0, above=True, hi=lambda lim: lim.max_force),
    "gravity": Field("From, to (g [m/s²])", lo=0.0, hi=lambda lim: lim.max_gravity),
}


@dataclass(frozen=True)
class SweepChoice:
    """What the tab's inputs ask for: what varies, over which range, how many samples, the schedule's floors.

    ``lo``, ``hi``: degrees relative to the current pose (tilt) or the values (mu,
    f_max, g); ``finger``, ``start``, ``end``: the finger path's finger and marked points.
    """

    kind: str
    lo: float
    hi: float
    samples: int
    finger: int = 0
    start: list[float] | None = None
    end: list[float] | None = None
    min_stability: float = 0.0
    min_fraction: float = 0.8

    def value(self, k: int) -> float:
        """Return the varied number at sample ``k``, as typed (a tilt relative to the pose; t for a path)."""
        t = k / (self.samples - 1)
        return t if self.kind == "path" else self.lo + (self.hi - self.lo) * t


def has_tumble(data: dict[str, Any]) -> bool:
    """Whether the scenario (as read) turns: its motion has an angular velocity."""
    w = np.asarray(data.get("motion", {}).get("angular", [0.0, 0.0, 0.0]), float)
    return bool(np.linalg.norm(w) >= 1e-12)


def default_kind(data: dict[str, Any]) -> str:
    """Return the kind of sweep that fits the motion: a tumble sweeps its tilt, a slide the fingers' μ."""
    return "tilt" if has_tumble(data) else "mu"


def _tilt_vary(choice: SweepChoice, data: dict[str, Any], rotation: np.ndarray) -> list[dict[str, Any]]:
    """Return the poses of a tilt sweep: turned about the world direction of the tumble's axis."""
    if not has_tumble(data):
        raise ValueError(
            "the tilt sweep tumbles about the floor edge: choose a tumble in the Motion tab "
            f"(or sweep finger {MU}, f_max, gravity or a finger path)"
        )
    w = np.asarray(data["motion"]["angular"], float)
    axis_world = rotation @ (w / np.linalg.norm(w))
    turned = [turned_about(axis_world, choice.value(k), rotation) for k in range(choice.samples)]
    # the angle first: the CLI's plot takes the first varied number
    return [
        {"key": "pose.rotation.angle_deg", "values": [ang for _, ang in turned]},
        {"key": "pose.rotation.axis", "values": [ax for ax, _ in turned]},
    ]


def build_vary(choice: SweepChoice, data: dict[str, Any], rotation: np.ndarray) -> list[dict[str, Any]]:
    """Return the ``vary`` entries of a sweep from the current scenario ``data`` (as read), posed by ``rotation``."""
    kind = choice.kind
    if kind == "tilt":
        return _tilt_vary(choice, data, rotation)
    if kind == "path":
        if choice.start is None or choice.end is None:
            raise ValueError("mark the finger path's start and end first (drag the finger there, press Mark)")
        return [{"key": f"fingers[{choice.finger}].point", "from": choice.start, "to": choice.end}]
    if kind in ("mu", "f_max"):
        n = len(data.get("fingers", []))
        return [{"key": f"fingers[{i}].{kind}", "from": choice.lo, "to": choice.hi} for i in range(n)]
    if kind == "gravity":
        return [{"key": "gravity", "from": choice.lo, "to": choice.hi}]
    raise ValueError(f"unknown kind of sweep {kind!r}")


def sweep_file(choice: SweepChoice, read: dict[str, Any], name: str) -> dict[str, Any]:
    """Return the ``graspless-sweep/1`` dict of ``choice`` from the scenario as read.  Raises ``ValueError``."""
    if not 2 <= choice.samples <= MAX_TAB_SAMPLES:
        raise ValueError(f"Samples: from 2 to {MAX_TAB_SAMPLES} in the planner, got {choice.samples}")
    rot = read["pose"]["rotation"]
    R0 = rotation_matrix(np.asarray(rot["axis"], float), float(rot["angle_deg"]))
    return {
        "format": "graspless-sweep/1",
        "name": f"{name or 'scenario'}: {KINDS[choice.kind]}",
        "scenario": read,
        "samples": choice.samples,
        "vary": build_vary(choice, read, R0),
        "schedule": {"min_stability": choice.min_stability, "min_fraction": choice.min_fraction},
    }


def x_values(choice: SweepChoice) -> tuple[list[float], str]:
    """Return the plot's x values (one per sample) and axis title, in the frame and units typed in."""
    return [choice.value(k) for k in range(choice.samples)], AXIS_TITLES[choice.kind]


def sample_words(choice: SweepChoice, result: SweepResult, k: int) -> str:
    """Return sample ``k`` in words: ``tilt +30° from the current pose``, ``finger μ 0.35``, ``finger 1 at (…)``."""
    v = choice.value(k)
    if choice.kind == "tilt":
        return f"tilt {v:+.4g}° from the current pose"
    if choice.kind == "path":
        p = result.sweep.values(k).get(f"fingers[{choice.finger}].point", [])
        return f"finger {choice.finger} at ({', '.join(f'{float(x):.3g}' for x in p)}), t = {v:.3g}"
    unit = {"mu": "", "f_max": " N", "gravity": " m/s²"}[choice.kind]
    name = {"mu": f"finger {MU}", "f_max": "finger f_max", "gravity": "g"}[choice.kind]
    return f"{name} {v:.4g}{unit}"


def with_schedule(solved: Solved, c: Choice | None) -> Solved:
    """Return ``solved`` with its plan's best replaced by the scheduled combination ``c`` (None: a gap)."""
    plan = solved.plan
    if c is None:
        plan = dataclasses.replace(plan, status=PlanStatus.NO_STABLE_MODE, best_index=None, equivalent=())
    else:
        idx = next(i for i, x in enumerate(plan.combinations) if x.modes == c.modes)
        best = Choice(c.modes, c.f_com, c.stability)
        plan = dataclasses.replace(plan, status=PlanStatus.STABLE, best=best, best_index=idx, equivalent=())
    _ = plan.nominal  # computed here, not while drawing
    return dataclasses.replace(solved, plan=plan)


__all__ = [
    "AXIS_TITLES",
    "KINDS",
    "LABEL_TO_KIND",
    "MAX_TAB_SAMPLES",
    "RANGES",
    "SweepChoice",
    "build_vary",
    "default_kind",
    "has_tumble",
    "sample_words",
    "sweep_file",
    "with_schedule",
    "x_values",
]
