"""The survey (``uamgpr study``, issue 18): what a job measures, the summary it writes, and a
study killed with SIGKILL and started again ending with the files of one run at once."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uamgpr.cli import main
from uamgpr.study.classical import ACTIVITY_BUDGET
from uamgpr.study.survey import SURVEY_CONTROLLERS, job_name, run_job, study


@pytest.fixture(scope="module")
def gust_job() -> dict:
    return run_job("gust", 0)


def test_a_job_flies_every_controller_with_the_sensors_on(gust_job: dict) -> None:
    job = gust_job
    assert job["sensors"] == "adis16470(seed=0, delay_steps=1)"
    assert list(job["controllers"]) == list(SURVEY_CONTROLLERS)
    c = job["controllers"]
    # The tuned settings keep to the activity budget; observer_fast is its base.
    for tuned in ("observer_tuned", "indi_tuned"):
        assert c[tuned]["activity_per_s"] <= job["budget_per_s"]
    assert math.isclose(job["budget_per_s"], ACTIVITY_BUDGET * c["observer_fast"]["activity_per_s"], rel_tol=1e-12)
    # Tilt: the true disturbance as the estimate is the floor of every estimator here, and
    # the tuned observer is at least as good as the fixed ones within the budget.
    assert all(c["truth"]["rmse_deg"] <= c[k]["rmse_deg"] for k in SURVEY_CONTROLLERS)
    assert c["observer_tuned"]["rmse_deg"] <= c["observer_fast"]["rmse_deg"]
    assert c["truth"]["gap_closed"] == 1.0
    best = job["best_classical"]
    assert best["rmse_deg"] == min(c["observer_tuned"]["rmse_deg"], c["indi_tuned"]["rmse_deg"])
    assert c[best["kind"]]["gap_closed"] == 0.0
    # gpr's models are trained on the scenario's constant disturbance, zero in a gust: it
    # flies as the baseline does (issue 18's finding).
    assert math.isclose(c["gpr"]["rmse_deg"], c["baseline"]["rmse_deg"], rel_tol=1e-6)
    assert all(e["lost"] is None for e in c.values())


def test_the_study_writes_its_summary_and_resumes(tmp_path: Path, gust_job: dict) -> None:
    out = tmp_path / "s"
    summary = study(out, names=["gust"], seeds=[0], figures=True)
    assert json.loads((out / "runs" / job_name("gust", 0)).read_text()) == json.loads(json.dumps(gust_job))
    row = summary["scenarios"]["gust"]["truth"]
    assert row["losses"] == 0 and tuple(row["gap_closed"]) == (1.0, 1.0)
    table = (out / "table.md").read_text()
    for c in SURVEY_CONTROLLERS:
        assert f"| {c}" in table
    assert table in (out / "README.md").read_text()
    assert (out / "figures" / "gust.png").read_bytes().startswith(b"\x89PNG")
    # Nothing left to fly: the job file is not touched again.
    before = (out / "runs" / job_name("gust", 0)).stat().st_mtime_ns
    study(out, names=["gust"], seeds=[0], figures=False)
    assert (out / "runs" / job_name("gust", 0)).stat().st_mtime_ns == before


def test_bad_arguments_are_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", "--out", str(tmp_path / "x"), "--seeds", "a-b"]) == 2
    assert "--seeds" in capsys.readouterr().err
    assert main(["study", "--out", str(tmp_path / "x"), "--scenarios", "gust,storm", "--seeds", "0"]) == 2
    assert "storm" in capsys.readouterr().err
    assert not (tmp_path / "x" / "runs").exists()


def _study(out: Path) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "uamgpr.cli", "study", "--out", str(out), "--scenarios", "gust,cg_offset",
           "--seeds", "0", "--no-figures"]  # fmt: skip
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def test_a_study_killed_with_sigkill_resumes_to_the_same_files(tmp_path: Path) -> None:
    killed = tmp_path / "killed"
    proc = _study(killed)
    deadline = time.monotonic() + 120
    while not any((killed / "runs").glob("*.json")):
        assert proc.poll() is None and time.monotonic() < deadline, "the first job should finish"
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = sorted(p.name for p in (killed / "runs").glob("*.json"))
    assert len(done) == 1, done  # killed in the second job; no half-written file is left
    assert not [p for p in (killed / "runs").iterdir() if p.suffix != ".json"]
    resumed = _study(killed)
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert "1 jobs to fly (1 already done)" in err
    fresh = tmp_path / "fresh"
    once = _study(fresh)
    _, err = once.communicate(timeout=300)
    assert once.returncode == 0, err
    for name in (job_name("gust", 0), job_name("cg_offset", 0)):
        assert (killed / "runs" / name).read_bytes() == (fresh / "runs" / name).read_bytes(), name
    assert (killed / "table.md").read_bytes() == (fresh / "table.md").read_bytes()
