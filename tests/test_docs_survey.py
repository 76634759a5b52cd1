"""docs/survey.md and the survey committed in docs/survey/ are what ``uamgpr study`` flies:
two of its jobs flown again equal their committed records, the committed table is the
summary of the committed records, and the page's headline table is read off them."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from uamgpr.study.survey import job_name, run_job, summarise

DOCS = Path(__file__).resolve().parent.parent / "docs"
SURVEY = DOCS / "survey"


def committed() -> dict:
    return json.loads((SURVEY / "survey.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize(("scenario", "seed"), [("gust", 3), ("case2_minus30", 7)])
def test_a_committed_job_is_what_the_study_flies_again(scenario: str, seed: int) -> None:
    record = (SURVEY / "runs" / job_name(scenario, seed)).read_text(encoding="utf-8")
    again = json.dumps(run_job(scenario, seed), indent=1, allow_nan=True)
    assert again == record


def test_the_committed_table_is_the_summary_of_the_committed_runs(tmp_path: Path) -> None:
    summary = committed()
    shutil.copytree(SURVEY / "runs", tmp_path / "runs")
    again = summarise(tmp_path, list(summary["scenarios"]), summary["seeds"], figures=False)
    assert (tmp_path / "table.md").read_bytes() == (SURVEY / "table.md").read_bytes()
    assert json.dumps(again, allow_nan=True) == json.dumps(summary, allow_nan=True)


def test_the_pages_headline_table_is_the_committed_medians() -> None:
    summary = committed()["scenarios"]
    lines = (DOCS / "survey.md").read_text(encoding="utf-8").splitlines()
    start = lines.index(
        "| scenario | observer_fast | best classical | hybrid | hybrid_indi | online | truth | truth / best classical |"
    )
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    assert len(rows) >= 9
    for cells in rows:
        rows_of = summary[cells[0].strip("`")]
        median = {c: rows_of[c]["rmse_deg"][0] for c in rows_of}
        best = min(median["observer_tuned"], median["indi_tuned"])
        want = [median["observer_fast"], best, median["hybrid"], median["hybrid_indi"], median["online"], median["truth"]]
        got = [float(cells[1]), float(cells[2].split()[0]), *(float(c) for c in cells[3:7])]
        for g, w in zip(got, want):
            assert math.isclose(g, float(f"{w:.3g}"), rel_tol=1e-9), (cells[0], g, w)
        assert math.isclose(float(cells[7]), round(median["truth"] / best, 2), abs_tol=1e-9), cells[0]
