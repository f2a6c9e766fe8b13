"""Uploads are confined: size limits before parsing, mesh paths only into assets/ or the browser's own
upload folder, upload folders deleted when the browser leaves and when the server stops.

No browser: the state layer directly, and the ``ClientSession`` of fake websocket browsers
(``tests/viser_client.py``) whose callbacks are fired as viser fires them.  Every path case is
watched with a Python audit hook on ``open``: no file outside the allowed folders is ever opened.
"""

from __future__ import annotations

import copy
import functools
import io
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import trimesh
from viser import _messages as M
from viser._gui_handles import UploadedFile

import solver
from app.state import files as app_files
from app.state.planner_state import PlannerState
from app.state.scenario_edits import MAX_FINGERS
from app.state.uploads import MAX_UPLOAD_BYTES, MAX_UPLOAD_FILES
from app.web.uploads import MAX_ACTIVE_UPLOADS
from solver import ScenarioError
from solver.io.scenario import ASSETS_DIR, MAX_FILE_BYTES
from tests.app_harness import PINCH, ROOT, SCEN, connect, equal_plan, fire, running_planner
from tests.helpers import wait_until

WEDGE = ROOT / "assets" / "meshes" / "wedge.stl"

# ---- every file opened while a case runs (sys.addaudithook cannot be removed: it is idle outside `watch`)

_OPENED: list[str] | None = None


def _shows_mesh(session: Any) -> bool:
    """The session's plan on screen is of an uploaded mesh."""
    good = session.state.good
    return good is not None and "mesh" in good.data["object"]["shape"]


def _audit(event: str, args: tuple[Any, ...]) -> None:
    if _OPENED is not None and event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        _OPENED.append(os.path.realpath(os.fsdecode(args[0])))


sys.addaudithook(_audit)


class watch:
    """``with watch() as opened:`` -- the real paths of every file opened inside."""

    def __enter__(self) -> list[str]:
        global _OPENED
        _OPENED = []
        return _OPENED

    def __exit__(self, *exc: object) -> None:
        global _OPENED
        _OPENED = None


def wedge_data(mesh: Any) -> dict[str, Any]:
    d = json.loads((SCEN / "mesh-wedge.json").read_text())
    d["object"]["shape"] = {"mesh": mesh}
    return d


def solved_state(tmp_path: Path) -> PlannerState:
    up = tmp_path / "planner" / "client-A"
    up.mkdir(parents=True)
    st = PlannerState.from_file(PINCH, upload_dir=up)
    st.solve_now()
    return st


# ---------------------------------------------------------------- sizes


def test_the_upload_limit_is_one_constant_within_the_solvers():
    assert 0 < MAX_UPLOAD_BYTES <= MAX_FILE_BYTES
    print(
        f"\nMAX_UPLOAD_BYTES = {MAX_UPLOAD_BYTES} ({MAX_UPLOAD_BYTES / 2**20:g} MiB); "
        f"solver MAX_FILE_BYTES = {MAX_FILE_BYTES}"
    )


def test_an_oversized_scenario_is_refused_before_parsing(tmp_path, monkeypatch):
    st = solved_state(tmp_path)
    before = st.snapshot()

    def no_parse(*a: Any, **k: Any) -> Any:
        raise AssertionError("parsed an oversized upload")

    monkeypatch.setattr(app_files, "parse_scenario_json", no_parse)
    big = b'{"format": "graspless-scenario/1", "pad": "' + b"x" * MAX_UPLOAD_BYTES + b'"}'
    t = time.perf_counter()
    with pytest.raises(ScenarioError) as exc:
        st.upload_scenario("huge.json", big)
    dt = time.perf_counter() - t
    assert exc.value.key == "file" and "MAX_UPLOAD_BYTES" in exc.value.reason
    assert st.snapshot() == before
    print(f"\n{len(big)} bytes refused in {dt * 1e3:.2f} ms: {exc.value}")


def test_an_oversized_mesh_is_refused_before_parsing(tmp_path, monkeypatch):
    st = solved_state(tmp_path)
    monkeypatch.setattr(app_files, "load_mesh_bytes", lambda *a, **k: (_ for _ in ()).throw(AssertionError()))
    with pytest.raises(ScenarioError) as exc:
        st.upload_mesh("big.stl", b"\0" * (MAX_UPLOAD_BYTES + 1))
    assert exc.value.key == "object.shape.mesh" and "MAX_UPLOAD_BYTES" in exc.value.reason
    assert list(st.uploads.path.iterdir()) == []  # nothing stored


def test_the_session_notifies_the_limit(tmp_path):
    with running_planner() as planner:
        (client,), (s,) = connect(planner)
        good = s.state.good
        fire(s, s.panel.upload_scenario, UploadedFile("huge.json", b" " * (MAX_UPLOAD_BYTES + 1)))
        fire(s, s.panel.upload_mesh, UploadedFile("huge.stl", b" " * (MAX_UPLOAD_BYTES + 1)))
        assert s.wait_idle(60)
        notes = [b for t, b in s.notifications if "MAX_UPLOAD_BYTES" in b]
        assert len(notes) == 2, s.notifications
        assert s.state.good is good
        assert client.wait_for(lambda: sum("MAX_UPLOAD_BYTES" in b for _, b in client.notifications) == 2)
        print(f"\nnotification: {notes[0]}")


def test_a_transfer_announcing_too_many_bytes_is_dropped_as_it_starts():
    """viser buffers uploads in memory with no limit; the planner drops a transfer over the limit at once."""
    with running_planner() as planner:
        (client,), (s,) = connect(planner)
        states = s.client.gui._current_file_upload_states
        uuid = s.panel.upload_mesh._impl.uuid
        # announces 1 GiB, sends 3 parts: refused at the start message, parts ignored
        client.upload(uuid, "huge.stl", b"x" * (3 * 1024), declared_size=2**30, part_size=1024)
        assert client.wait_for(lambda: any(t == "Upload refused" for t, _ in client.notifications))
        # lies: announces 1 KiB in 1000 parts, sends more than the limit
        chunk = b"y" * (512 * 1024)  # the browser's part size (a bigger message is over MAX_WS_MESSAGE_BYTES)
        tid = client.upload(uuid, "liar.stl", b"", declared_size=1024, parts=1000)
        for k in range(MAX_UPLOAD_BYTES // len(chunk) + 2):
            client.send(M.FileTransferPart(source_component_uuid=uuid, transfer_uuid=tid, part_index=k, content=chunk))
        assert client.wait_for(lambda: sum(t == "Upload refused" for t, _ in client.notifications) >= 2)
        assert client.wait_for(lambda: not states)
        # many transfers at once (each buffered until complete): beyond MAX_ACTIVE_UPLOADS they are dropped
        for k in range(MAX_ACTIVE_UPLOADS + 2):
            client.upload(uuid, f"slow{k}.stl", b"", declared_size=2048, parts=2)
        assert client.wait_for(lambda: any("at once" in b for _, b in client.notifications))
        assert client.wait_for(lambda: len(states) == MAX_ACTIVE_UPLOADS)
        states.clear()
        assert s.state.good is not None and "box" in s.state.good.data["object"]["shape"]
        print(f"\nrefused transfers: {[b for t, b in client.notifications if t == 'Upload refused']}")


def test_too_many_fingers_in_an_upload_are_refused(tmp_path):
    st = solved_state(tmp_path)
    d = json.loads(PINCH.read_text())
    d["fingers"] = [{"point": [-0.9 + 0.2 * k, 1.0, 0.0]} for k in range(MAX_FINGERS + 1)]
    with pytest.raises(ScenarioError) as exc:
        st.upload_scenario("many.json", json.dumps(d).encode())
    assert exc.value.key == "fingers" and "MAX_FINGERS" in exc.value.reason


def test_one_upload_at_a_time_per_browser(tmp_path):
    st = solved_state(tmp_path)
    with st.uploads.lock:
        with pytest.raises(ScenarioError, match="still being read"):
            st.upload_scenario("a.json", PINCH.read_bytes())
    st.upload_scenario("a.json", PINCH.read_bytes())


# ---------------------------------------------------------------- mesh paths


@pytest.fixture
def two_browsers(tmp_path: Path) -> Any:
    """Browser A (solved pinch), browser B with an uploaded mesh, and a secret mesh outside both."""
    secret_dir = tmp_path / "secret"
    secret_dir.mkdir()
    secret = secret_dir / "part.stl"
    secret.write_bytes(WEDGE.read_bytes())
    a = solved_state(tmp_path)
    b_dir = tmp_path / "planner" / "client-B"
    b_dir.mkdir()
    b = PlannerState.from_file(PINCH, upload_dir=b_dir)
    b.solve_now()
    b.upload_mesh("other.stl", WEDGE.read_bytes())
    b.solve_now()
    (other,) = list(b_dir.iterdir())
    up = a.uploads.path
    (up / "link.stl").symlink_to(secret)
    (up / "linkdir").symlink_to(secret_dir, target_is_directory=True)
    (up / "loop.stl").symlink_to(up / "loop.stl")
    (up / "rel-link.stl").symlink_to(Path("..") / ".." / "secret" / "part.stl")
    return a, secret, other


def hostile_paths(secret: Path, other: Path) -> list[Any]:
    return [
        str(secret),
        str(other),
        "/etc/hostname",
        "/etc/passwd",
        str(WEDGE),  # absolute, even into assets
        "../../secret/part.stl",
        "sub/../../../secret/part.stl",
        "./../client-B/" + other.name,
        f"../client-B/{other.name}",
        other.name,  # another browser's upload, by escape or by name
        "..\\..\\secret\\part.stl",
        "C:\\secret\\part.stl",
        "c:/secret/part.stl",
        "\\\\host\\share\\part.stl",
        "link.stl",
        "linkdir/part.stl",
        "loop.stl",
        "rel-link.stl",  # symbolic links leading out
        "meshes/../../tests/../assets/meshes/wedge.stl",
        "meshes/../meshes/wedge.stl",  # '..' even if inside
        "scenarios/ex1-pinch.json",
        "../app/server.py",  # not a mesh
        "part.stl\x00.json",
        "",
        "   ",
        "x" * 1000 + ".stl",
        "%2e%2e/secret/part.stl",
        "file:///etc/passwd",
        5,
        None,
        ["meshes/wedge.stl"],
        {"path": "meshes/wedge.stl"},
        True,
    ]


def test_no_uploaded_scenario_reaches_a_file_outside(two_browsers):
    a, secret, other = two_browsers
    forbidden = [os.path.realpath(secret.parent), os.path.realpath(other.parent)]
    good, before = a.good, a.snapshot()
    refused = []
    for rel in hostile_paths(secret, other):
        for as_plan in (False, True):
            d: dict[str, Any] = wedge_data(rel)
            if as_plan:
                d = {"format": solver.PLAN_FORMAT, "scenario": d}
            with watch() as opened, pytest.raises(ScenarioError) as exc:
                a.upload_scenario("evil.json", json.dumps(d).encode())
            assert exc.value.key == "object.shape.mesh", (rel, str(exc.value))
            bad = [p for p in opened if any(p == f or p.startswith(f + os.sep) for f in forbidden)]
            assert not bad, f"{rel!r} opened {bad}"
            assert a.good is good and a.snapshot() == before
            refused.append(f"{str(rel)[:40]!r}: {exc.value.reason[:70]}")
    print("\n" + "\n".join(refused[::2]))


def test_uploaded_scenarios_may_name_assets_and_the_browsers_own_uploads(tmp_path):
    st = solved_state(tmp_path)
    direct = solver.plan(solver.load_scenario(SCEN / "mesh-wedge.json"))
    for rel in ("meshes/wedge.stl", "./meshes/wedge.stl", "meshes//wedge.stl"):
        with watch() as opened:
            st.upload_scenario("wedge.json", json.dumps(wedge_data(rel)).encode())
            solved = st.solve_now()
        equal_plan(solved.plan, direct)
        assert os.path.realpath(WEDGE) in opened
        assert solved.base_dir == ASSETS_DIR
    st.upload_mesh("mine.stl", WEDGE.read_bytes())
    st.solve_now()
    name = st.data["object"]["shape"]["mesh"]
    assert (st.uploads.path / name).is_file()
    st.upload_scenario("again.json", json.dumps(wedge_data(name)).encode())
    equal_plan(st.solve_now().plan, direct)
    # a saved scenario stands alone (mesh inlined) and can be uploaded again
    _, content = st.scenario_file()
    assert "vertices" in json.loads(content)["object"]["shape"]
    st.upload_scenario("saved.json", content)
    equal_plan(st.solve_now().plan, direct)


def test_the_mesh_preset_downloads_inlined_and_uploads_again(tmp_path):
    st = solved_state(tmp_path)
    st.load_preset("mesh-wedge")
    first = st.solve_now()
    _, content = st.scenario_file()
    st.upload_scenario("mesh-wedge.json", content)
    equal_plan(st.solve_now().plan, first.plan)
    _, plan = st.plan_file()
    st.upload_scenario("mesh-wedge.plan.json", plan)
    equal_plan(st.solve_now().plan, first.plan)


def test_old_uploads_are_pruned(tmp_path):
    st = solved_state(tmp_path)
    for k in range(MAX_UPLOAD_FILES + 3):
        m = trimesh.creation.box(extents=[2.0, 2.0, 1.0 + 0.1 * k])
        buf = io.BytesIO()
        m.export(buf, file_type="stl")
        st.upload_mesh(f"box{k}.stl", buf.getvalue())
        st.solve_now()
    files = sorted(p.name for p in st.uploads.path.iterdir())
    assert len(files) <= MAX_UPLOAD_FILES
    assert st.data["object"]["shape"]["mesh"] in files


def test_a_failed_mesh_upload_leaves_no_file(tmp_path):
    st = solved_state(tmp_path)
    open_box = trimesh.creation.box()
    open_box.faces = open_box.faces[:-2]
    buf = io.BytesIO()
    open_box.export(buf, file_type="stl")
    with pytest.raises(ScenarioError):
        st.upload_mesh("open.stl", buf.getvalue())
    assert list(st.uploads.path.iterdir()) == []


# ---------------------------------------------------------------- upload folders' lifetime


def test_upload_folders_go_when_the_browser_leaves_and_when_the_server_stops():
    with running_planner() as planner:
        root = planner.upload_root
        clients, sessions = connect(planner, 3)
        mesh = WEDGE.read_bytes()
        for c, s in zip(clients, sessions):  # the real path: an upload over the websocket
            c.upload(s.panel.upload_mesh._impl.uuid, "part.stl", mesh)
        wait_until(lambda: all(any(s.upload_dir.iterdir()) for s in sessions), 60, "the three uploads")
        dirs = [s.upload_dir for s in sessions]
        assert all(d.parent == root and any(d.iterdir()) for d in dirs)
        for s in sessions:
            assert clients[0].wait_for(functools.partial(_shows_mesh, s), 10)
        clients[0].close()
        wait_until(lambda: not dirs[0].exists(), 60, "the folder of a browser that left to be deleted")
        assert dirs[1].exists() and dirs[2].exists()
        assert sessions[0] not in planner.sessions.values()
    assert not root.exists(), "stop() deletes every upload folder"
    for c in clients[1:]:
        c.close()


def test_a_session_whose_browser_left_while_it_started_is_closed():
    with running_planner() as planner:
        (client,), (s,) = connect(planner)
        handle = s.client
        client.close()
        wait_until(lambda: not planner.sessions and not s.upload_dir.exists(), 60, "the session to close")
        planner._connect(handle)  # the connect callback of a browser that is gone already
        assert not planner.sessions
        assert list(planner.upload_root.iterdir()) == []
        # ... and one that leaves while its session is being built (viser's disconnect callback finds nothing)
        calls = []

        def get_clients() -> dict[int, Any]:
            calls.append(1)
            return {handle.client_id: handle} if len(calls) == 1 else {}

        planner.server.get_clients = get_clients  # type: ignore[method-assign]
        with pytest.warns(UserWarning):  # viser: GUI queued on a closed connection
            planner._connect(handle)
        assert len(calls) == 2 and not planner.sessions
        assert list(planner.upload_root.iterdir()) == []


def test_a_stopped_planner_refuses_late_sessions():
    with running_planner() as planner:
        (client,), (s,) = connect(planner)
        root = planner.upload_root
    planner._connect(s.client)
    assert not planner.sessions and not root.exists()
    client.close()


def test_plain_state_cleans_its_own_folder():
    st = PlannerState.from_file(PINCH)
    d = st.uploads.path
    assert d.is_dir()
    st.close()
    assert not d.exists()
    with pytest.raises(ScenarioError):
        st.upload_scenario("late.json", PINCH.read_bytes())


def test_a_bad_mesh_upload_keeps_the_last_good_state(tmp_path):
    st = solved_state(tmp_path)
    good = st.good
    data = copy.deepcopy(st.data)
    for name, content in [
        ("a.stl", b"solid x\nfacet nonsense\n"),
        ("b.obj", os.urandom(200)),
        ("c.ply", b"ply\n"),
        ("d.txt", b"hello"),
        ("e.stl", b""),
    ]:
        with pytest.raises(ScenarioError) as exc:
            st.upload_mesh(name, content)
        assert exc.value.key.startswith("object.shape")
        assert st.good is good and st.data == data
    st.upload_mesh("e" * 5000 + ".stl", WEDGE.read_bytes())  # a long name is shortened
    st.solve_now()
    assert len(st.data["object"]["shape"]["mesh"]) < 80
