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
