"""Solve a scenario and read its plan: which finger is force-controlled, its command, and the stability z.

    python examples/solve_a_scenario.py [OUT_DIR]

The paper's Example 1 pinch: two fingers squeeze a cuboid that slides along
the floor.  The plan is written to OUT_DIR/ex1-pinch.plan.json (OUT_DIR: the
argument, else $GRASPLESS_EXAMPLES_OUT, else a new temporary folder).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import solver


def output_folder() -> Path:
    """Where this example writes: the first argument, else $GRASPLESS_EXAMPLES_OUT, else a temporary folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRASPLESS_EXAMPLES_OUT")
    folder = Path(given) if given else Path(tempfile.mkdtemp(prefix="graspless-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def main() -> None:
    """Solve the pinch, print its plan, check it against the paper and write the plan file."""
    # A preset by name works from any folder and from an installed wheel; a path or a dict works too.
    scenario = solver.load_scenario(solver.preset("ex1-pinch"))
    plan = solver.plan(scenario)

    print(f"{scenario.name}: {plan.status.value}, stability z = {plan.best.stability:.4f}")
    for finger, (mode, f_com) in enumerate(zip(plan.best.modes, plan.best.f_com, strict=True)):
        command = "-" if f_com is None else f"{f_com:.3f} N"
        print(f"  finger {finger}: {mode.value:<8} f_com {command}")

    # Every combination of modes, with problem (8)'s verdict and problem (5)'s z.
    for c in plan.combinations:
        modes = "/".join(m.value for m in c.modes)
        z = "-" if c.stability is None else f"{c.stability:.3f}"
        note = "  (pruned by monotonicity)" if c.pruned else ""
        print(f"  #{c.index} {modes:<18} internal force: {'yes' if c.internal_force else 'no ':<4} z {z}{note}")

    # The paper's table: F P (or P F), f_com 6.5 N, z 2.4.
    assert plan.status is solver.PlanStatus.STABLE
    assert [m.value for m in plan.best.modes] == ["force", "position"]
    f_com, stability = plan.best.f_com[0], plan.best.stability
    assert f_com is not None and stability is not None  # (None: a position finger's command, no stable z)
    assert abs(f_com - 6.480) < 1e-3 and abs(stability - 2.372) < 1e-3

    # The plan file (graspless-plan/1) a controller reads; solver.read_plan checks and reads it back,
    # and the scenario it carries re-plans to the same answer.
    out = output_folder() / "ex1-pinch.plan.json"
    out.write_text(json.dumps(plan.to_dict(), indent=1) + "\n")
    back = solver.read_plan(out)
    assert [m.value for m in back.best.modes] == ["force", "position"]
    assert solver.plan(back.scenario).best.stability == plan.best.stability
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
