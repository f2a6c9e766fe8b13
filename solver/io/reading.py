"""Reading scenario files: size-limited bytes, and JSON that refuses NaN, Infinity and huge numbers."""

from __future__ import annotations

import errno
import json
import math
import os
import stat
from pathlib import Path
from typing import Any

from solver.errors import ScenarioError
from solver.io.fields import brief, clip
from solver.io.limits import limit_text, limits
from solver.io.value_count import check_containers_before_parsing


def not_a_regular_file(path: Path) -> str | None:
    """Say why ``path`` is no regular file to read (a FIFO, a device, a dangling link, a link loop); None if it is."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return "is a symbolic link to nothing (dangling)" if path.is_symlink() else "not found"
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "is a loop of symbolic links"
        return f"cannot be opened: {exc.strerror or exc}"
    if stat.S_ISREG(st.st_mode):
        return None
    return f"is {_KINDS.get(stat.S_IFMT(st.st_mode), 'not a regular file')}, not a regular file"


_KINDS = {
    stat.S_IFDIR: "a directory",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def read_bounded(path: Path, key: str) -> bytes:
    """Return the bytes of ``path``, refusing more than ``MAX_FILE_BYTES`` (even if the file grew since stat).

    Only a regular file is read: it is opened without blocking (a FIFO would
    wait for a writer) and checked on the open descriptor, so a file swapped
    for a FIFO or ``/dev/zero`` after a check is refused too.
    """
    cap = limits().max_file_bytes
    shown = clip(str(path), 300)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        why = not_a_regular_file(path) or f"cannot be read: {exc.strerror or exc}"
        raise ScenarioError(key, f"{shown!r} {why}") from None
    with os.fdopen(fd, "rb") as f:
        mode = os.fstat(f.fileno()).st_mode
        if not stat.S_ISREG(mode):
            kind = _KINDS.get(stat.S_IFMT(mode), "not a regular file")
            raise ScenarioError(key, f"{shown!r} is {kind}, not a regular file")
        try:
            content = f.read(cap + 1)
        except OSError as exc:
            raise ScenarioError(key, f"cannot read {shown!r}: {exc.strerror or exc}") from None
    if len(content) > cap:
        raise ScenarioError(key, f"more than {limit_text('MAX_FILE_BYTES', cap)} bytes")
    return content


def read_scenario_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a scenario file's JSON (size-limited) without checking its content."""
    p = Path(path)
    cap = limits().max_file_bytes
    why = not_a_regular_file(p)
    if why is not None:
        raise ScenarioError("file", f"{clip(str(p), 300)!r} {why}")
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise ScenarioError("file", f"cannot open {clip(str(p), 300)!r}: {exc.strerror or exc}") from None
    if size > cap:
        raise ScenarioError("file", f"{size} bytes, more than {limit_text('MAX_FILE_BYTES', cap)}")
    return parse_scenario_json(read_bounded(p, "file"))


def _no_constant(name: str) -> float:
    raise ScenarioError("file", f"{name} is not a number JSON allows")


def _finite_float(text: str) -> float:
    x = float(text)
    if not math.isfinite(x):
        raise ScenarioError("file", f"the number {brief(text)} is beyond the range of a double")
    return x


def parse_scenario_json(content: bytes | str) -> dict[str, Any]:
    """Parse scenario JSON text; NaN, Infinity and numbers beyond double range are refused.

    Raises ``ScenarioError`` with key ``file`` for anything that is not a
    JSON object of at most ``MAX_FILE_BYTES`` bytes.
    """
    if not isinstance(content, (bytes, bytearray, str)):
        raise ScenarioError("file", f"must be JSON text (bytes or str), got {type(content).__name__}")
    cap = limits().max_file_bytes
    if len(content) > cap or (isinstance(content, str) and len(content.encode("utf-8", "surrogatepass")) > cap):
        raise ScenarioError("file", f"more than {limit_text('MAX_FILE_BYTES', cap)} bytes")
    check_containers_before_parsing(content)  # before json.loads: no million empty lists to parse
    try:
        data = json.loads(content, parse_constant=_no_constant, parse_float=_finite_float)
    except ScenarioError:
        raise
    except (ValueError, RecursionError, TypeError) as exc:  # JSONDecodeError, UnicodeDecodeError, int digit limit
        raise ScenarioError("file", f"not valid JSON: {clip(str(exc))}") from None
    if not isinstance(data, dict):
        raise ScenarioError("file", "the top level must be a JSON object")
    return data
