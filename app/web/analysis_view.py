"""Reading a plan in the planner: the panel block, the scene layer and the background work of one browser.

``AnalysisPanel`` creates every GUI handle of the analysis (one place): the
"Reading the plan" folder with the band / bracket / limiting-disturbance text,
the "Highlight combination" menu, the objective toggle and the Z slider.
``AnalysisSession`` joins them to a browser's session (``AnalysisHost``):

- ``plan_options()``: the keywords of ``solver.plan`` for the browser's objective;
- ``after_solve(solved, dragging=)``: in the solve thread, the cheap parts (when live);
- ``draw(solved)``: inside ``client.atomic()``, the text and the scene layer, and the bands
  beside the commands of the panel's results table (``with_bands``: after ``PanelWriter.show``);
- ``after_draw(solved, dragging=)``: after a drag ends or an edit, the bracket (and
  the cheap parts if the drag skipped them) on the planner's analysis thread,
  then the text and layer again;
- ``close()``.

The scene layer lives under ``/object/analysis`` (object frame):
``band/I`` (a translucent segment on force finger I's command arrow),
``limiting_disturbance/force``, ``.../moment_arc``, ``.../moment_head``,
``.../label``, and ``witness/contacts/K``, ``witness/fingers/I``,
``witness/label`` for the highlighted combination.
"""

from __future__ import annotations

import html
import logging
import math
import re
from concurrent.futures import Executor
from typing import Any, Protocol

import numpy as np
import viser
from numpy.typing import NDArray

from app.state.analysis_state import (
    MAX_MIN_STABILITY,
    AnalysisState,
    AnalysisView,
    CheapAnalysis,
    cheap_analysis,
)
from app.state.solving import Solved
from app.web import view as V
from app.web.hosts import BrowserHost, HasView
from app.web.plan_html import DASH, fmt_z
from app.web.request import Request
from app.web.retained import Retained
from app.web.view import Sizes
from app.web.wiring import Wiring
from app.web.worker import LatestOnly
from solver import Mode, Plan
from solver.analysis import Witness
from solver.errors import ScenarioError

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

LIMIT_COLOR: V.Color = (214, 39, 40)  # red: the limiting disturbance
BAND_COLOR: V.Color = (255, 190, 60)  # light orange: the f_com band
SQUEEZE_COLOR: V.Color = (230, 200, 0)  # yellow: contacts and fingers that squeeze

GOALS = {"max stability": "max-stability", "min force at z ≥ Z": "min-force"}
GOAL_LABELS = {v: k for k, v in GOALS.items()}
NO_HIGHLIGHT = "none"

Z_TOOLTIP = (
    "z is the stability of eq. (9): the radius of the largest ball of disturbance wrenches "
    "(in the norm of eq. (6)) that the grasp resists in the 76 vertex directions of its "
    "polytope approximation, at the commanded forces; larger is safer. 'true' is a certified "
    "bracket [lower-upper] on that radius over every direction of disturbance and every command "
    "within the limits."
)


def fmt3(x: float) -> str:
    return f"{x:.3g}"


def band_text(f: float, band: tuple[float, float]) -> str:
    """``6.48 N (5.1-7.9)``: the command and its band [N]."""
    return f"{fmt3(f)} N ({fmt3(band[0])}-{fmt3(band[1])})"


def bracket_text(z: float | None, view: AnalysisView) -> str:
    """``z = 2.372 (true 2.5-2.6)``, or what is happening instead of the bracket."""
    if z is None:
        return f"z = {DASH}"
    head = f"z = {fmt_z(z)}"
    b = view.bracket
    if b is not None:
        if b.lower == math.inf:
            return f"{head} (true: unbounded)"
        return f"{head} (true {fmt3(b.lower)}-{fmt3(b.upper)})"
    return f"{head} (true: computing…)" if view.pending else head


_BAND_SPAN = re.compile(r'<span data-testid="fcom-band-\d+">[^<]*</span>')


def with_bands(results: str, view: AnalysisView, plan: Any) -> str:
    """Write each force finger's band after its command in the panel's results table (``fcom-I`` cells).

    ``6.480 / 10 (6.03-6.83)``.  Bands shown before are replaced; a table without such cells is left as is.
    """
    out = _BAND_SPAN.sub("", results)
    cheap = view.cheap if view.plan is plan else None
    if cheap is None or cheap.band is None:
        return out
    for i, b in enumerate(cheap.band):
        if b is None:
            continue
        cell = re.compile(f'(<span data-testid="fcom-{i}">[^<]*</span>)')
        extra = f'<span data-testid="fcom-band-{i}"> ({fmt3(b[0])}-{fmt3(b[1])})</span>'
        out = cell.sub(lambda m: m.group(1) + extra, out, count=1)  # noqa: B023 (used at once)
    return out


def highlight_options(solved: Solved) -> list[str]:
    """Return the highlight menu: none, then each combination with excessive internal force."""
    out = [NO_HIGHLIGHT]
    for k, c in enumerate(solved.plan.combinations):
        if c.internal_force:
            out.append(f"#{k} " + "".join("F" if m is Mode.FORCE else "P" for m in c.modes))
    return out


def option_index(option: str) -> int | None:
    """Return the combination index of a highlight menu entry (None for none); ``ScenarioError`` if none."""
    if option == NO_HIGHLIGHT:
        return None
    head = str(option).split(" ")[0]
    if not (head.startswith("#") and head[1:].isdecimal() and len(head) <= 5):
        raise ScenarioError("highlight", f"no combination {str(option)[:30]!r}")
    return int(head[1:])


def analysis_html(solved: Solved, view: AnalysisView) -> str:
    """Write the text block: bracket (with tooltip), bands, limiting disturbance, highlighted witness, objective."""
    plan = solved.plan
    mine = view.plan is plan
    cheap = view.cheap if mine else None
    z = plan.best.stability if plan.stable else None
    shown = view if mine else AnalysisView(plan, None, None, False, None, view.goal)
    parts = [
        '<div style="font-size:0.85em;line-height:1.4">',
        f'<div><span data-testid="bracket" title="{html.escape(Z_TOOLTIP)}" '
        f'style="font-weight:600;border-bottom:1px dotted #667;cursor:help">'
        f"{html.escape(bracket_text(z, shown))}</span> "
        f'<span title="{html.escape(Z_TOOLTIP)}" style="color:#667;cursor:help">(what is z?)</span></div>',
    ]
    if view.goal.kind == "min-force":
        total = sum(f for f in plan.best.f_com if f is not None) if plan.stable else None
        parts.append(
            f'<div data-testid="objective">objective: least total force at z ≥ '
            f"{view.goal.min_stability:.3g}"
            + (f", total {fmt3(total)} N" if total is not None else ": out of reach")
            + "</div>"
        )
    else:
        parts.append('<div data-testid="objective">objective: max stability</div>')
    if cheap is not None and cheap.band is not None:
        pct = f"{100.0 * cheap.band_fraction:g}"
        for i, b in enumerate(cheap.band):
            f = plan.best.f_com[i]
            if b is not None and f is not None:
                parts.append(
                    f'<div>F{i} f_com <span data-testid="band-{i}">{band_text(f, b)}</span>'
                    f' <span style="color:#667">(z ≥ {100 - float(pct):g} % of z*)</span></div>'
                )
    if cheap is not None and cheap.limiting is not None:
        F, M = cheap.limiting[:3], cheap.limiting[3:]
        parts.append(
            f'<div data-testid="limiting">limiting disturbance: |F| {fmt3(float(np.linalg.norm(F)))} N, '
            f"|M| {fmt3(float(np.linalg.norm(M)))} N m (red arrow and arc at the centre of mass)</div>"
        )
    elif cheap is None and mine and plan.stable:
        parts.append('<div style="color:#667">band and limiting disturbance: after the drag…</div>')
    if view.highlight is not None and mine:
        w = cheap.witnesses.get(view.highlight) if cheap is not None else None
        if w is None:
            text = f"#{view.highlight}: finding the squeezing contacts…"
        else:
            env = ", ".join(map(str, w.environment)) or "none"
            text = (
                f"#{view.highlight} squeezes: environment contacts {env}; "
                f"fingers {', '.join(map(str, w.fingers)) or 'none'} (yellow)"
            )
        parts.append(f'<div data-testid="witness">{html.escape(text)}</div>')
    if view.error and mine:
        parts.append(f'<div style="color:#a02">{html.escape(view.error)}</div>')
    parts.append("</div>")
    return "".join(parts)


class AnalysisPanel:
    """Every GUI handle of the analysis, in a folder placed after ``order``."""

    def __init__(self, gui: viser.GuiApi, order: float | None = None) -> None:
        with gui.add_folder("Reading the plan", expand_by_default=True, order=order):
            self.text = gui.add_html("<i>analysing…</i>")
            self.highlight = gui.add_dropdown(
                "Highlight combination",
                [NO_HIGHLIGHT],
                initial_value=NO_HIGHLIGHT,
                hint="a combination with internal force: its squeezing contacts and fingers turn yellow in the scene",
            )
            # a menu, not a row of buttons: it shows which objective is in force
            self.goal = gui.add_dropdown(
                "Objective",
                list(GOALS),
                initial_value=GOAL_LABELS["max-stability"],
                hint="max stability (the paper), or the least total finger force keeping z ≥ Z (Section IV-D)",
            )
            self.min_stability = gui.add_slider(
                "Z (min force)",
                min=0.0,
                max=MAX_MIN_STABILITY,
                step=0.05,
                initial_value=1.0,
                hint="the stability floor of 'min force'",
            )

    def show(self, solved: Solved, view: AnalysisView) -> None:
        """Write the analysis of ``solved`` into the folder (text, highlight menu)."""
        self.text.content = analysis_html(solved, view)
        opts = highlight_options(solved)
        if tuple(self.highlight.options) != tuple(opts):
            self.highlight.options = opts
        want = next((o for o in opts if view.highlight is not None and option_index(o) == view.highlight), NO_HIGHLIGHT)
        menu: Any = self.highlight  # set by the program: its callbacks see no client
        if menu.value != want:
            menu.value = want


def tube(a: FloatArray, b: FloatArray, radius: float, sides: int = 14) -> tuple[FloatArray, NDArray[np.int64]]:
    """Return a closed cylinder mesh from ``a`` to ``b`` (vertices (2 sides + 2, 3), faces (4 sides, 3))."""
    axis = np.asarray(b, float) - np.asarray(a, float)
    u, v = V.perpendicular(axis / max(float(np.linalg.norm(axis)), 1e-300))
    t = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
    ring = radius * (np.cos(t)[:, None] * u[None, :] + np.sin(t)[:, None] * v[None, :])
    verts = np.vstack([a + ring, b + ring, [a], [b]])
    k = np.arange(sides)
    k1 = (k + 1) % sides
    side = np.vstack([np.stack([k, k1, sides + k], 1), np.stack([k1, sides + k1, sides + k], 1)])
    caps = np.vstack(
        [
            np.stack([np.full(sides, 2 * sides), k1, k], 1),
            np.stack([np.full(sides, 2 * sides + 1), sides + k, sides + k1], 1),
        ]
    )
    return verts, np.vstack([side, caps]).astype(np.int64)


def _draw_bands(R: Retained, plan: Plan, band: tuple[tuple[float, float] | None, ...], S: Sizes) -> None:
    """Draw each force finger's band as a translucent segment on its command arrow."""
    for i, b in enumerate(band):
        fc = plan.model.fingers[i]
        if b is None or not fc.f_max > 0:
            continue
        inner = fc.point - fc.normal * (2 * S.finger_radius)
        lo, hi = (inner - fc.normal * (S.command * min(max(x / fc.f_max, 0.0), 1.0)) for x in b)
        if float(np.linalg.norm(hi - lo)) < 1e-3 * S.L:
            hi = lo - fc.normal * 1e-3 * S.L
        verts, faces = tube(lo, hi, 3.2 * S.shaft)
        R.mesh(f"/object/analysis/band/{i}", verts, faces, BAND_COLOR, opacity=0.45, side="double", flat_shading=False)


def _draw_witness(R: Retained, solved: Solved, k: int, w: Witness, S: Sizes) -> None:
    """Draw the contacts and fingers that squeeze the object in combination ``k`` (its witness ``w``)."""
    model = solved.plan.model
    for c in w.environment:
        point = model.env[c].point
        R.sphere(f"/object/analysis/witness/contacts/{c}", 2.2 * S.contact_radius, SQUEEZE_COLOR, point, opacity=0.75)
    for i in w.fingers:
        centre = model.fingers[i].point - S.finger_radius * model.fingers[i].normal
        R.sphere(f"/object/analysis/witness/fingers/{i}", 1.6 * S.finger_radius, SQUEEZE_COLOR, centre, opacity=0.5)
    pts = [model.env[c].point for c in w.environment] + [model.fingers[i].point for i in w.fingers]
    if pts:
        up = solved.pose.up_in_object()
        R.label("/object/analysis/witness/label", f"#{k} squeezes", np.mean(pts, axis=0) + 0.3 * S.L * up)


def draw_layer(R: Retained, solved: Solved, view: AnalysisView) -> None:
    """Draw the analysis layer of the scene under ``/object/analysis`` (between ``begin`` and ``sweep``)."""
    if view.plan is not solved.plan or view.cheap is None:
        return
    cheap = view.cheap
    S = Sizes(solved.scenario.body.extent)
    if cheap.band is not None:
        _draw_bands(R, solved.plan, cheap.band, S)
    if cheap.limiting is not None:
        _draw_limiting(R, solved.scenario.body.com, cheap.limiting, S)
    w = cheap.witnesses.get(view.highlight) if view.highlight is not None else None
    if w is not None and view.highlight is not None:
        _draw_witness(R, solved, view.highlight, w, S)


def _draw_limiting(R: Retained, com: FloatArray, wrench: FloatArray, S: Sizes) -> None:
    base = "/object/analysis/limiting_disturbance"
    F, M = np.asarray(wrench[:3], float), np.asarray(wrench[3:], float)
    nF, nM = float(np.linalg.norm(F)), float(np.linalg.norm(M))
    tip = com
    if nF > 0:
        tip = com + 0.55 * S.L * F / nF
        R.arrows(
            f"{base}/force",
            np.array([[com, tip]]),
            LIMIT_COLOR,
            shaft=1.2 * S.shaft,
            head_radius=1.2 * S.head_radius,
            head_length=S.head_length,
        )
    if nM > 0:
        w = M / nM
        arc = V.rotation_arc(com, w, 0.22 * S.L, 270.0)
        R.lines(f"{base}/moment_arc", np.stack([arc[:-1], arc[1:]], axis=1), LIMIT_COLOR, thickness=3.0)
        tangent = arc[-1] - arc[-2]
        tangent /= np.linalg.norm(tangent)
        R.arrows(
            f"{base}/moment_head",
            np.array([[arc[-1] - 0.02 * S.L * tangent, arc[-1] + 0.05 * S.L * tangent]]),
            LIMIT_COLOR,
            shaft=0.5 * S.shaft,
            head_radius=0.9 * S.head_radius,
            head_length=0.8 * S.head_length,
        )
    R.label(f"{base}/label", f"limiting disturbance {nF:.3g} N, {nM:.3g} N m", tip, anchor="top-center")


class AnalysisHost(BrowserHost, HasView, Protocol):
    """What the analysis uses of its browser's session."""


class AnalysisSession:
    """The analysis of one browser (see the module docstring for the hooks).

    ``results`` is the panel's plan table (the bands go beside its commands);
    the analysis folder is placed at ``order`` in the panel.
    """

    def __init__(
        self, host: AnalysisHost, executor: Executor, wiring: Wiring, results: viser.GuiHtmlHandle, order: float
    ) -> None:
        self.host = host
        self.results = results
        self.state = AnalysisState()
        self.panel = AnalysisPanel(host.client.gui, order)
        self.layer = Retained(host.client.scene)
        self.worker: LatestOnly[Solved] = LatestOnly(executor, self._complete)
        #: another plan than the one being edited is on screen (``draw_other``)
        self.other = False
        wiring.pick(self.panel.highlight, self._choose_highlight)
        wiring.pick(self.panel.min_stability, self._set_goal)
        wiring.pick(self.panel.goal, self._set_goal)

    # ---- actions (run by ``Wiring.safe``: errors become notifications)

    def _set_goal(self) -> Request | None:
        kind = GOALS.get(str(self.panel.goal.value))
        if kind is None:
            raise ScenarioError("objective", f"no objective {str(self.panel.goal.value)[:40]!r}")
        old = self.state.goal
        z = self.panel.min_stability.value
        if not isinstance(z, (int, float)):
            raise ScenarioError("min_stability", "must be a number")
        goal = self.state.set_goal(kind, float(z))
        if goal == old or (goal.kind == old.kind == "max-stability"):
            return None
        return Request("edit")

    def _choose_highlight(self) -> None:
        self.state.set_highlight(option_index(str(self.panel.highlight.value)))
        good = self.host.state.good
        if good is not None:
            self._redraw(good)

    # ---- the hooks

    def plan_options(self) -> dict[str, Any]:
        """Return the keywords of ``solver.plan`` for the browser's objective."""
        return self.state.plan_options()

    def after_solve(self, solved: Solved, *, dragging: bool) -> None:
        """In the solve thread: the cheap parts now, unless ``dragging`` and they have become slow."""
        self.state.on_solved(solved.plan, dragging=dragging)

    def draw(self, solved: Solved) -> None:
        """Draw the text and scene layer of ``solved`` (inside ``client.atomic()`` and the view's lock)."""
        self.other = False
        self._draw_view(solved, self.state.view())

    def draw_other(self, solved: Solved, cheap: CheapAnalysis | None) -> None:
        """Draw the analysis of a plan that is not the one being edited (a sweep's sample), from its ``cheap`` parts.

        Until the next ``draw``, the background work of the plan being edited draws nothing.
        """
        self.other = True
        self._draw_view(solved, AnalysisView(solved.plan, cheap, None, False, None, self.state.goal))

    def cheap_of(self, solved: Solved) -> CheapAnalysis | None:
        """Return the cheap parts of another plan's analysis (band, limiting disturbance), None if they fail."""
        try:
            return cheap_analysis(solved.plan, self.state.settings)
        except Exception:  # a bug in the numerics must not stop the planner
            log.exception("analysis failed")
            return None

    def _draw_view(self, solved: Solved, view: AnalysisView) -> None:
        self.panel.show(solved, view)
        results = self.results  # the Plan table: bands beside the commands
        if isinstance(results.content, str):
            banded = with_bands(results.content, view, solved.plan)
            if banded != results.content:
                results.content = banded
        self.layer.begin()
        draw_layer(self.layer, solved, view)
        self.layer.sweep()

    def after_draw(self, solved: Solved, *, dragging: bool) -> None:
        """Not while dragging: the bracket (and any missing cheap part) on the analysis thread."""
        if not dragging and self.state.view().plan is solved.plan:
            self.worker.submit(solved)

    def close(self) -> None:
        """Stop: pending analysis work is dropped."""
        self.worker.close()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until no analysis work is pending (tests)."""
        return self.worker.wait_idle(timeout)

    def _complete(self, solved: Solved) -> None:
        if self.host.closed or self.host.state.good is not solved:
            return
        try:
            done = self.state.complete(solved.plan)
        except Exception:  # a bug in the numerics must not stop the planner
            log.exception("analysis failed")
            return
        if done is not None and self.host.state.good is solved and not self.host.closed:
            self._redraw(solved)

    def _redraw(self, solved: Solved) -> None:
        if self.other:
            return
        try:
            with self.host.view.lock, self.host.client.atomic():
                self.draw(solved)
            self.host.client.flush()
        except Exception:
            log.exception("analysis drawing failed")


__all__ = [
    "AnalysisPanel",
    "AnalysisSession",
    "analysis_html",
    "band_text",
    "bracket_text",
    "draw_layer",
    "highlight_options",
    "option_index",
    "tube",
    "with_bands",
]
