"""An install on Python < 3.10 is refused by pip with the stated requirement (issue 20).

The sdist maturin builds carries ``Requires-Python`` in its metadata; an index serves it
as PEP 503's ``data-requires-python``, as PyPI does from an upload's metadata. A pip of
an older interpreter (pyenv's, when the machine has one) then refuses the package,
saying which Python it requires, before it builds anything.
"""

from __future__ import annotations

import html
import re
import shutil
import subprocess
import sys
import tarfile
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def older_python() -> str | None:
    """An interpreter older than 3.10 on this machine (pyenv's versions), or None."""
    roots = []
    if pyenv := shutil.which("pyenv"):
        done = subprocess.run([pyenv, "root"], capture_output=True, text=True)
        if done.returncode == 0:
            roots.append(Path(done.stdout.strip()))
    roots.append(Path.home() / ".pyenv")
    for root in roots:
        for exe in sorted((root / "versions").glob("3.[6-9].*/bin/python3.[6-9]"), reverse=True):
            if subprocess.run([str(exe), "-m", "pip", "--version"], capture_output=True).returncode == 0:
                return str(exe)
    return None


@pytest.mark.skipif(shutil.which("cargo") is None, reason="maturin sdist needs cargo for the crates' metadata")
def test_pip_on_python_3_9_refuses_the_package_with_its_requirement(tmp_path: Path) -> None:
    python = older_python()
    if python is None:
        pytest.skip("no Python older than 3.10 on this machine (pyenv)")
    required = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    assert required == ">=3.10"
    dist = tmp_path / "dist"
    done = subprocess.run([sys.executable, "-m", "maturin", "sdist", "--out", str(dist)], capture_output=True,
                          text=True, cwd=ROOT)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    (sdist,) = dist.glob("uamgpr-*.tar.gz")
    with tarfile.open(sdist) as t:
        (info,) = [m for m in t.getnames() if m.count("/") == 1 and m.endswith("/PKG-INFO")]
        metadata = t.extractfile(info).read().decode()  # type: ignore[union-attr]
    match = re.search(r"^Requires-Python: (.+)$", metadata, re.M)
    assert match and match[1].strip() == required, metadata[:2000]
    index = tmp_path / "simple" / "uamgpr"
    index.mkdir(parents=True)
    (index / "index.html").write_text(
        f'<!DOCTYPE html><html><body><a href="{sdist.as_uri()}" '
        f'data-requires-python="{html.escape(match[1].strip())}">{sdist.name}</a></body></html>'
    )
    refused = subprocess.run(
        [python, "-m", "pip", "install", "--no-deps", "--no-cache-dir", "--isolated", "--index-url",
         (tmp_path / "simple").as_uri(), "--target", str(tmp_path / "target"), "uamgpr"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert refused.returncode != 0, refused.stdout
    assert "Requires-Python >=3.10" in refused.stderr, refused.stderr
    assert not (tmp_path / "target").exists() or not any((tmp_path / "target").iterdir())
