"""What a killed write leaves is cleaned by the next one; batch inputs that are no regular files get their
line; ``--host ::`` listens on IPv6 and IPv4 alike.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from solver.io.atomic import STALE_SECONDS, atomic_write, remove_stale_temporaries
from solver.studies.batch import collect_inputs
from tests.helpers import ROOT

PINCH = ROOT / "assets" / "scenarios" / "ex1-pinch.json"

KILLED_WRITER = """
import os, signal, sys
from pathlib import Path
from solver.io import atomic
os.replace = lambda *a: os.kill(os.getpid(), signal.SIGKILL)  # killed between the write and the rename
atomic.atomic_write(Path(sys.argv[1]), "x" * 100000)
"""


def test_a_write_killed_before_its_rename_is_cleaned_up_by_the_next(tmp_path):
    target = tmp_path / "a.plan.json"
    for _ in range(3):
        r = subprocess.run([sys.executable, "-c", KILLED_WRITER, str(target)], cwd=ROOT, check=False)
        assert r.returncode == -9
    left = [p.name for p in tmp_path.iterdir()]  # each write removed what the one killed before it left
    assert len(left) == 1 and all(n.startswith(".a.plan.json.") and n.endswith(".tmp") for n in left), left
    atomic_write(target, "{}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.plan.json"]
    assert target.read_text() == "{}\n"


def test_only_stale_temporaries_of_the_same_name_are_removed(tmp_path):
    target = tmp_path / "a.plan.json"
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    dead, alive = child.pid, os.getppid()
    keep = [
        f".a.plan.json.{alive}.abcdefgh.tmp",  # its writer still runs
        f".a.plan.json.{os.getpid()}.abcdefgh.tmp",  # this process's own, maybe another thread's
        ".a.plan.json.ABCDEFGH",  # the older form, recent
        ".a.plan.json.bak",  # not a temporary file
        f".b.plan.json.{dead}.abcdefgh.tmp",  # another name
        "a.plan.json.1.abcdefgh.tmp",  # not hidden
    ]
    gone = [f".a.plan.json.{dead}.abcdefgh.tmp", ".a.plan.json.zyxwvuts"]
    for name in keep + gone:
        (tmp_path / name).write_text("x")
    old = time.time() - STALE_SECONDS - 10
    os.utime(tmp_path / ".a.plan.json.zyxwvuts", (old, old))
    removed = remove_stale_temporaries(target)
    assert sorted(p.name for p in removed) == sorted(gone)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(keep)
    os.utime(tmp_path / keep[0], (old, old))  # an hour old: stale whoever wrote it
    assert [p.name for p in remove_stale_temporaries(target)] == [keep[0]]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_every_json_entry_of_a_batch_folder_gets_a_line(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    os.mkfifo(folder / "a.json")
    (folder / "b.json").symlink_to("nowhere.json")
    (folder / "c.json").symlink_to("c.json")
    (folder / "d.json").symlink_to("/dev/zero")
    (folder / "e.json").write_text(PINCH.read_text())
    (folder / "f.json").mkdir()
    inputs = {i.name: i for i in collect_inputs([folder])}
    assert sorted(inputs) == ["a", "b", "c", "d", "e"]
    errors = {k: v.error or "" for k, v in inputs.items()}
    assert "FIFO" in errors["a"] and "dangling" in errors["b"]
    assert "loop of symbolic links" in errors["c"] and "character device" in errors["d"]
    assert inputs["e"].error is None
    explicit = collect_inputs([folder / "a.json", folder / "d.json"])
    assert all("not a regular file" in (i.error or "") for i in explicit)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_batch_writes_a_summary_line_for_a_fifo_without_blocking(tmp_path):
    from app.cli.main import main

    folder = tmp_path / "in"
    folder.mkdir()
    os.mkfifo(folder / "pipe.json")
    (folder / "ok.json").write_text(PINCH.read_text())
    out = tmp_path / "out"
    main(["batch", str(folder), "-o", str(out), "--workers", "0", "-q"])
    lines = [json.loads(x) for x in (out / "summary.jsonl").read_text().splitlines()]
    assert {x["name"]: x["status"] for x in lines} == {"ok": "stable", "pipe": "error"}


def _ipv6() -> bool:
    try:
        with socket.socket(socket.AF_INET6) as s:
            s.bind(("::1", 0))
    except OSError:
        return False
    return True


@pytest.mark.skipif(not _ipv6(), reason="no IPv6 loopback")
def test_host_all_ipv6_listens_on_ipv4_too(tmp_path):
    from app.web.server import Planner

    planner = Planner(host="::", port=0, auth=False)
    try:
        assert planner.url.startswith("http://localhost:")
        for family, addr in ((socket.AF_INET, "127.0.0.1"), (socket.AF_INET6, "::1")):
            with socket.socket(family) as s:
                s.settimeout(10)
                s.connect((addr, planner.port))  # refused before for 127.0.0.1 (IPv6 only)
    finally:
        planner.stop()


def test_the_atomic_write_still_honours_the_umask(tmp_path):
    target = tmp_path / "u.json"
    old = os.umask(0o027)
    try:
        atomic_write(target, "{}")
    finally:
        os.umask(old)
    assert (target.stat().st_mode & 0o777) == 0o640
    assert [p.name for p in Path(tmp_path).iterdir()] == ["u.json"]
