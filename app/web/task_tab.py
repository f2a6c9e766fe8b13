"""The planner's "Task" tab: plan a whole manipulation from the current scenario to a goal pose, play it, export it.

The start is the scenario on screen (its pose, where the planner shows it);
the goal is a ghost of the object (``/task/goal``): drag its arrows on the
floor, pick the face it rests on, type its yaw.  "Plan" reads the task
(``solver.read_task``: a bad one is refused at once, naming the key) and runs
``solver.plan_task`` on a thread of its own (never on the event loop, never on
the solver threads the drags use), with a progress bar and a "Cancel"; a task
without a plan shows why and how close the search came.  A planned
manipulation is played in the 3D view (``app.web.task_player``) and "Export
manipulation" downloads the ``graspless-manipulation/1`` file, as
``graspless task`` writes it.

The app builds no matrix here: every number comes from the frozen
``solver.Manipulation``; the scene is ``app.web.task_scene``'s.
"""

from __future__ import annotations

import html
import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import viser

import solver
from app.state.solving import Solved
from app.web.guards import tab_action
from app.web.hosts import BrowserHost, HasView
from app.web.in_flight import put
from app.web.task_player import Player
from app.web.task_scene import TaskScene
from solver import GrasplessError
from solver.task.evaluator import TaskCancelled
from solver.task.floor import Pose as FloorPose
from solver.task.floor import pose_of, resting_faces, rotation_of

log = logging.getLogger(__name__)

#: The primitives menu: label -> the task's ``primitives``.
PRIMITIVES = {
    "slide, tumble": ["slide", "tumble"],
    "slide, tumble, pivot": ["slide", "tumble", "pivot"],
    "slide": ["slide"],
    "tumble": ["tumble"],
    "slide, pivot": ["slide", "pivot"],
}
#: Least time between two progress updates [s].
PROGRESS_PERIOD = 0.1


@dataclass(frozen=True)
class Goal:
    """The goal as the tab's inputs give it: a body face (as in task files), the yaw [deg], the position [m]."""

    face: int
    yaw_deg: float
    position: tuple[float, float]


@dataclass(frozen=True)
class TaskOptions:
    """The search's settings from the tab: primitives allowed, least z, budgets."""

    primitives: tuple[str, ...] = ("slide", "tumble")
    min_stability: float = 0.2
    solves: int = 5000
    placements: int = 120
    max_primitives: int = 4


def start_of(solved: Solved) -> dict[str, Any]:
    """Return the task's ``start``: the scenario's rotation, standing where the planner shows it."""
    rot = solved.scenario.to_dict()["pose"]["rotation"]
    x, y = (float(v) + 0.0 for v in solved.pose.position[:2])
    return {"rotation": {"axis": list(rot["axis"]), "angle_deg": float(rot["angle_deg"])}, "position": [x, y]}


def task_dict(solved: Solved, goal: Goal, options: TaskOptions) -> dict[str, Any]:
    """Return the ``graspless-task/1`` dict from the scenario on screen to ``goal``."""
    return {
        "format": "graspless-task/1",
        "name": f"{solved.name or 'scenario'}: to face {goal.face}, yaw {goal.yaw_deg:g} deg, "
        f"at ({goal.position[0]:.3g}, {goal.position[1]:.3g}) m",
        "scenario": solved.scenario.to_dict(),
        "start": start_of(solved),
        "goal": {"face": goal.face, "yaw_deg": goal.yaw_deg, "position": list(goal.position)},
        "primitives": list(options.primitives),
        "min_stability": options.min_stability,
        "budget": {"solves": options.solves, "placements": options.placements, "primitives": options.max_primitives},
    }


def read_checked(data: dict[str, Any], base_dir: Path | None) -> solver.Task:
    """Read the tab's task (``solver.read_task``); a start off the faces says how to put it on one."""
    try:
        return solver.read_task(data, base_dir=base_dir)
    except solver.TaskError as exc:
        if exc.key.startswith("start"):
            raise solver.TaskError(
                exc.key, f"{exc.reason} (the start is the scenario on screen: set it on a face, Object → Tilt angle)"
            ) from None
        raise


def face_labels(body: Any) -> dict[str, int]:
    """Return the faces the object rests on stably, label -> body face (as task files name them)."""
    faces = sorted(int(f.face) for f in resting_faces(body) if f.stable and f.face is not None)
    return {f"face {k}": k for k in faces}


def outcome_text(m: solver.Manipulation) -> str:
    """Say what the search found: the totals, or why there is no plan and how close it came."""
    s = m.search
    spent = f"{s['solves']} plans, {s['candidates']} candidate sequences, {s['seconds']:.1f} s"
    if m.totals is not None:
        t = m.totals
        return (
            f"planned: {t.primitives} primitives, {t.regrasps} regrasps, {t.switches} mode switches, "
            f"least z {t.least_stability:.4g}, cost {t.cost:g} ({spent})"
        )
    out = f"{m.status}: {m.reason} ({spent})"
    c = m.closest
    if c:
        best = c["failed"]["best_least_stability"]
        out += (
            f". Closest: {c['primitives_planned']} of {len(c['sequence'])} primitives of "
            f"[{', '.join(c['sequence'])}] planned; the {c['failed']['what']} failed"
            + ("" if best is None else f" (best least z {best:.3g})")
            + f"; it reached face {c['reached']['face']}, {c['distance_to_goal']:.3g} m from the goal"
        )
    return out


class DrawsPlans(Protocol):
    """The planner's drawing of its plans: who is told of each plan drawn."""

    listeners: list[Callable[[Solved], None]]


class TaskHost(BrowserHost, HasView, Protocol):
    """What the Task tab uses of its browser's session."""

    @property
    def screen(self) -> DrawsPlans:
        """The planner's drawing of its plans (``app.web.screen.Screen``)."""
        ...


class TaskTab:
    """The widgets, the goal and the runs of one browser's Task tab (handles created in ``container``)."""

    def __init__(self, host: TaskHost, container: viser.GuiTabHandle) -> None:
        self.host = host
        self.client = host.client
        self.scene = TaskScene(self.client.scene)
        self._cancel = threading.Event()
        self._lock = threading.Lock()
        self._running = False
        self._thread: threading.Thread | None = None
        self._last_progress = 0.0
        self._faces: dict[str, int] = {}
        self.result: solver.Manipulation | None = None
        with container:
            self._add_handles(self.client.gui)
            self.player = Player(host, self.scene, self.client.gui)
            self.export = self.client.gui.add_button(
                "Export manipulation", icon=viser.Icon.DOWNLOAD, disabled=True, hint="graspless-manipulation/1"
            )
        for h in (self.face, self.yaw, self.position):
            h.on_update(self._guard(self._goal_changed))
        self.show_goal.on_update(self._guard(self._toggle_goal))
        self.plan.on_click(self._guard(self._start))
        self.cancel.on_click(self._guard(self._cancel.set))
        self.export.on_click(self._guard(self._export))

    def _add_handles(self, gui: viser.GuiApi) -> None:
        gui.add_markdown(
            "From the scenario on screen to the goal: the green ghost (drag its arrows on the floor), "
            "its face, its yaw."
        )
        self.show_goal = gui.add_checkbox("Show the goal", initial_value=False)
        self.face = gui.add_dropdown("Goal face", ["(show the goal)"], hint="a face the object rests on stably")
        self.yaw = gui.add_number("Goal yaw [deg]", 0.0, step=5.0, hint="turn about the vertical")
        self.position = gui.add_vector2("Goal x, y [m]", (1.0, 0.0), step=0.05, hint="the object frame's origin")
        self.primitives = gui.add_dropdown("Primitives", list(PRIMITIVES), initial_value="slide, tumble")
        self.min_z = gui.add_number("Least z", 0.2, min=0.0, step=0.05, hint="every sample keeps at least this z")
        self.budget = gui.add_number("Budget (plans)", 5000, min=1, max=10**7, step=100)
        self.placements = gui.add_number("Placements per grasp", 120, min=10, max=10**5, step=10)
        self.plan = gui.add_button("Plan", icon=viser.Icon.PLAYER_PLAY)
        self.cancel = gui.add_button("Cancel", icon=viser.Icon.PLAYER_STOP, color="red", disabled=True)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.status = gui.add_html(self._status_html("idle", "set the goal and press Plan"))

    def _guard(self, action: Callable[[], Any]) -> Callable[[Any], None]:
        return tab_action(self.host, "Task", action)

    @staticmethod
    def _status_html(state: str, text: str) -> str:
        return f'<div data-testid="task-status" data-state="{state}" style="font-size:0.85em">{html.escape(text)}</div>'

    def _say(self, state: str, text: str) -> None:
        self.status.content = self._status_html(state, text)

    @property
    def running(self) -> bool:
        """Whether a search runs."""
        return self._running

    # ---- the goal

    def _good(self) -> Solved:
        good = self.host.state.good
        if good is None:
            raise ValueError("no valid scenario on screen yet")
        return good

    def _sync_faces(self, good: Solved) -> None:
        """Offer the faces of the object on screen; a fresh object starts the goal beside the start."""
        faces = face_labels(good.scenario.body)
        if faces == self._faces:
            return
        self._faces = faces
        if not faces:
            raise ValueError("the object rests stably on no face: there is no goal to set")
        start, _off = pose_of(good.scenario.body, good.scenario.rotation, (0.0, 0.0))
        here = f"face {resting_faces(good.scenario.body)[start.face].face}"
        x, y = (float(v) for v in good.pose.position[:2])
        with self.client.atomic():
            self.face.options = list(faces)
            put(self.face, here if here in faces else next(iter(faces)))
            put(self.yaw, round(math.degrees(start.yaw), 6) + 0.0)
            put(self.position, (round(x + good.scenario.body.extent, 6) + 0.0, round(y, 6) + 0.0))

    def goal(self) -> Goal:
        """Return the goal the inputs give (the faces of the object on screen)."""
        self._sync_faces(self._good())
        if self.face.value not in self._faces:
            raise ValueError(f"Goal face: choose one of {', '.join(self._faces)}")
        x, y = (float(v) for v in self.position.value)
        yaw = float(self.yaw.value)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise ValueError("Goal: the position and the yaw must be finite numbers")
        return Goal(self._faces[self.face.value], yaw, (x, y))

    def _toggle_goal(self) -> None:
        if self.show_goal.value:
            self.draw_goal()
        else:
            with self.client.atomic():
                self.scene.hide_goal()

    def _goal_changed(self) -> None:
        put(self.show_goal, True)
        self.draw_goal()

    def draw_goal(self) -> None:
        """Draw the ghost where the inputs put the goal."""
        good = self._good()
        g = self.goal()
        body = good.scenario.body
        facet = next(f.index for f in resting_faces(body) if f.face == g.face)
        R = rotation_of(body, FloorPose(facet, math.radians(g.yaw_deg), g.position))
        with self.client.atomic():
            self.scene.ghost(body, R, g.position, self._on_ghost_moved)
        self.client.flush()

    def _on_ghost_moved(self, event: Any) -> None:
        """Take the x, y of the ghost dragged in the browser as the goal's (it never leaves the floor)."""
        if getattr(event, "client", None) is None or self.host.closed:
            return
        try:
            x, y = (float(v) for v in event.target.position[:2])
            if math.isfinite(x) and math.isfinite(y):
                put(self.position, (round(x, 6) + 0.0, round(y, 6) + 0.0))
        except Exception:  # a bad message never ends the planner
            log.exception("moving the goal failed")

    # ---- planning

    def options(self) -> TaskOptions:
        """Return the search's settings from the inputs."""
        return TaskOptions(
            tuple(PRIMITIVES.get(self.primitives.value, ["slide", "tumble"])),
            float(self.min_z.value),
            int(self.budget.value),
            int(self.placements.value),
        )

    def _start(self) -> None:
        with self._lock:
            if self._running:
                raise ValueError("a search is running: wait for it or press Cancel")
            good = self._good()
            task = read_checked(task_dict(good, self.goal(), self.options()), good.base_dir)
            self._running = True
        self._cancel.clear()
        self.player.stop()
        with self.client.atomic():
            self.plan.disabled = True
            self.cancel.disabled = False
            put(self.progress, 0.0)
            self.progress.visible = True
            self._say("running", f"planning (budget {task.budget.solves} plans)…")
        self._thread = threading.Thread(target=self._solve, args=(task,), name="graspless-task", daemon=True)
        self._thread.start()

    def _progress(self, done: int, total: int) -> None:
        now = time.monotonic()
        if now - self._last_progress >= PROGRESS_PERIOD:
            self._last_progress = now
            put(self.progress, min(100.0, 100.0 * done / max(total, 1)))
            self._say("running", f"{done} plans solved (budget {total})…")

    def _solve(self, task: solver.Task) -> None:
        try:
            m = solver.plan_task(
                task, progress=self._progress, cancelled=lambda: self._cancel.is_set() or self.host.closed
            )
        except TaskCancelled as exc:
            self._finish(None, f"cancelled: {exc}", "cancelled")
            return
        except Exception as exc:
            if not isinstance(exc, (ValueError, GrasplessError)):
                log.exception("task planning failed")
            self._finish(None, f"failed: {exc}", "failed")
            return
        self._finish(m, outcome_text(m), "done" if m.planned else m.status)

    def _finish(self, m: solver.Manipulation | None, text: str, state: str) -> None:
        try:
            if self.host.closed:
                return
            with self.client.atomic():
                self.progress.visible = False
                self.plan.disabled = False
                self.cancel.disabled = True
                self._say(state, text)
                if m is not None:
                    self.result = m
                    self.export.disabled = False
            if m is not None and m.planned:
                self.player.load(m)
            self.client.flush()
        except Exception:
            log.exception("showing the manipulation failed")
        finally:
            with self._lock:
                self._running = False

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until no search runs (tests); False on timeout."""
        t = self._thread
        if t is not None:
            t.join(timeout)
        return not self._running

    # ---- export

    def _export(self) -> None:
        m = self.result
        if m is None:
            raise ValueError("plan a task first")
        stem = "".join(c if c.isalnum() or c in "-_" else "-" for c in Path(self.host.state.name).stem) or "task"
        self.client.send_file_download(
            f"{stem}.manipulation.json", (m.to_json() + "\n").encode(), save_immediately=True
        )


def attach(host: TaskHost, tabs: viser.GuiTabGroupHandle) -> TaskTab:
    """Add the Task tab to a browser's panel, as a tab of its tab group (told of each plan the planner draws)."""
    tab = TaskTab(host, tabs.add_tab("Task"))
    host.screen.listeners.append(tab.player.on_plan)
    return tab


__all__ = ["PRIMITIVES", "Goal", "TaskHost", "TaskOptions", "TaskTab", "attach", "outcome_text", "task_dict"]
