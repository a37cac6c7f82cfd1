"""Every relative link and image in README.md and docs/*.md points at a file that exists,
and every ``#anchor`` at a heading of its page (GitHub's heading ids).

The pages are parsed with markdown-it (the CommonMark parser rich ships with), so a
"link" inside a code span or a code block is not taken for one.
"""

from __future__ import annotations

import re
from itertools import pairwise
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest
from markdown_it import MarkdownIt

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PARSER = MarkdownIt("commonmark", {"html": True})


def tokens(page: Path):
    """Every inline token of the page, flattened with its children."""
    for token in PARSER.parse(page.read_text(encoding="utf-8")):
        yield token
        yield from token.children or ()


def github_slug(heading: str) -> str:
    """The id GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """The ids of the page's headings, duplicates numbered as GitHub numbers them."""
    seen: dict[str, int] = {}
    ids = set()
    stream = PARSER.parse(page.read_text(encoding="utf-8"))
    for opening, inline in pairwise(stream):
        if opening.type != "heading_open":
            continue
        text = "".join(child.content for child in inline.children or () if child.type in ("text", "code_inline"))
        slug = github_slug(text)
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        ids.add(slug if count == 0 else f"{slug}-{count}")
    return ids


def relative_links(page: Path) -> list[str]:
    links = []
    for token in tokens(page):
        target = token.attrs.get("href") if token.type == "link_open" else token.attrs.get("src")
        if token.type in ("link_open", "image") and isinstance(target, str):
            parsed = urlparse(target)
            if not parsed.scheme and not target.startswith("//"):
                links.append(target)
    return links


def test_the_pages_have_links():
    # A parser that found no links would pass everything below.
    assert len(relative_links(ROOT / "README.md")) >= 20
    assert "the-two-commands" in anchors(ROOT / "README.md")


def test_github_slug_matches_github():
    assert github_slug("Baselines and `encircle compare`") == "baselines-and-encircle-compare"
    assert github_slug("A trained evader as a strategy: `policy`") == "a-trained-evader-as-a-strategy-policy"
    assert github_slug("Measured (100 seeds, the 2-core machine)") == "measured-100-seeds-the-2-core-machine"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page: Path):
    broken = []
    for link in relative_links(page):
        path, _, anchor = unquote(link).partition("#")
        target = (page.parent / path).resolve() if path else page
        if not target.exists():
            broken.append(f"{link}: no file {target.relative_to(ROOT) if ROOT in target.parents else target}")
        elif anchor and target.suffix == ".md" and anchor not in anchors(target):
            broken.append(f"{link}: no heading #{anchor} in {target.name}")
    assert not broken, f"{page.name}: " + "; ".join(broken)
