"""A campaign killed with SIGKILL in mid-flight resumes with the same --out: exactly N
runs, unique ids, and the same table as a campaign flown without interruption."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uamgpr.campaign import STORE_NAME, Campaign, load_table

SPEC = """\
name = "resume"
runs = 300
seed = 11
scenario = "case1"
controllers = ["baseline", "observer"]

[[dispersions]]
path = "disturbance.inertia_error"
dist = "uniform"
low = -0.3
high = 0.3

[[dispersions]]
path = "steps[0].roll"
dist = "normal"
mean = 0.17
std = 0.03
"""


def _stored(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        finally:
            conn.close()
    except sqlite3.OperationalError:  # the table is not created yet
        return 0


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL")
def test_sigkill_mid_campaign_then_resume(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "campaign"
    db = out / STORE_NAME
    cmd = [sys.executable, "-m", "uamgpr", "campaign", "run", str(spec), "--out", str(out), "--workers", "2"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    try:
        while _stored(db) < 40:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the campaign stored nothing in 4 minutes"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)  # not a polite stop
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    partial = _stored(db)
    assert 40 <= partial < 300, f"killed after {partial} runs: not mid-campaign"

    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "300 runs stored" in done.stdout

    conn = sqlite3.connect(db)
    n, distinct, lo, hi = conn.execute("SELECT COUNT(*), COUNT(DISTINCT run_id), MIN(run_id), MAX(run_id) FROM runs").fetchone()
    conn.close()
    assert (n, distinct, lo, hi) == (300, 300, 0, 299)
    resumed = load_table(out)
    uninterrupted = Campaign.from_toml(spec).run(None, workers=2)
    assert resumed == uninterrupted
