"""Errors never stop the planner: hostile input to every callback of a browser's session.

Hypothesis drives one ``ClientSession`` (a fake websocket browser, ``tests/viser_client.py``) with
short sequences of hostile actions, each fired exactly as viser delivers it (``app_harness.fire``, and
drag events on the server's event loop): malformed uploads (random bytes, JSON over the size limit,
JSON that is not a scenario, scenarios with broken fields or mesh paths, broken meshes), out-of-range
inputs (NaN, infinities, negative sizes, 0 or 100 fingers through the add/remove buttons, absurd mu,
f_max, cone edges, menu values that are not options), drags with NaN, far-away or missing pointers
and cameras.  After every action:

- no exception escapes a callback, nothing is logged as an error, and no notification reports an
  internal error ("Something went wrong", "Drag failed", "Display error", "internal error");
- the state is consistent (nothing left unsolved) and the plan on screen is ``solver.plan`` of the
  scenario on screen; a rejected action leaves the last good state on screen, panel inputs included;
- the server keeps answering (event loop round trip; at the end a new browser gets its plan).
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from viser._gui_handles import UploadedFile

import solver
from app.state.scenario_edits import MAX_FINGERS, MIN_FINGERS
from app.state.uploads import MAX_UPLOAD_BYTES
from app.web.plan_html import fmt_z
from app.web.server import ClientSession, Planner
from tests.app_harness import (
    PINCH,
    SCEN,
    choose_preset,
    connect,
    drag_event,
    equal_plan,
    fire,
    loop_roundtrip,
    on_screen,
    stability_on_page,
)
from tests.helpers import LONG_TESTS, wait_until
from tests.viser_client import ViserWsClient

#: How long a planner may take to settle before the test fails (it bounds a failing test only: generous,
#: since the machine may be busy with other work).
WAIT = 120.0

#: 60 examples of 1-3 actions (about 130 callbacks, every kind of action among them); 200 with
#: GRASPLESS_LONG_TESTS=1; FUZZ_EXAMPLES=N FUZZ_RANDOM=1 for a longer, random run.
FUZZ = settings(
    max_examples=int(os.environ.get("FUZZ_EXAMPLES", "200" if LONG_TESTS else "60")),
    deadline=None,
    derandomize=not os.environ.get("FUZZ_RANDOM"),
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
)

INTERNAL = ("Something went wrong", "Drag failed", "Display error")
ERROR_TITLES = ("Cannot apply this change", "Scenario rejected", "Cannot move the finger", "Upload refused")

# ---------------------------------------------------------------- hostile values

EXTREMES = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    -1.0,
    5e-324,
    1e-300,
    1e-9,
    1e9,
    1e300,
    -1e300,
    1.7e308,
    0.2,
    1.0,
    10.0,
    2.0,
    100.0,
]
hostile_float = st.one_of(
    st.sampled_from(EXTREMES), st.floats(allow_nan=True, allow_infinity=True), st.floats(-5.0, 5.0)
)
NUMBERS = ["mass", "pyramid_height", "env_mu", "finger_mu", "f_max", "gravity", "tilt_angle"]
VECTORS = {
    "box": 3,
    "pyramid_base": 2,
    "tilt_axis": 3,
    "slide": 3,
    "linear": 3,
    "angular": 3,
    "about": 3,
    "finger_point": 3,
}
DROPDOWNS = ["preset", "shape", "motion", "edge", "sense", "finger"]
text = st.one_of(
    st.text(max_size=30),
    st.sampled_from(
        ["", "-1", "0", "1", "7", "8", "99", "1e9", "nan", "mesh", "box", "pyramid", "ex1-push", "../../etc", "٣"]
    ),
)


def _json_values() -> st.SearchStrategy[Any]:
    leaf = st.one_of(
        st.none(), st.booleans(), st.integers(-(10**30), 10**30), st.floats(allow_nan=False), st.text(max_size=8)
    )
    return st.recursive(
        leaf,
        lambda c: st.one_of(st.lists(c, max_size=4), st.dictionaries(st.text(max_size=8), c, max_size=4)),
        max_leaves=20,
    )


PINCH_DATA = json.loads(PINCH.read_text())
KEYS = [
    ("object", "mass"),
    ("object", "shape"),
    ("object", "shape", "box"),
    ("fingers",),
    ("fingers", 0, "point"),
    ("fingers", 1, "normal"),
    ("environment",),
    ("environment", "floor", "mu"),
    ("motion", "linear"),
    ("gravity",),
    ("model", "cone_edges"),
    ("finger_defaults", "f_max"),
    ("pose", "rotation", "angle_deg"),
    ("format",),
    ("external_wrench",),
]
BAD_MESH_PATHS = [
    "/etc/passwd",
    "../../../../etc/hostname",
    "..\\..\\x.stl",
    "C:/x.stl",
    "meshes/../meshes/wedge.stl",
    "scenarios/ex1-pinch.json",
    "nope.stl",
    "",
    "x\x00.stl",
    "a" * 300 + ".stl",
    "meshes/wedge.stl",
]
HUGE_JSON = b'{"format": "graspless-scenario/1", "pad": "' + b"a" * MAX_UPLOAD_BYTES + b'"}'


def _mutated(path: tuple[Any, ...], value: Any) -> bytes:
    d = json.loads(json.dumps(PINCH_DATA))
    node = d
    for k in path[:-1]:
        if isinstance(node, dict):
            node = node.setdefault(k, {})
        elif isinstance(node, list) and isinstance(k, int) and k < len(node):
            node = node[k]
        else:
            break
    if isinstance(node, dict):
        node[path[-1]] = value
    return json.dumps(d, allow_nan=True).encode()


def _mesh_scenario(rel: str) -> bytes:
    d = json.loads((SCEN / "mesh-wedge.json").read_text())
    d["object"]["shape"] = {"mesh": rel}
    return json.dumps(d).encode()


def _mesh_bytes(kind: str) -> bytes:
    import io

    m = trimesh.creation.box(extents=[2.0, 2.0, 1.0])
    if kind == "open":
        m.faces = m.faces[:-2]
    buf = io.BytesIO()
    m.export(buf, file_type="stl")
    return buf.getvalue()


scenario_bytes = st.one_of(
    st.binary(max_size=200),
    st.just(HUGE_JSON),
    _json_values().map(lambda v: json.dumps(v).encode()),
    st.builds(_mutated, st.sampled_from(KEYS), _json_values() | hostile_float),
    st.sampled_from(BAD_MESH_PATHS).map(_mesh_scenario),
    st.sampled_from(sorted(SCEN.glob("*.json"))).map(lambda p: p.read_bytes()),
    st.just(b"\xef\xbb\xbf{}"),
    st.just(b"[" * 100_000),
    st.just(b'{"format": "graspless-plan/1", "scenario": 5}'),
)
mesh_upload = st.tuples(
    st.sampled_from(["part.stl", "part.obj", "part.ply", "part.txt", "part", ".stl", "a" * 300 + ".stl"]),
    st.one_of(
        st.binary(max_size=300),
        st.just(b"\0" * (MAX_UPLOAD_BYTES + 1)),
        st.just(_mesh_bytes("box")),
        st.just(_mesh_bytes("open")),
        st.just(b"solid x\nfacet normal 0 0 1\nendsolid x\n"),
    ),
)
pointer = st.one_of(
    st.tuples(st.just("surface"), st.floats(-0.95, 0.95), st.floats(-0.95, 0.95)),  # on the top face
    st.tuples(st.just("raw"), st.tuples(hostile_float, hostile_float, hostile_float)),
)
drag = st.tuples(
    st.integers(-2, 9),
    st.lists(pointer, min_size=0, max_size=4),
    st.booleans(),
    st.none() | st.tuples(hostile_float, hostile_float, hostile_float),
)

action = st.one_of(
    st.tuples(st.just("number"), st.sampled_from(NUMBERS), hostile_float),
    st.sampled_from(list(VECTORS)).flatmap(
        lambda k: st.tuples(st.just("vector"), st.just(k), st.tuples(*[hostile_float] * VECTORS[k]))
    ),
    st.tuples(
        st.just("cone_edges"), st.one_of(st.integers(-(2**70), 2**70), st.sampled_from([0, 1, 2, 3, 24, 128, 129]))
    ),
    st.tuples(st.just("dropdown"), st.sampled_from(DROPDOWNS), text),
    st.tuples(st.just("button"), st.sampled_from(["add_finger", "remove_finger"]), st.integers(1, 100)),
    st.tuples(st.just("button"), st.sampled_from(["export_plan", "save_scenario", "reset_view"]), st.just(1)),
    st.tuples(st.just("upload_scenario"), scenario_bytes),
    st.tuples(st.just("upload_mesh"), mesh_upload),
    st.tuples(st.just("drag"), drag),
)


# ---------------------------------------------------------------- the session under fire


class Errors(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@pytest.fixture(scope="module")
def rig() -> Any:
    planner = Planner(PINCH, port=0)
    errors = Errors()
    logging.getLogger("app").addHandler(errors)
    try:
        (client,), (session,) = connect(planner)
        yield SimpleNamespace(
            planner=planner, client=client, s=session, errors=errors, counts={}, t0=time.perf_counter()
        )
        client.close()
    finally:
        logging.getLogger("app").removeHandler(errors)
        planner.stop()


def _do(rig: Any, act: tuple[Any, ...]) -> None:
    s: ClientSession = rig.s
    p = s.panel
    kind = act[0]
    rig.counts[kind] = rig.counts.get(kind, 0) + 1
    if kind == "number":
        fire(s, getattr(p, act[1]), float(act[2]))
    elif kind == "vector":
        fire(s, getattr(p, act[1]), tuple(float(v) for v in act[2]))
    elif kind == "cone_edges":
        fire(s, p.cone_edges, int(act[1]))
    elif kind == "dropdown":
        fire(s, getattr(p, act[1]), str(act[2]))
    elif kind == "button":
        for _ in range(act[2]):
            fire(s, getattr(p, act[1]))
    elif kind == "upload_scenario":
        fire(s, p.upload_scenario, UploadedFile("fuzz.json", act[1]))
    elif kind == "upload_mesh":
        fire(s, p.upload_mesh, UploadedFile(act[1][0], act[1][1]))
    elif kind == "drag":
        i, pointers, end, camera = act[1]
        good = on_screen(s)
        assert good is not None
        client: Any = s.client
        if camera is not None:  # a hostile camera reported by the browser
            client = SimpleNamespace(camera=SimpleNamespace(position=camera))
        events = [("start", pointers[0] if pointers else ("surface", 0.0, 0.0))] + [("update", q) for q in pointers]
        if end:
            events.append(("end", pointers[-1] if pointers else ("raw", (math.nan,) * 3)))
        handler = s.drag.callback(i)
        for phase, q in events:
            pt: Any = good.pose.to_world(np.array([q[1], q[2], 0.5])) if q[0] == "surface" else q[1]
            ev = drag_event(s, phase, (0.0, 0.0, 0.0))
            ev.end_position = ev.start_position = tuple(pt)
            ev.client = client
            import asyncio

            asyncio.run_coroutine_threadsafe(handler(ev), rig.planner.server._event_loop).result(10)
    else:
        raise AssertionError(kind)


def _must_be_refused(act: tuple[Any, ...], before: dict[str, Any]) -> bool:
    """Whether ``act`` is certainly invalid, so that it must end in an error notification."""
    kind = act[0]
    if kind in ("number", "vector"):
        vals = [act[2]] if kind == "number" else list(act[2])
        return any(not (math.isfinite(v) and abs(v) <= 1e15) for v in vals)
    if kind == "cone_edges":
        return not 3 <= act[1] <= 128
    if kind == "dropdown":
        return act[2] not in before["options"]
    if kind == "button" and act[1] == "add_finger":
        return before["n"] + act[2] > MAX_FINGERS
    if kind == "button" and act[1] == "remove_finger":
        return before["n"] - act[2] < MIN_FINGERS
    return False


def _check(rig: Any, act: tuple[Any, ...], good_before: Any, notes_before: int, before: dict[str, Any]) -> None:
    s: ClientSession = rig.s
    assert s.wait_idle(WAIT), f"still solving after {act[0]}"
    st_ = s.state
    new_notes = s.notifications[notes_before:]
    assert not rig.errors.records, [
        (r.getMessage(), logging.Formatter().formatException(r.exc_info)) for r in rig.errors.records if r.exc_info
    ]
    for title, body in new_notes:
        assert title not in INTERNAL and "internal error" not in body, (act[0], title, body)
    good = st_.good
    assert good is not None
    with st_.lock:
        assert st_.version == st_.good_version, f"an edit was left unsolved after {act[0]}"
        assert st_.data == good.data
    errors = [t for t, _ in new_notes if t in ERROR_TITLES]
    single = not (act[0] == "button" and act[2] > 1) and act[0] != "drag"
    if errors and single:
        assert good is good_before, f"{act[0]} was rejected ({errors}) but the state changed"
    if _must_be_refused(act, before):
        assert errors, f"{act} was not refused: {new_notes}"
    if act[0].startswith("upload"):
        assert good is not good_before or errors, f"an upload was neither taken nor refused: {new_notes}"
    # the plan on screen is the solver's plan of the scenario on screen
    direct = solver.plan(solver.load_scenario(good.data, base_dir=good.base_dir))
    equal_plan(good.plan, direct)
    assert stability_on_page(s.panel.results.content) == fmt_z(good.plan.best.stability)
    # the panel's inputs show the good scenario (a rejected value does not stay in them)
    sc = good.scenario
    assert s.panel.mass.value == float(sc.body.mass)
    assert s.panel.gravity.value == float(sc.gravity)
    assert s.panel.cone_edges.value == int(sc.model.cone_edges)
    assert MIN_FINGERS <= sc.n <= MAX_FINGERS or act[0] == "upload_scenario" or sc.n == good_before.scenario.n


@pytest.mark.filterwarnings("error::RuntimeWarning:app")  # the app's own numpy code must not overflow or NaN
@FUZZ
@given(actions=st.lists(action, min_size=1, max_size=3))
def test_hostile_input_ends_in_a_notification_and_the_last_good_state(rig, actions):
    s: ClientSession = rig.s
    rig.errors.records.clear()
    choose_preset(s, "ex1-pinch")  # each example starts from the pinch example
    assert s.wait_idle(WAIT)
    s.ui.selected = 0
    for act in actions:
        s.notifier.forget_last()  # count every notification (the session drops repeats within 4 s)
        good_before, notes_before = s.state.good, len(s.notifications)
        before = {
            "n": len(s.state.data["fingers"]),
            "options": tuple(getattr(s.panel, act[1]).options) if act[0] == "dropdown" else (),
        }
        _do(rig, act)
        _check(rig, act, good_before, notes_before, before)
    print(f"event loop round trip after the fuzzing: {loop_roundtrip(rig.planner) * 1e3:.1f} ms")  # answers


def test_the_server_still_answers_after_the_fuzzing(rig):
    """Runs after the fuzz test (same module fixture): the fuzzed browser and a new one are served."""
    s = rig.s
    print(
        f"\nfuzzed actions: {dict(sorted(rig.counts.items()))}; {len(s.notifications)} notifications, "
        f"{s.ignored_drags} drag events ignored, {s.worker.ran} solves; "
        f"{time.perf_counter() - rig.t0:.1f} s"
    )
    assert rig.client.error is None
    if rig.counts:  # the fuzzing ran (not deselected): every kind of action was among it
        kinds = {"number", "vector", "cone_edges", "dropdown", "button", "upload_scenario", "upload_mesh", "drag"}
        assert set(rig.counts) == kinds, rig.counts
    choose_preset(s, "ex1-push")
    assert s.wait_idle(WAIT)
    equal_plan(on_screen(s).plan, solver.plan(solver.load_scenario(SCEN / "ex1-push.json")))
    t = time.perf_counter()
    fresh = ViserWsClient(rig.planner.port)
    try:
        (new,) = (x for x in rig.planner.wait_for_session(2, 60) if x is not s)
        wait_until(lambda: new.state.good is not None, 60, "the new browser's first plan")
        uuid = new.panel.results._impl.uuid
        want = fmt_z(solver.plan(solver.load_scenario(PINCH)).best.stability)
        assert fresh.wait_for(lambda: stability_on_page(fresh.content(uuid)) == want, 20)
        print(
            f"a new browser got its plan {time.perf_counter() - t:.2f} s after connecting; event loop round "
            f"trip {loop_roundtrip(rig.planner) * 1e3:.2f} ms"
        )
    finally:
        fresh.close()


def test_hostile_wire_messages_do_not_stop_the_server():
    """What a hostile client can put on the websocket itself: garbage frames, NaN cameras, values of the
    wrong type, unknown elements.  Its own connection may be dropped; everybody else is served."""
    from viser import _messages as M

    errors = Errors()
    logging.getLogger("app").addHandler(errors)
    planner = Planner(PINCH, port=0)
    try:
        clients, sessions = connect(planner, 3)
        (good_c, evil_c, garbage_c), (good_s, evil_s, garbage_s) = clients, sessions
        # 1. garbage frames: viser cannot decode them and closes that connection; its session goes
        garbage_c.send_raw(b"\x00\x01not msgpack at all")
        assert good_c.wait_for(lambda: garbage_s.closed and not garbage_s.upload_dir.exists(), 10)
        # 2. a NaN camera, then drags: ignored (no hit), nothing solved, nothing logged
        evil_c.send(
            M.ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0),
                position=(math.nan, 0.0, math.inf),
                fov=0.8,
                near=0.01,
                far=100.0,
                image_height=600,
                image_width=800,
                look_at=(0.0, 0.0, 0.0),
                up_direction=(0.0, 0.0, 1.0),
            )
        )
        name, owner = "/object/fingers/0/sphere", str(evil_s.client.client_id)
        before = on_screen(evil_s)
        for phase in ("start", "update", "update", "end"):
            evil_c.drag(name, phase, (0.0, 0.0, 1.0), owner)
        assert evil_c.wait_for(lambda: evil_s.ignored_drags >= 3, 10)
        assert evil_s.wait_idle(WAIT) and on_screen(evil_s).scenario.fingers[0].point.tolist() == [0.0, 1.0, 0.0]
        assert on_screen(evil_s).plan.best.stability == pytest.approx(before.plan.best.stability, rel=1e-9)
        # 3. GUI values of the wrong type and NaN (the planner's guard drops them before viser casts them),
        #    an element that does not exist, a drag on a node that does not exist
        mass = evil_s.panel.mass._impl.uuid
        evil_c.gui_update(mass, value="heavy")
        evil_c.gui_update(mass, value=[1, 2, 3])
        evil_c.gui_update(mass, value=math.nan)
        evil_c.gui_update("no-such-element", value=1.0)
        evil_c.drag("/object/fingers/42/sphere", "update", (0.0, 0.0, 1.0), owner)
        evil_c.gui_update(evil_s.panel.finger._impl.uuid, value="-1")
        refused = "Cannot apply this change"
        assert evil_c.wait_for(
            lambda: sum(t == refused for t, _ in evil_c.notifications) >= 1 and evil_s.guard.refused_gui_updates == 3,
            10,
        ), (evil_c.notifications, evil_s.notifications, evil_s.guard.refused_gui_updates)
        assert evil_s.wait_idle(WAIT) and on_screen(evil_s).scenario.body.mass == 1.0
        # 4. and the good browser is served promptly throughout
        good = on_screen(good_s)
        p = np.array([0.2, 0.6, 0.5])
        t = time.perf_counter()
        good_c.drag(name, "start", good.pose.to_world(p), str(good_s.client.client_id))
        good_c.drag(name, "end", good.pose.to_world(p), str(good_s.client.client_id))
        assert good_c.wait_for(
            lambda: on_screen(good_s).scenario.fingers[0].point.tolist() == p.tolist() and not good_s.worker.busy(), 10
        )
        print(
            f"\nafter the hostile messages, a drag of another browser answered in "
            f"{(time.perf_counter() - t) * 1e3:.0f} ms; notifications to the hostile one: "
            f"{[t for t, _ in evil_c.notifications]}"
        )
        assert not errors.records, [r.getMessage() for r in errors.records]
        for c in clients:
            c.close()
    finally:
        logging.getLogger("app").removeHandler(errors)
        planner.stop()
