"""Hooks of the documentation site (mkdocs.yml): the README, which lives at the root of the
repository, becomes the site's page ``readme.md``, its links into ``docs/`` rewritten to the
site's pages, and the pages' links to ``../README.md`` point at it; in the API reference,
the docstrings' Sphinx roles (``:class:`X```, ``:func:``, ``:c:func:``, …), which
mkdocstrings renders as text, become the plain code they name. Nothing else changes:
``tests/test_docs_links.py`` checks the links in the repository, ``mkdocs build --strict``
on the site."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]


def _readme() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.sub(r"\]\(docs/", "](", text)


def on_files(files: Files, config: Any) -> Files:
    files.append(File.generated(config, "readme.md", content=_readme()))
    return files


#: A Sphinx role left in front of the code it marks (``:class:<code>X</code>``).
_ROLE = re.compile(r"(?::[a-z]+)+:(?=<code>)")


def on_page_content(html: str, page: Any, config: Any, files: Files) -> str:
    return _ROLE.sub("", html)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    return markdown.replace("](../README.md", "](readme.md")
