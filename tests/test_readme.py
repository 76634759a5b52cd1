"""The documentation's Python runs as written: every ```python block of README.md and of
docs/*.md (the Python tour is docs/tour.md since issue 17, item 6)."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def test_readme_python_tour_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = [(page, block) for page in PAGES for block in python_blocks(page)]
    assert python_blocks(ROOT / "docs" / "tour.md"), "the docs have a Python tour"
    monkeypatch.chdir(tmp_path)
    # The documented happy path warns about nothing (issue 11: it used to print
    # GPConvergenceWarnings for every fit of the paper's data).
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for page, block in blocks:  # each block on its own, as a reader pastes it
            exec(compile(block, str(page), "exec"), {})
    assert (tmp_path / "case1.npz").exists() and (tmp_path / "roll_gp.json").exists()
