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


def test_the_collector_fails_a_block_that_calls_a_name_that_does_not_exist(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 20: a docs example that drifts from the API fails the suite (shown once here on
    a copy of the tour with a renamed call; the test above runs every page's blocks)."""
    tour = (ROOT / "docs" / "tour.md").read_text()
    assert "uamgpr.simulate(" in tour
    drifted = tmp_path / "tour.md"
    drifted.write_text(tour.replace("uamgpr.simulate(", "uamgpr.simulate_flight(", 1))
    blocks = python_blocks(drifted)
    assert blocks
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AttributeError, match="simulate_flight"):
        for block in blocks:
            exec(compile(block, str(drifted), "exec"), {})
