"""tests/check.sh and .ci/run: what CI runs is the README's test command, every stage
announces itself in one line, and the maturin it installs is the build backend's."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECK = ROOT / "tests" / "check.sh"


def test_ci_runs_exactly_the_check_script() -> None:
    lines = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    assert lines[-1] == "bash tests/check.sh"
    assert all(ln.startswith(("set ", "cd ")) for ln in lines[:-1]), lines


def test_maturin_requirement_is_the_build_backends() -> None:
    if sys.version_info >= (3, 11):
        import tomllib

        requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    else:  # pragma: no cover - Python 3.10
        requires = re.findall(r'"(maturin[^"]*)"', (ROOT / "pyproject.toml").read_text())
    spec = re.search(r"^MATURIN_REQUIREMENT='([^']+)'$", CHECK.read_text(), flags=re.M)
    assert spec and [spec.group(1)] == requires


def test_every_stage_says_what_it_does_and_the_suite_is_unchanged() -> None:
    text = CHECK.read_text()
    subprocess.run(["bash", "-n", str(CHECK)], check=True)
    stages = re.findall(r'^\s*stage ([a-z-]+) "(.+)"$', text, flags=re.M)
    assert [s for s, _ in stages] == ["install", "rustfmt", "clippy", "rustdoc", "cargo-test", "no-std", "typing", "docs", "pytest", "pytest"]
    assert all(len(what) > 20 for _, what in stages)
    # What it runs, as before issue 11: rustfmt, clippy, cargo test, the no_std proof
    # (with its golden-value tests since issue 12), stubtest, mypy --strict, pytest.
    for command in (
        "cargo fmt --all --check",
        "cargo clippy --workspace --all-targets -- -D warnings",
        # Since issue 17 the trainer is its own crate (the workspace clippy covers it).
        'RUSTDOCFLAGS="-D warnings" cargo doc --no-deps -p uam-core -p uam-train -p uam-ffi',
        "cargo test -p uam-core --release",
        "cargo test -p uam-train --release",
        "cargo test -p uam-ffi --release",
        "(cd tests/no_std_check && cargo build --release && cargo test --release)",
        '"$PYTHON" -m mypy.stubtest uamgpr._core',
        '"$PYTHON" -m mypy',
        '"$PYTHON" -m mkdocs build --strict --quiet',
        '"$PYTHON" -m pytest',
    ):
        assert command in text, command


@pytest.mark.parametrize("stages", ["", "nothing-known"])
def test_no_selected_stage_runs_nothing(stages: str, tmp_path: Path) -> None:
    """The stage selection is honoured (an empty or unknown selection runs no stage)."""
    proc = subprocess.run(
        ["bash", str(CHECK)], capture_output=True, text=True, env={"PATH": "/usr/bin:/bin", "UAMGPR_CHECK_STAGES": stages or " "},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "==" not in proc.stdout
