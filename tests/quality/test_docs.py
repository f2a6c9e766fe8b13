"""The documentation holds together: links resolve inside the repository, the README keeps its quick
start and its documentation section, the limits on the file-format page are the code's, and the
changelog has the project's version.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from tests.helpers import ROOT

PAGES = sorted([ROOT / "README.md", ROOT / "CONTRIBUTING.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").rglob("*.md")])
#: ``[text](target)``, ``![alt](target)`` and ``[text](<target with spaces>)``, with an optional title.
LINK = re.compile(r"!?\[[^\]]*\]\(\s*(?:<([^>]+)>|([^)\s]+))(?:\s+\"[^\"]*\")?\s*\)")
EXTERNAL = ("http://", "https://", "mailto:")


def prose(text: str) -> str:
    """``text`` without its fenced code blocks and inline code (a link there is not a link)."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", "", text)


def find_links(text: str) -> list[str]:
    """The link targets of markdown ``text``, outside code."""
    return [bracketed or plain for bracketed, plain in LINK.findall(prose(text))]


def links(page: Path) -> list[str]:
    return find_links(page.read_text())


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {slug(h) for h in re.findall(r"^#+\s+(.*)$", prose(page.read_text()), flags=re.M)}


def test_link_finder_finds_links_and_skips_code() -> None:
    text = "see [a](docs/a.md), ![img](docs/p.png) and [b](<b c.md>)\n```\n[no](x.md)\n```\n`[no](y.md)`"
    assert find_links(text) == ["docs/a.md", "docs/p.png", "b c.md"]
    assert slug("Plan: `graspless-plan/1`") == "plan-graspless-plan1"
    assert slug("The paper's table") == "the-papers-table"


def test_the_pages_exist() -> None:
    names = {p.relative_to(ROOT).as_posix() for p in PAGES}
    assert {
        "README.md",
        "CONTRIBUTING.md",
        "CHANGELOG.md",
        "docs/guide/file-formats.md",
        "docs/dev/performance.md",
    } <= names
    assert len(links(ROOT / "README.md")) >= 8 and len(links(ROOT / "docs" / "guide" / "file-formats.md")) >= 8


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_resolves_inside_the_repository(page: Path) -> None:
    bad = []
    for target in links(page):
        if target.startswith(EXTERNAL):
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.is_relative_to(ROOT):
            bad.append(f"{target}: outside the repository")
        elif not dest.exists():
            bad.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not bad, f"{page.relative_to(ROOT)}:\n" + "\n".join(bad)


def test_no_page_points_at_files_users_do_not_have() -> None:
    for page in PAGES:
        text = page.read_text()
        assert "../shared" not in text and "/work/" not in text, page.name


def test_the_readme_keeps_its_quick_start_and_links_the_documentation() -> None:
    readme = (ROOT / "README.md").read_text()
    assert "bash scripts/setup.sh && .venv/bin/graspless serve" in readme
    assert "bash scripts/setup.sh --browser && .venv/bin/python -m pytest" in readme
    assert (ROOT / "scripts" / "setup.sh").is_file()
    assert (ROOT / "assets" / "scenarios" / "ex1-pinch.json").is_file()  # what `graspless serve` opens
    section = readme[readme.index("## Documentation") :]
    section = section[: section.index("\n## ", 1)]
    for target in ("docs/guide/file-formats.md", "docs/schemas/", "CONTRIBUTING.md", "CHANGELOG.md"):
        assert f"]({target})" in section, target


def test_the_readme_keeps_a_summary_of_performance_and_the_history_elsewhere() -> None:
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Performance") :]
    section = section[: section.index("\n## ", 1)]
    assert "](docs/dev/performance.md)" in section
    assert len(section.splitlines()) <= 40, "the benchmark diary belongs in docs/dev/performance.md"
    assert "Tried and measured, not kept" in (ROOT / "docs" / "dev" / "performance.md").read_text()


def test_the_documented_limits_are_the_codes() -> None:
    from solver.io import scenario
    from solver.mechanics import geometry

    rows = re.findall(
        r"^\| `((?:MAX|MIN)_\w+)` \| ([^|]+) \|", (ROOT / "docs" / "guide" / "file-formats.md").read_text(), flags=re.M
    )
    assert len(rows) >= 15
    for name, value in rows:
        code = getattr(scenario, name, None)
        if code is None:
            code = getattr(geometry, name)
        assert float(value) == code, f"docs/guide/file-formats.md says {name} = {value.strip()}, the code {code}"


def test_the_changelog_has_the_projects_version() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert project["tool"]["hatch"]["version"] == {"path": "solver/_version.py"}
    import solver

    version = solver.__version__
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog
    assert re.search(rf"^## \[{re.escape(version)}\] - \d{{4}}-\d{{2}}-\d{{2}}$", changelog, flags=re.M), version


def test_the_license_matches_pyproject() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
