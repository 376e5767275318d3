"""The README stays a short manual, and every relative link in it and in docs/ resolves.

A link ``[text](path#anchor)`` must name a file that exists (relative to the Markdown file)
and, for a Markdown target, a heading of that file under GitHub's anchor rule (lower case,
punctuation dropped, spaces to hyphens, a repeated heading numbered ``-1``, ``-2``, ...).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MARKDOWN = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
README_MAX_LINES = 250


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading's text."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    """Every heading anchor of a Markdown file (headings inside code fences do not count)."""
    seen: dict[str, int] = {}
    out: set[str] = set()
    fence = False
    for line in path.read_text().splitlines():
        if line.startswith("```"):
            fence = not fence
        if fence or not (match := re.match(r"#+ (.*)", line)):
            continue
        slug = _slug(match.group(1))
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        out.add(slug if count == 0 else f"{slug}-{count}")
    return out


def _links(path: Path) -> list[str]:
    """The relative link targets of a Markdown file."""
    targets = re.findall(r"\]\(([^)\s]+)\)", path.read_text())
    return [t for t in targets if not re.match(r"\w+:", t)]


def test_slug_follows_github():
    assert _slug("The sun (`povsky.bake.sun`)") == "the-sun-povskybakesun"
    assert _slug("Colour (`--sky-colour`)") == "colour---sky-colour"


def test_readme_is_a_short_manual():
    lines = len((REPO / "README.md").read_text().splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines; move detail to docs/"


@pytest.mark.parametrize("path", MARKDOWN, ids=lambda p: p.name)
def test_every_relative_link_resolves(path: Path):
    broken = []
    for target in _links(path):
        file, _, anchor = target.partition("#")
        resolved = (path.parent / file).resolve() if file else path
        if not resolved.exists():
            broken.append(f"{target}: no such file")
        elif anchor and resolved.suffix == ".md" and anchor not in _anchors(resolved):
            broken.append(f"{target}: no such heading")
    assert broken == [], f"{path.name}: {broken}"
