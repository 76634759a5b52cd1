"""The README's two commands in a brand-new virtual environment (issue 11: the test
command failed there with a 67-line pip traceback, "No module named 'maturin'").

Slow (minutes: a wheel build and the test extras' installs), so marked ``slow``: it runs
when UAMGPR_SLOW=1, which ``tests/check.sh`` sets under CI (CI=true). The project is
copied (its tracked and untracked, not ignored files) so that ``results/`` and the build
stay out of the checkout; Cargo's target directory is shared with the checkout's so that
the Rust dependencies are not compiled again. Nothing but the package registries is
reached (pip and cargo, as the README's commands do)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def readme_commands() -> list[str]:
    """The commands of the README's first shell block (comments dropped)."""
    block = re.search(r"```bash\n(.*?)```", README.read_text(), flags=re.S)
    assert block, "the README starts with a shell block"
    return [line.strip() for line in block.group(1).splitlines() if line.strip() and not line.strip().startswith("#")]


def test_the_readme_gives_the_two_commands() -> None:
    assert readme_commands() == ["pip install '.[plot]' && uamgpr reproduce --out results", "bash tests/check.sh"]


def copy_project(dest: Path) -> None:
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT, capture_output=True, check=True,
    ).stdout.decode().split("\0")  # fmt: skip
    for name in filter(None, listed):
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def fresh_env(venv: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "PYTHON", "CI", "UAMGPR_SLOW")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(venv)
    env["CARGO_TARGET_DIR"] = str(ROOT / "target")
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="copies the checkout with git")
def test_readme_commands_in_a_fresh_venv(tmp_path: Path) -> None:
    install_and_run, test_command = readme_commands()
    project, venv = tmp_path / "project", tmp_path / "venv"
    copy_project(project)
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    env = fresh_env(venv)
    python = venv / "bin" / "python"
    assert subprocess.run([python, "-c", "import maturin"], env=env, capture_output=True).returncode != 0  # fresh

    # 1. Install and run the paper's study, exactly as written.
    proc = subprocess.run(["bash", "-c", install_and_run], cwd=project, env=env, capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    metrics = json.loads((project / "results" / "metrics.json").read_text())
    assert metrics["case1"]["gpr"]["roll"]["steady_state_error_deg"] <= 0.03
    from uamgpr.reproduce import output_names

    assert {p.name for p in (project / "results").iterdir()} == set(output_names())
    where = subprocess.run([python, "-c", "import uamgpr; print(uamgpr.__file__)"], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert str(venv) in where.stdout, where.stdout  # the installed package, not the checkout

    # 2. The test command in the same environment (which has no maturin: pip built the
    # wheel in isolation): its install stage, then a small selection of the tests.
    assert test_command == "bash tests/check.sh"
    env.update(UAMGPR_CHECK_STAGES="install pytest", UAMGPR_PYTEST_ARGS="tests/test_api.py tests/test_cli.py -q -p no:cacheprovider")
    proc = subprocess.run(["bash", "-c", test_command], cwd=project, env=env, capture_output=True, text=True, timeout=3600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-5000:]
    assert "maturin is missing: installing" in out
    assert re.search(r"^== install: ", out, flags=re.M) and re.search(r"^== pytest: ", out, flags=re.M)
    assert re.search(r"^\d+ passed", out.splitlines()[-1]) or " passed" in out.splitlines()[-1], out[-2000:]
