"""The Task tab's timeline and frames (``solver.task.plot.timeline``, ``app.web.task_player.frames_of``):
every step shaded and named in order, regrasps among them, each mode switch crossed where it happens."""

from __future__ import annotations

from app.web.task_player import frame_html, frames_of
from solver.task import plot
from tests.task_cases import planned


def test_the_timeline_marks_every_step_regrasps_and_switches() -> None:
    m = planned("ex2-regrasp")  # the fingers start at the paper's pinch: regrasps first
    assert m.planned and m.totals is not None and m.totals.regrasps > 0
    fig = plot.timeline(m)
    names = [a.text for a in fig.layout.annotations]
    assert names == [f"{n + 1} {st.kind}" for n, st in enumerate(m.steps)]
    assert "regrasp" in {st.kind for st in m.steps}
    # the shaded spans cover the samples in order, one per step
    spans = [(s.x0, s.x1) for s in fig.layout.shapes]
    starts = [sum(len(st.samples) for st in m.steps[:n]) for n in range(len(m.steps))]
    assert [round(x0 + 0.45) for x0, _ in spans] == starts
    frames = frames_of(m)
    assert len(frames) == len(m.samples()) == round(spans[-1][1] - 0.45) + 1
    switched = [k for k, f in enumerate(frames) if f.switched]
    marks = [tr for tr in fig.data if tr.name == "mode switch"]
    if switched:
        assert list(marks[0].x) == switched and len(switched) <= m.totals.switches
    else:
        assert not marks and m.totals.switches == 0
    # a regrasp's frame names the lifted finger and its faces
    k = next(k for k, f in enumerate(frames) if f.kind == "regrasp")
    d = frames[k].detail
    assert f"F{d['finger']} lifted from face {d['from_face']} to face {d['to_face']}" in frame_html(
        frames, k, len(m.steps)
    )
