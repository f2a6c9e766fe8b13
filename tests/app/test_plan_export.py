"""The planner's "Export plan" carries the analysis the panel shows (band, bracket, limiting disturbance,
witnesses) when it has been computed for that very plan, in the optional keys of ``graspless-plan/1``
(/work/shared/spec/studies-format.md, "Plan analysis"); never when it has not, never another plan's."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

import solver
from app.state.analysis_state import AnalysisState
from app.state.files import plan_file
from app.state.planner_state import PlannerState
from app.state.solving import Solved, solve_data
from tests.app_harness import PINCH, SCEN, connect, fire, on_screen, running_planner
from tests.helpers import wait_until
from tests.schemas import validate

ANALYSIS_KEYS = ("f_com_band", "band_fraction", "stability_bracket", "limiting_disturbance")


def _solved(name: str) -> Solved:
    st = PlannerState.from_file(SCEN / f"{name}.json")
    _version, data, base, hints, _, _ = st.snapshot()
    out = solve_data(data, base, hints)
    st.close()
    return out


def _exported(s: Any, monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """Press "Export plan" in browser ``s``; the file it downloads, parsed."""
    sent: list[tuple[str, bytes]] = []
    monkeypatch.setattr(s.client, "send_file_download", lambda name, data, **kw: sent.append((name, data)))
    fire(s, s.panel.export_plan)
    assert len(sent) == 1 and sent[0][0].endswith(".plan.json")
    doc: dict[str, Any] = json.loads(sent[0][1])
    return doc


def test_export_after_the_analysis_carries_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """ex1-pinch: the bracket, band and limiting disturbance the panel computed are in the exported plan."""
    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        wait_until(lambda: s.analysis.state.view().bracket is not None, 120, "the bracket computed")
        view = s.analysis.state.view()
        assert view.plan is on_screen(s).plan and view.cheap is not None and view.bracket is not None
        doc = _exported(s, monkeypatch)
    validate(doc, "plan")
    best = doc["best"]
    assert best["stability_bracket"] == pytest.approx([view.bracket.lower, view.bracket.upper], rel=1e-12)
    assert best["stability_bracket_directions"] == view.bracket.directions
    assert best["stability_bracket_status"] == view.bracket.status.value
    assert view.cheap.limiting is not None and view.cheap.band is not None
    np.testing.assert_allclose(best["limiting_disturbance"], view.cheap.limiting, rtol=1e-12)
    assert best["band_fraction"] == view.cheap.band_fraction
    assert best["f_com_band"][1] is None and best["f_com_band"][0] == pytest.approx(view.cheap.band[0], rel=1e-12)
    # the same numbers as `graspless solve --analyse` writes (the solver's own analysis of the plan)
    direct = solver.plan(solver.load_scenario(PINCH), analyse=True).to_dict()["best"]
    assert best["f_com_band"][0] == pytest.approx(direct["f_com_band"][0], rel=1e-9)
    np.testing.assert_allclose(best["limiting_disturbance"], direct["limiting_disturbance"], rtol=1e-6, atol=1e-9)
    assert doc["solver"]["analysis_seconds"] >= 0.0


def test_export_without_an_analysis_has_none() -> None:
    """Nothing computed yet (a drag skipped the cheap parts, no bracket): no analysis keys."""
    good = _solved("ex1-pinch")
    a = AnalysisState()
    a.last_cheap_seconds = 1e9  # too slow for a drag update: left for after it
    a.on_solved(good.plan, dragging=True)
    assert a.view().cheap is None and a.view().bracket is None
    assert a.plan_analysis(good.plan) is None
    doc = json.loads(plan_file(good, a.plan_analysis(good.plan))[1])
    validate(doc, "plan")
    assert not any(k in doc["best"] for k in ANALYSIS_KEYS)
    assert "analysis_seconds" not in doc["solver"]
    assert not any("witness" in c for c in doc["combinations"])


def test_a_stale_analysis_is_not_exported() -> None:
    """The analysis of the previous plan (another scenario, or the same one solved again) is never written."""
    old, new = _solved("ex1-pinch"), _solved("ex1-pinch")
    a = AnalysisState()
    a.on_solved(old.plan, dragging=False)
    assert a.complete(old.plan) is not None
    assert a.plan_analysis(old.plan) is not None  # the plan it belongs to gets it ...
    assert a.plan_analysis(new.plan) is None  # ... an equal plan solved again does not
    doc = json.loads(plan_file(new, a.plan_analysis(new.plan))[1])
    assert not any(k in doc["best"] for k in ANALYSIS_KEYS)
    other = _solved("ex2-pinch")
    assert a.plan_analysis(other.plan) is None
    # once the new plan is on screen, the old answers are dropped
    a.on_solved(new.plan, dragging=False)
    assert a.plan_analysis(old.plan) is None


def test_export_after_a_new_plan_has_only_its_analysis(monkeypatch: pytest.MonkeyPatch) -> None:
    """The bracket of the plan before an edit is not exported with the new plan while its own is computing."""
    import threading

    from app.web.request import Request

    with running_planner(PINCH) as planner:
        _, (s,) = connect(planner, 1)
        wait_until(lambda: s.analysis.state.view().bracket is not None, 120, "the bracket computed")
        old = s.analysis.state.view()
        gate = threading.Event()
        planner.analysis_executor.submit(gate.wait, 60)  # the new plan's bracket waits behind this
        try:
            s.state.move_finger(1, np.array([0.3, -1.0, 0.1]))
            s.request(Request("edit"))
            assert s.wait_idle(120)
            view = s.analysis.state.view()
            assert view.plan is on_screen(s).plan and view.plan is not old.plan
            assert view.bracket is None and view.pending  # the new plan's bracket: not yet
            doc = _exported(s, monkeypatch)
        finally:
            gate.set()
    validate(doc, "plan")
    assert doc["scenario"]["fingers"][1]["point"] == [0.3, -1.0, 0.1]
    assert "stability_bracket" not in doc["best"]  # the old plan's bracket is not this plan's
    assert view.cheap is not None and view.cheap.band is not None  # the cheap parts came with the solve ...
    got = doc["best"]["f_com_band"]
    assert [b is None for b in got] == [b is None for b in view.cheap.band]  # ... and are its own
    for g, b in zip(got, view.cheap.band, strict=True):
        assert b is None or g == pytest.approx(list(b), rel=1e-12)
