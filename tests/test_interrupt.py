"""Long work stops cleanly on Ctrl-C (issue 22): SIGINT to a running ``reproduce``, a
campaign and a ten-million-run dry run ends each with exit status 130 and one line,
``uamgpr: error: interrupted``, and nothing half-written: no temporary file, no partial
plan or metrics, and a campaign store that opens with every stored run whole."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from uamgpr import campaign as C
from uamgpr.campaign import load_table


def _interrupt(args: list[str], cwd: Path, ready: Callable[[], bool], timeout: float = 120.0) -> tuple[int, str]:
    """Start ``uamgpr ARGS``, send SIGINT once ``ready()`` holds, and return the exit
    status and stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "uamgpr.cli", *args], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None, f"finished before it could be interrupted: {proc.stderr.read() if proc.stderr else ''}"
        assert time.monotonic() < deadline, "never got ready"
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def _assert_interrupted(code: int, err: str) -> None:
    assert code == 130, err[-2000:]
    assert err.strip().splitlines()[-1] == "uamgpr: error: interrupted", err[-2000:]
    assert "Traceback" not in err


def test_a_dry_run_of_ten_million_runs_stops_and_leaves_no_plan(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(C.EXAMPLE_SPEC)
    out = tmp_path / "plan"
    drawing = lambda: any(p.stat().st_size > 0 for p in out.glob(".plan.csv.*.tmp")) if out.exists() else False  # noqa: E731
    code, err = _interrupt(["campaign", "run", str(spec), "--dry-run", "--runs", "10000000", "--out", str(out)],
                           tmp_path, drawing)  # fmt: skip
    _assert_interrupted(code, err)
    assert sorted(p.name for p in out.iterdir()) == []  # no plan, no temporary file


def test_a_campaign_stops_with_its_store_whole(tmp_path: Path) -> None:
    spec = tmp_path / "s.toml"
    spec.write_text(C.EXAMPLE_SPEC)
    out = tmp_path / "c"

    def flying() -> bool:
        store = out / C.STORE_NAME
        if not store.exists():
            return False
        try:
            with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as conn:
                return bool(conn.execute("SELECT count(*) FROM runs").fetchone()[0] >= 5)
        except sqlite3.Error:
            return False

    code, err = _interrupt(["campaign", "run", str(spec), "--runs", "100000", "--out", str(out)], tmp_path, flying)
    _assert_interrupted(code, err)
    table = load_table(out)  # opens; every stored run is whole
    runs = set(table.column("run_id"))
    assert 5 <= len(runs) < 100000
    for controller in C.Campaign.from_toml(C.EXAMPLE_SPEC).controllers:
        assert len([c for c in table.column("controller") if c == controller]) == len(runs)
    assert set(table.column("status")) == {"ok"}
    assert not list(out.glob("**/*.tmp"))


def test_reproduce_stops_and_writes_nothing_half(tmp_path: Path) -> None:
    started = time.monotonic()
    # 200 points per axis make the training long enough to be interrupted in it.
    code, err = _interrupt(["reproduce", "--out", "results", "--n-points", "200", "--no-figures"], tmp_path,
                           lambda: time.monotonic() - started > 2.0)  # fmt: skip
    _assert_interrupted(code, err)
    out = tmp_path / "results"
    assert not out.exists() or not [p for p in out.iterdir() if p.suffix in (".tmp", ".json", ".md")]
