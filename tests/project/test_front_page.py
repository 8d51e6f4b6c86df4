"""The README is a front page and the docs are its map: the README stays short, every doc is
reachable from docs/index.md, and every relative link of the README and the docs leads to a
file that exists and, where it names a heading, to that heading."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from helpers import ROOT

DOCS = ROOT / "docs"
#: the most lines the README may have: what mukade is, set-up, the main job, a tour, where a
#: change goes, and the map of the docs; everything else lives in docs/
README_LINES = 200
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _pages() -> list[Path]:
    if not DOCS.is_dir():
        pytest.skip("no docs/ beside the tests (not a source tree)")
    return [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]


def slug(heading: str) -> str:
    """A heading's anchor as GitHub makes it: lower case, punctuation dropped, spaces to -."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {slug(line.lstrip("#")) for line in page.read_text(encoding="utf-8").splitlines()
            if line.startswith("#")}


def test_the_readme_is_a_front_page():
    lines = len((ROOT / "README.md").read_text(encoding="utf-8").splitlines())
    assert lines <= README_LINES, f"README.md has {lines} lines; move detail to docs/"


def test_every_doc_is_on_the_map():
    pages = _pages()
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    missing = [p.name for p in pages[1:] if p.name != "index.md" and f"]({p.name}" not in index]
    assert not missing, f"docs/index.md does not link {missing}"


def test_every_relative_link_resolves():
    broken = []
    for page in _pages():
        for target in LINK.findall(page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            file = (page.parent / path).resolve() if path else page
            if not file.exists():
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such file)")
            elif anchor and file.suffix == ".md" and anchor not in anchors(file):
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such heading)")
    assert not broken, "\n".join(broken)
