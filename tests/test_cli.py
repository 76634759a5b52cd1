"""The command line: a named scenario to .npz and PNG, written atomically."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from uamgpr.cli import main


def test_simulate_writes_npz_and_png(tmp_path: Path) -> None:
    out, png = tmp_path / "sub" / "case1.npz", tmp_path / "case1.png"
    assert main(["simulate", "case1", "--out", str(out), "--plot", str(png), "--duration", "2"]) == 0
    data = np.load(out)
    assert data["euler"].shape == (2000, 3) and str(data["scenario"]) == "case1"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(tmp_path)) == ["case1.png", "sub"]  # no temporary files left
    assert os.listdir(tmp_path / "sub") == ["case1.npz"]


def test_failed_write_leaves_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "r.npz"
    out.write_bytes(b"previous")

    def boom(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", boom)
    # A failure while writing (after the work) is one line and status 1, not a traceback.
    assert main(["simulate", "case1", "--out", str(out), "--duration", "0.1"]) == 1
    assert out.read_bytes() == b"previous"
    assert os.listdir(tmp_path) == ["r.npz"]


def test_console_script_lists_scenarios() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "uamgpr.cli", "list"], capture_output=True, text=True, check=True
    )
    assert "case1" in proc.stdout and "case2_plus30" in proc.stdout


def test_reproduce_is_quiet_by_default_and_says_the_bounds_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 22: a summary and where it wrote, not metrics.md echoed whole; the fits that
    ended at a bound said once, in words (each one with --verbose)."""
    import json

    assert main(["reproduce", "--out", str(tmp_path / "q"), "--no-figures"]) == 0
    out, err = capsys.readouterr()
    assert "GP at a bound:" not in err and "GP at a bound:" not in out
    lines = out.strip().splitlines()
    assert len(lines) <= 8 and lines[0].startswith("roll RMSE against the disturbance-free flight")
    bound = [line for line in lines if "ended with a hyperparameter at its bound" in line]
    assert len(bound) == 1 and "expected, not an error" in bound[0]
    metrics = json.loads((tmp_path / "q" / "metrics.json").read_text())
    case1 = next(line for line in lines if line.split()[0] == "case1").split()[1:]
    assert float(case1[3]) == float(f"{metrics['case1']['gpr']['roll']['rmse_vs_disturbance_free_deg']:.3g}")
    assert main(["reproduce", "--out", str(tmp_path / "v"), "--no-figures", "--verbose"]) == 0
    out, err = capsys.readouterr()
    assert err.count("GP at a bound:") == int(bound[0].split()[0])
    assert (tmp_path / "v" / "metrics.md").read_text().strip() in out
