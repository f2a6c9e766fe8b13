"""What a browser may upload and where its files may come from: presets, upload limits, mesh paths.

A scenario (JSON, or a plan file carrying one) or a mesh (STL, OBJ, PLY) of
more than ``MAX_UPLOAD_BYTES`` is refused before it is parsed, and the server
stops buffering a transfer that announces or exceeds it (``app.web.uploads``).
The limit is below the solver's own ``MAX_FILE_BYTES``: a mesh of that size
takes many seconds to read, solve and draw, and every drag re-reads it
(8 MiB hold about 170 000 triangles of a binary STL, 50 bytes each).

An uploaded scenario's ``object.shape.mesh`` must be a relative path without
``..`` to an STL, OBJ or PLY file in the browser's own upload folder (the
meshes it uploaded) or in the assets folder (``solver.io.scenario.ASSETS_DIR``):
never an absolute path, never another browser's folder, never through a
symbolic link that leads out (see ``confine_mesh_path``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from solver import ScenarioError
from solver.io import paths
from solver.io.paths import confine_mesh_path as confine_mesh_file
from solver.io.scenario import ASSETS_DIR as SOLVER_ASSETS_DIR
from solver.io.scenario import MAX_FILE_BYTES

ASSETS_DIR = SOLVER_ASSETS_DIR
#: The mesh file types a browser may upload (the solver's own list).
MESH_TYPES = paths.MESH_TYPES
PRESET_DIR = ASSETS_DIR / "scenarios"
#: Largest upload [bytes] (scenario or mesh file), the one place this limit is set.
MAX_UPLOAD_BYTES = min(8 * 1024 * 1024, MAX_FILE_BYTES)
#: Mesh files kept in one browser's upload folder (older ones not in use are deleted).
MAX_UPLOAD_FILES = 4


def preset_paths() -> dict[str, Path]:
    """Every scenario in assets/scenarios by file stem, sorted."""
    return {p.stem: p for p in sorted(PRESET_DIR.glob("*.json"))}


def file_stem(name: str) -> str:
    """Return a safe download stem of a file name (``ex1-pinch.json`` -> ``ex1-pinch``)."""
    base = Path(name).name
    for suffix in (".plan.json", ".json"):
        if base.lower().endswith(suffix):
            base = base[: -len(suffix)]
            break
    else:
        base = Path(base).stem
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", base).strip("._")
    return safe or "scenario"


def _mib(n: int) -> str:
    return f"{n / (1024 * 1024):g} MiB"


def upload_limit_error(key: str, what: str, size: int) -> ScenarioError:
    """Return the error for an upload over ``MAX_UPLOAD_BYTES`` (it names the limit)."""
    return ScenarioError(
        key,
        f"the {what} is {size} bytes ({_mib(size)}), more than the planner's upload limit "
        f"MAX_UPLOAD_BYTES = {MAX_UPLOAD_BYTES} bytes ({_mib(MAX_UPLOAD_BYTES)})",
    )


def check_upload_size(key: str, what: str, size: int) -> None:
    """Raise ``ScenarioError`` (naming ``MAX_UPLOAD_BYTES``) for an upload that is too big to parse."""
    if size > MAX_UPLOAD_BYTES:
        raise upload_limit_error(key, what, size)


def mesh_roots(upload_dir: Path) -> tuple[Path, Path]:
    """Where an uploaded scenario's mesh may be: the browser's upload folder, then the assets folder."""
    return upload_dir, SOLVER_ASSETS_DIR


def confine_mesh_path(data: Any, upload_dir: Path) -> Path:
    """Return the folder an uploaded scenario's ``object.shape.mesh`` is read from (its ``base_dir``).

    The path must be relative, without ``..``, name an STL, OBJ or PLY file,
    and resolve (symbolic links followed) inside the browser's upload folder
    or the assets folder, where the file must exist; the upload folder is
    looked at first.  Anything else raises ``ScenarioError`` with key
    ``object.shape.mesh`` -- before the solver opens any file.  A scenario
    without a mesh file gets the upload folder.  The check is the solver's
    own (``solver.io.paths.confine_mesh_path``), one for both.
    """
    obj = data.get("object") if isinstance(data, dict) else None
    shape = obj.get("shape") if isinstance(obj, dict) else None
    if not isinstance(shape, dict) or "mesh" not in shape:
        return upload_dir
    return confine_mesh_file(shape["mesh"], mesh_roots(upload_dir), uploaded=True).root
