"""The package as users get it: the Dockerfile's steps replayed, its wheel installed in a virtual environment.

There is no Docker engine on the development machines, so the image's steps
are replayed: a small reader of the Dockerfile takes each stage's ``ENV``,
``WORKDIR``, ``COPY`` (``--from`` a stage too) and the ``RUN`` steps that
build (``python -m build``) and install (``pip install``), and ``CMD``.  The
build stage's files are copied from the checkout into a temporary root the
way ``COPY`` would, its ``python -m build`` makes the sdist and the wheel
(the wheel built from the sdist), and the final stage's ``pip install`` of
that wheel runs in a virtual environment.  Paths of the image are mapped
into the temporary root.

The virtual environment's dependencies are installed once per set of the
wheel's requirements and kept under ``build/`` (a clean checkout, as in CI,
pays for them once: about a minute); graspless itself is uninstalled and
installed afresh from the new wheel on every run, and ``pip check`` confirms
the environment satisfies the wheel's requirements.  ``installed()`` does all
this once per test session, for the Docker replay and the wheel test alike.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from tests.helpers import ROOT

DOCKERFILE = ROOT / "Dockerfile"
#: Where the dependencies' virtual environments are kept between runs (gitignored, not in the image).
VENVS = ROOT / "build" / "installed-venvs"


@dataclass
class Stage:
    """One ``FROM`` of the Dockerfile, its instructions in the order it gives them."""

    base: str
    name: str | None = None
    env: dict[str, str] = field(default_factory=dict)
    workdir: str = "/"
    copies: list[tuple[list[str], str, str, str | None]] = field(default_factory=list)  # sources, dest, at, from
    runs: list[tuple[list[str], str]] = field(default_factory=list)  # (a step's words, workdir then)
    user: str | None = None
    expose: list[str] = field(default_factory=list)
    cmd: list[str] = field(default_factory=list)

    def pip_installs(self) -> list[tuple[list[str], str]]:
        """The arguments of each ``pip install`` step, with its workdir."""
        return [(w[2:], at) for w, at in self.runs if w[:2] == ["pip", "install"]]

    def builds(self) -> list[tuple[list[str], str]]:
        """The arguments of each ``python -m build`` step, with its workdir."""
        return [(w[3:], at) for w, at in self.runs if w[:3] == ["python", "-m", "build"]]


def instructions(text: str) -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) with line continuations joined and comments dropped."""
    out: list[tuple[str, str]] = []
    pending = ""
    for raw in text.splitlines():
        line = raw.strip()
        if not pending and (not line or line.startswith("#")):
            continue
        if pending and line.startswith("#"):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line = pending + line
        pending = ""
        word, _, rest = line.partition(" ")
        out.append((word.upper(), rest.strip()))
    return out


def _apply(st: Stage, word: str, args: str) -> None:
    if word == "ENV":
        for item in shlex.split(args):
            key, eq, value = item.partition("=")
            assert eq, f"ENV {item!r}: use the KEY=value form"
            st.env[key] = value
    elif word == "WORKDIR":
        st.workdir = args if args.startswith("/") else f"{st.workdir.rstrip('/')}/{args}"
    elif word == "COPY":
        words = shlex.split(args)
        source = next((w.split("=", 1)[1] for w in words if w.startswith("--from=")), None)
        parts = [p for p in words if not p.startswith("--")]
        st.copies.append((parts[:-1], parts[-1], st.workdir, source))
    elif word == "RUN":
        st.runs += [(shlex.split(step), st.workdir) for step in args.split("&&")]
    elif word == "USER":
        st.user = args
    elif word == "EXPOSE":
        st.expose += args.split()
    elif word == "CMD":
        st.cmd = json.loads(args)


def read_stages(path: Path = DOCKERFILE) -> list[Stage]:
    """The Dockerfile's stages, first to last (the last is the image)."""
    stages: list[Stage] = []
    for word, args in instructions(path.read_text()):
        if word == "FROM":
            base, _, name = args.partition(" AS ") if " AS " in args else args.partition(" as ")
            stages.append(Stage(base.strip(), name.strip() or None))
        else:
            assert stages, f"{word} before FROM"
            _apply(stages[-1], word, args)
    return stages


def in_root(root: Path, image_path: str, workdir: str) -> Path:
    """An image path (absolute, or relative to ``workdir``) inside the temporary root."""
    p = image_path if image_path.startswith("/") else f"{workdir.rstrip('/')}/{image_path}"
    return root / p.lstrip("/")


def _copy_from_checkout(root: Path, sources: list[str], dest: str, workdir: str) -> None:
    target = in_root(root, dest, workdir)
    for src in sources:
        s = ROOT / src
        assert s.exists(), f"COPY {src}: not in the checkout"
        if s.is_dir():
            into = target if not dest.endswith("/") else target / s.name
            shutil.copytree(
                s, into, dirs_exist_ok=True, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
            )
        else:
            into = target / s.name if dest.endswith("/") else target
            into.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(s, into)


def _copy_from_stage(root: Path, stage_root: Path, sources: list[str], dest: str, workdir: str) -> None:
    target = in_root(root, dest, workdir)
    for src in sources:
        matches = sorted(stage_root.glob(src.lstrip("/")))
        assert matches, f"COPY --from: {src} is not in the stage"
        for m in matches:
            if m.is_dir():
                shutil.copytree(m, target, dirs_exist_ok=True)
            else:
                target.mkdir(parents=True, exist_ok=True)
                shutil.copy2(m, target / m.name)


def _clean_env() -> dict[str, str]:
    drop = ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME", "GRASPLESS_ASSETS")
    return {k: v for k, v in os.environ.items() if k not in drop}


def _run(cmd: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(cmd, cwd=cwd, env=_clean_env(), capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{shlex.join(cmd)}:\n{r.stdout[-4000:]}{r.stderr[-4000:]}"
    return r


def _build_stage(st: Stage, root: Path) -> None:
    """The stage's COPY from the checkout, then its ``python -m build`` (the dev environment's ``build``)."""
    for sources, dest, at, source in st.copies:
        assert source is None, "the build stage copies from the checkout only"
        _copy_from_checkout(root, sources, dest, at)
    builds = st.builds()
    assert builds, f"stage {st.name}: no RUN python -m build"
    for args, at in builds:
        mapped = [str(in_root(root, a, at)) if a.startswith(("/", ".")) else a for a in args]
        _run([sys.executable, "-m", "build", *mapped], cwd=in_root(root, at, "/"))


def requirements(wheel: Path) -> list[str]:
    """The wheel's ``Requires-Dist`` without extras, sorted."""
    with zipfile.ZipFile(wheel) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        lines = z.read(meta).decode().splitlines()
    reqs = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("Requires-Dist:")]
    return sorted(r for r in reqs if "extra ==" not in r)


def _dependencies_venv(wheel: Path) -> Path:
    """A virtual environment with the wheel's dependencies (kept per set of requirements), graspless not in it."""
    key = hashlib.sha256(json.dumps([sys.version, requirements(wheel)]).encode()).hexdigest()[:16]
    venv = VENVS / key
    VENVS.mkdir(parents=True, exist_ok=True)
    with (VENVS / ".lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another test run in this checkout waits
        done = venv / ".dependencies-installed"
        if not done.exists():
            for old in VENVS.iterdir():  # environments of other requirements are stale
                if old.is_dir():
                    shutil.rmtree(old)
            _run([sys.executable, "-m", "venv", str(venv)], cwd=VENVS)
            pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-compile"]
            _run([*pip, *requirements(wheel)], cwd=VENVS)
            done.touch()
        _run([str(venv / "bin" / "python"), "-m", "pip", "uninstall", "--quiet", "--yes", "graspless"], cwd=VENVS)
    return venv


@dataclass
class Installed:
    """The replayed image: its root, the final stage, the built sdist and wheel, the venv they went into."""

    root: Path
    stage: Stage
    sdist: Path
    wheel: Path
    venv: Path
    env: dict[str, str]
    workdir: Path

    @property
    def bin(self) -> Path:
        return self.venv / "bin"

    def run(self, *args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
        """A command of the venv's ``bin/`` (``graspless``, ``python``) in ``cwd`` with the image's environment."""
        return subprocess.run(
            [str(self.bin / args[0]), *args[1:]], cwd=cwd, env=self.env, capture_output=True, text=True, timeout=timeout
        )


def _install(st: Stage, root: Path, build_roots: dict[str, Path]) -> tuple[Path, Path]:
    """The final stage's COPY --from and ``pip install`` (of the wheel, into the dependencies' venv)."""
    for sources, dest, at, source in st.copies:
        assert source is not None and source in build_roots, "the image copies only the wheel stage's output"
        _copy_from_stage(root, build_roots[source], sources, dest, at)
    installs = st.pip_installs()
    assert len(installs) == 1, "the image has one RUN pip install (of the wheel)"
    args, at = installs[0]
    cwd = in_root(root, at, "/")
    mapped: list[str] = []
    for a in args:
        if a.startswith(("/", ".")):
            found = sorted(root.glob(str(in_root(root, a, at).relative_to(root))))
            assert len(found) == 1, f"pip install {a}: {found}"
            mapped.append(str(found[0]))
        elif a != "--no-cache-dir":  # (a smaller layer in the image; here pip's cache only saves time)
            mapped.append(a)
    wheels = [Path(a) for a in mapped if a.endswith(".whl")]
    assert len(wheels) == 1, f"the image installs one wheel, got {args}"
    venv = _dependencies_venv(wheels[0])
    _run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", *mapped], cwd=cwd)
    _run([str(venv / "bin" / "python"), "-m", "pip", "check"], cwd=cwd)
    return wheels[0], venv


_CACHE: dict[str, Installed] = {}


def installed(base: Path) -> Installed:
    """The Dockerfile replayed under ``base`` (a fresh folder) once per session; later calls get the same."""
    if "image" in _CACHE:
        return _CACHE["image"]
    stages = read_stages()
    root = base / "root"
    build_roots: dict[str, Path] = {}
    for st in stages[:-1]:
        stage_root = base / f"stage-{st.name}"
        _build_stage(st, stage_root)
        assert st.name is not None, "a build stage needs a name (FROM ... AS NAME)"
        build_roots[st.name] = stage_root
    final = stages[-1]
    wheel, venv = _install(final, root, build_roots)
    sdists = sorted(wheel.parent.glob("*.tar.gz"))
    assert len(sdists) == 1, sdists
    env = _clean_env()
    for key, value in final.env.items():
        env[key] = str(in_root(root, value, "/")) if value.startswith("/") else value
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    workdir = in_root(root, final.workdir, "/")
    workdir.mkdir(parents=True, exist_ok=True)
    _CACHE["image"] = Installed(root, final, sdists[0], wheel, venv, env, workdir)
    return _CACHE["image"]
