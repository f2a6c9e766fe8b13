"""Reading a plan in a real headless Chromium: the band and bracket texts, the highlight, the objective menu.

The pinch example (Example 1): the page must show finger 0's command with its band,
"6.48 N (6.03-6.83)", the bracket "z = 2.372 (true 3.03-3.03)" (after the background
bracket) with a tooltip saying what z is; choosing "#0 PP" in "Highlight combination"
turns the squeezing fingers 0 and 1 yellow (scene nodes on the server, text on the page);
"min force at z ≥ Z" re-plans with the least total force at z >= 1.  A screenshot of the
highlighted pinch is saved in tests/artifacts/analysis.png (docs/analysis.png is one of them).
"""

from __future__ import annotations

from typing import Any

import solver
from tests.browser.conftest import ARTIFACTS
from tests.browser.pages import frames, hide_software_toast, wait_text
from tests.helpers import ROOT, wait_until

SCEN = ROOT / "assets" / "scenarios" / "ex1-pinch.json"
#: Generous: on a loaded machine the software-rendered page may answer only every few seconds.
TIMEOUT = 180.0


def test_reading_a_plan_in_a_real_browser(serve: Any, open_planner: Any) -> None:
    direct = solver.plan(solver.load_scenario(SCEN), analyse=True)
    assert direct.analysis is not None and direct.analysis.f_com_band is not None
    lo, hi = direct.analysis.f_com_band[0]  # type: ignore[misc]
    band = f"{direct.best.f_com[0]:.3g} N ({lo:.3g}-{hi:.3g})"
    assert band == "6.48 N (6.03-6.83)"
    planner = serve(SCEN)
    page, session = open_planner(planner)
    page.wait_for_selector('[data-testid="bracket"]', state="attached")
    assert session.wait_idle(TIMEOUT) and session.analysis.wait_idle(TIMEOUT)

    # 1. the band and the bracket, read off the page
    assert wait_text(page, "band-0", band) == band
    assert wait_text(page, "fcom-band-0", "(") == f"({lo:.3g}-{hi:.3g})"  # in the Plan table too
    shown = wait_text(page, "bracket", "(true ")
    br = direct.analysis.bracket
    assert br is not None
    assert shown == f"z = 2.372 (true {br.lower:.3g}-{br.upper:.3g})" == "z = 2.372 (true 3.03-3.03)"
    tip = page.locator('[data-testid="bracket"]').get_attribute("title") or ""
    assert tip.startswith("z is the stability of eq. (9)") and "disturbance" in tip
    print(f"\npage: band {band!r}, bracket {shown!r}")

    # 2. highlight the combination with internal force (#0: both fingers position-controlled)
    menu = session.analysis.panel.highlight
    page.locator(f'[id="{menu._impl.uuid}"]').click()
    page.get_by_role("option", name="#0 PP").click()
    squeeze = wait_text(page, "witness", "#0 squeezes")
    assert squeeze == "#0 squeezes: environment contacts none; fingers 0, 1 (yellow)"
    want = {"/object/analysis/witness/fingers/0", "/object/analysis/witness/fingers/1"}
    wait_until(lambda: want <= set(session.analysis.layer.nodes), TIMEOUT, "the squeezing fingers drawn")
    assert session.analysis.state.highlight == 0

    # 3. the picture for the README: the pinch with its band, limiting disturbance and squeeze
    page.mouse.move(700, 880)  # no tooltip in the picture
    hide_software_toast(page)
    frames(page, 3)  # the highlight is drawn
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "analysis.png"))  # docs/analysis.png is a chosen copy of it

    # 4. min force at z >= Z (Z = 1 from the slider's initial value), chosen in the Objective menu, which shows it
    goal = session.analysis.panel.goal
    box = page.locator(f'[id="{goal._impl.uuid}"]')
    assert box.input_value() == "max stability"
    box.click()
    page.get_by_role("option", name="min force at z ≥ Z").click()
    objective = wait_text(page, "objective", "least total force")
    least = solver.plan(solver.load_scenario(SCEN), objective="min-force", min_stability=1.0)
    total = sum(f for f in least.best.f_com if f is not None)
    assert objective == f"objective: least total force at z ≥ 1, total {total:.3g} N"
    assert session.wait_idle(TIMEOUT)
    good = session.state.good
    assert good is not None and good.plan.objective.kind == "min-force"
    assert wait_text(page, "bracket", "z = 1 ").startswith("z = 1 ")
    assert box.input_value() == "min force at z ≥ Z"  # the menu shows the objective in force
    print(f"page: {objective!r}")
