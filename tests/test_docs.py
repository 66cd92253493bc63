"""The documentation: a short README whose links resolve, and a MkDocs site that builds
with ``--strict`` (a broken link, anchor or API reference fails the suite)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from markdown.extensions.toc import slugify

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"(?<!`)\[[^\]]*\]\(([^)\s]+)\)")


def _anchors(page: Path) -> set[str]:
    """The anchors MkDocs gives a page's headings (its ``toc`` slugs), code blocks skipped."""
    anchors, fenced = set(), False
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and (m := re.match(r"^#{1,6} (.*)$", line)):
            title = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", m.group(1)).replace("`", "")
            anchors.add(slugify(title, "-"))
    return anchors


def test_the_readme_is_a_landing_page_whose_links_resolve() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text(encoding="utf-8")
    assert text.count("\n") <= 400
    broken = []
    for href in LINK.findall(text):
        if href.startswith(("http://", "https://", "mailto:")):
            continue
        path, _, anchor = href.partition("#")
        target = (ROOT / path) if path else readme
        if not target.exists():
            broken.append(f"{href}: no such file")
        elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
            broken.append(f"{href}: {path or 'README.md'} has no heading #{anchor}")
    assert not broken, "\n".join(broken)


def test_every_documentation_page_is_linked_from_the_readme() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    pages = sorted(p.name for p in (ROOT / "docs").glob("*.md") if p.name != "index.md")
    assert pages and [p for p in pages if f"docs/{p}" not in text] == []


def test_the_documentation_builds_strictly(tmp_path: Path) -> None:
    """Every page, link, anchor and ``:::`` API reference (mkdocstrings reads the
    docstrings of the modules it names)."""
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, check=False,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "api" / "core" / "index.html").exists()
