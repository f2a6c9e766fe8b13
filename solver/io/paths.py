"""Where mesh files may be read from: the one confinement check of ``object.shape.mesh``.

A scenario's mesh file is read only from inside given folders: for a scenario
file its own folder, for a dict its ``base_dir`` (else the working directory),
and always the assets folder ``ASSETS_DIR`` (the presets: ``solver/assets`` in
an installed wheel, ``assets/`` in a checkout, or the folder named by the
environment variable ``GRASPLESS_ASSETS``, which is then readable by every
scenario).  Absolute paths, ``..`` escapes and symbolic
links leading out are refused.  The web planner's uploads use the same check
with stricter names (``uploaded=True``: no ``..`` at all, only STL, OBJ, PLY).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from solver.errors import ScenarioError
from solver.io.fields import clip
from solver.io.limits import limit_text, limits

#: Environment variable naming the assets folder (scenarios/, meshes/) of an installed package.
ASSETS_ENV = "GRASPLESS_ASSETS"
#: Mesh file types an uploaded scenario may name (file name suffixes).
MESH_TYPES = ("stl", "obj", "ply")
#: Longest mesh file name an uploaded scenario may give.
MAX_UPLOAD_NAME = 255
MESH_KEY = "object.shape.mesh"


def assets_dir() -> Path:
    """Return the assets folder: ``$GRASPLESS_ASSETS`` when set, else ``assets/`` beside the package.

    In order: ``$GRASPLESS_ASSETS`` when set; the copy an installed wheel
    carries (``solver/assets``, beside the package's files: what
    ``importlib.resources.files`` gives for a package on disk, without the
    import of ``importlib.resources`` and ``zipfile``, 1-2 ms of every command's
    start); the checkout's top-level ``assets/`` (the one source the wheel is
    built from, used by an editable install and by code run from a checkout).
    """
    env = os.environ.get(ASSETS_ENV, "").strip()
    if env:
        return Path(env).expanduser().resolve()
    here = Path(__file__).resolve()
    packaged = here.parents[1] / "assets"
    if packaged.is_dir():
        return packaged.resolve()
    return here.parents[2] / "assets"


#: Where mesh files may live besides the scenario's own folder (read once, at import).
ASSETS_DIR = assets_dir()


@dataclass(frozen=True)
class MeshLocation:
    """A confined mesh file: ``root``, the folder it was found from; ``path``, the file, resolved."""

    root: Path
    path: Path


def _check_name(rel: Any, uploaded: bool) -> str:
    """Check the name on its own (no file system): a relative path; for uploads no ``..``, a mesh suffix."""
    if not isinstance(rel, str) or not (rel.strip() if uploaded else rel):
        what = "the name of a mesh file you uploaded, or a path in assets/" if uploaded else "a non-empty relative path"
        raise ScenarioError(MESH_KEY, f"must be {what}")
    shown = repr(clip(rel, 80 if uploaded else 300))
    if "\x00" in rel:
        raise ScenarioError(MESH_KEY, "must not contain a NUL character")
    if uploaded and len(rel) > MAX_UPLOAD_NAME:
        raise ScenarioError(MESH_KEY, f"{shown} is not a usable file name")
    posix = rel.replace("\\", "/")
    if os.path.isabs(rel) or posix.startswith("/") or re.match(r"^[A-Za-z]:", posix):
        raise ScenarioError(MESH_KEY, f"must be a path relative to the scenario file, got absolute {shown}")
    if uploaded:
        parts = [p for p in posix.split("/") if p not in ("", ".")]
        if ".." in parts:
            raise ScenarioError(
                MESH_KEY,
                f"{shown} contains '..': an uploaded scenario may only name a mesh you uploaded or one in assets/",
            )
        if not parts or Path(parts[-1]).suffix.lower().lstrip(".") not in MESH_TYPES:
            raise ScenarioError(MESH_KEY, f"{shown} is not an STL, OBJ or PLY file")
        rel = "/".join(parts)
    return rel


def confine_mesh_path(
    rel: Any, roots: Sequence[Path], *, also_inside: Sequence[Path] = (), uploaded: bool = False
) -> MeshLocation:
    """Return the mesh file ``rel`` names, looked up in ``roots`` in turn and confined to them.

    ``rel`` is resolved (symbolic links followed) relative to each root; the
    result must lie inside one of ``roots`` or ``also_inside`` (else
    "leaves"), the first root where it exists is taken, and it must be a
    regular file of at most
    ``MAX_FILE_BYTES``.  ``uploaded``: the stricter names of the web planner's
    uploads.  Raises ``ScenarioError`` with key ``object.shape.mesh`` before
    any file is opened.
    """
    name = _check_name(rel, uploaded)
    shown = repr(clip(rel, 80 if uploaded else 300))
    where = "the upload folder and assets/" if uploaded else "the scenario's folder and assets/"
    try:
        tops = [root.resolve() for root in roots]
        allowed = tops + [folder.resolve() for folder in also_inside]
        for root, top in zip(roots, tops):
            path = (top / name).resolve()
            if not any(path == t or t in path.parents for t in allowed):
                raise ScenarioError(MESH_KEY, f"{shown} leaves {where}")
            if not path.exists():
                continue
            if not path.is_file():
                raise ScenarioError(MESH_KEY, f"mesh file {shown} is not a regular file")
            size = path.stat().st_size
            if size > limits().max_file_bytes:
                raise ScenarioError(
                    MESH_KEY,
                    f"mesh file {shown} is {size} bytes, more than "
                    f"{limit_text('MAX_FILE_BYTES', limits().max_file_bytes)}",
                )
            return MeshLocation(root, path)
    except (OSError, RuntimeError) as exc:  # name too long, permission, symlink loop (RuntimeError in 3.11)
        raise ScenarioError(MESH_KEY, f"cannot open mesh file {shown}: {clip(str(exc))}") from None
    if uploaded:
        raise ScenarioError(
            MESH_KEY,
            f"{shown} is neither a mesh you uploaded nor a file in assets/ "
            "(upload the mesh first, or save scenarios with the mesh inlined)",
        )
    raise ScenarioError(MESH_KEY, f"mesh file {shown} not found")


def scenario_mesh_path(rel: Any, base_dir: Path | None) -> Path:
    """Return the mesh file of a scenario read from ``base_dir`` (else the working directory) or ``ASSETS_DIR``.

    Relative to the scenario's folder only: ``assets/`` is allowed as a place
    the path may lead to (``../assets/meshes/wedge.stl``), not searched.
    """
    return confine_mesh_path(rel, [base_dir or Path.cwd()], also_inside=[ASSETS_DIR]).path
