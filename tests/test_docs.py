"""The README stays a short entry point (at most 12 KB), and the links of the README and docs/ point at
files that exist in the repository, and at headings that exist in them."""

import os
import re

import pytest

from legged_gym import LEGGED_GYM_ROOT_DIR

README_LIMIT_BYTES = 12 * 1024
LINKED_DOCS = ["README.md", *(os.path.join("docs", f) for f in
                              sorted(os.listdir(os.path.join(LEGGED_GYM_ROOT_DIR, "docs"))) if f.endswith(".md"))]


def _text(path: str) -> str:
    with open(os.path.join(LEGGED_GYM_ROOT_DIR, path)) as f:
        return re.sub(r"```.*?```", "", f.read(), flags=re.S)  # code blocks hold commands, not links


def _targets(path: str) -> list[str]:
    """The targets of the file's Markdown links and images `[text](target)`, URLs left out."""
    targets = re.findall(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", _text(path))
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t)]


def relative_links(path: str) -> list[str]:
    """The repository files the file links to: its link targets but bare #anchors, the anchor dropped."""
    return [t.split("#")[0] for t in _targets(path) if not t.startswith("#")]


def anchors(path: str) -> set[str]:
    """The anchors of the file's headings, as GitHub derives them: lower case, punctuation but `-` and
    `_` dropped, spaces as `-`."""
    headings = re.findall(r"^#+\s+(.*?)\s*$", _text(path), flags=re.M)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


def test_readme_is_at_most_12_kb():
    size = os.path.getsize(os.path.join(LEGGED_GYM_ROOT_DIR, "README.md"))
    assert size <= README_LIMIT_BYTES, f"README.md is {size} bytes; move detail into docs/"


def test_the_readme_links_to_the_docs():
    assert any(t.startswith("docs/") for t in relative_links("README.md"))


@pytest.mark.parametrize("path", LINKED_DOCS)
def test_relative_links_resolve(path):
    folder = os.path.dirname(os.path.join(LEGGED_GYM_ROOT_DIR, path))
    missing = [t for t in relative_links(path) if not os.path.exists(os.path.normpath(os.path.join(folder, t)))]
    assert not missing, f"{path} links to files that do not exist: {missing}"


@pytest.mark.parametrize("path", LINKED_DOCS)
def test_anchors_resolve(path):
    """A link `file.md#heading` (or `#heading` within the file) names a heading of that file."""
    folder = os.path.dirname(path)
    broken = []
    for target in _targets(path):
        file, _, anchor = target.partition("#")
        linked = os.path.normpath(os.path.join(folder, file)) if file else path
        if anchor and linked.endswith(".md") and os.path.exists(os.path.join(LEGGED_GYM_ROOT_DIR, linked)) \
                and anchor not in anchors(linked):
            broken.append(target)
    assert not broken, f"{path} links to headings that do not exist: {broken}"


def test_links_are_found_and_checked(tmp_path, monkeypatch):
    """The link reader sees links and images, skips URLs, anchors and code blocks."""
    doc = tmp_path / "doc.md"
    doc.write_text("# The R_s grid: paper's\n[a](docs/x.md#part) ![b](img.png) [c](https://x.org) [d](#top)\n"
                   "```\n[e](in_code.md)\n```\n")
    monkeypatch.setattr(f"{__name__}.LEGGED_GYM_ROOT_DIR", str(tmp_path))
    assert relative_links("doc.md") == ["docs/x.md", "img.png"]
    assert anchors("doc.md") == {"the-r_s-grid-papers"}
