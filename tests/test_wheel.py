"""The abi3 wheel, proven without a Rust toolchain (issue 20).

``maturin build --release`` makes one ``cp310-abi3`` wheel (pyo3's ``abi3-py310``: every
CPython from 3.10 on) with a manylinux tag that maturin's own compliance check gave it, and
``maturin sdist`` the source distribution, which pip then builds into the same wheel. The
wheel is then installed into a brand-new
virtual environment whose ``PATH`` has no ``cargo`` or ``rustc``, with ``pip install
--no-index``: from the wheel and a wheelhouse of its dependencies that this test downloads
first (while the registry is reachable), so that the install itself reaches nothing. The
installed package (not the checkout: the suite runs from another directory, and the test
checks where ``uamgpr`` was imported from) passes the test suite, minus the slow tests and
those that need cargo, which skip; then ``uamgpr reproduce`` runs. Slow (minutes), so it
runs under ``UAMGPR_SLOW=1`` (CI)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import time
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Directories a PATH without a Rust toolchain keeps.
SYSTEM_PATH = ("/usr/local/bin", "/usr/bin", "/bin")


def _version() -> str:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    found = re.search(r'^version = "([^"]+)"', text, flags=re.M)
    assert found
    return found.group(1)


def _run(cmd: list[str], **kw: object) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)  # type: ignore[call-overload]
    assert proc.returncode == 0, f"{cmd}: {proc.stdout[-4000:]}{proc.stderr[-4000:]}"
    return proc  # type: ignore[no-any-return]


@pytest.mark.slow
def test_the_abi3_wheel_installs_and_passes_without_a_toolchain(tmp_path: Path) -> None:
    dist, wheelhouse, venv, work = (tmp_path / d for d in ("dist", "wheelhouse", "venv", "work"))
    work.mkdir()
    build_env = {**os.environ, "CARGO_TARGET_DIR": str(ROOT / "target")}
    _run([sys.executable, "-m", "maturin", "build", "--release", "--out", str(dist)], cwd=ROOT, env=build_env)
    _run([sys.executable, "-m", "maturin", "sdist", "--out", str(dist)], cwd=ROOT, env=build_env)
    version = _version()
    wheels = list(dist.glob("*.whl"))
    assert len(wheels) == 1, wheels
    tag = re.fullmatch(rf"uamgpr-{re.escape(version)}-cp310-abi3-(manylinux_\d+_\d+_x86_64)\.whl", wheels[0].name)
    assert tag, wheels[0].name  # one wheel for every CPython >= 3.10, manylinux as maturin checked it
    with zipfile.ZipFile(wheels[0]) as z:  # the FMU binary of `uamgpr fmu`, which check.sh builds
        assert "uamgpr/firmware/_fmu/linux64/uamgpr_autopilot.so" in z.namelist()
    sdist = dist / f"uamgpr-{version}.tar.gz"
    with tarfile.open(sdist) as t:
        names = t.getnames()
    assert f"uamgpr-{version}/pyproject.toml" in names
    assert any(n.endswith("crates/uam-core/src/lib.rs") for n in names)  # the sources it builds from
    # The sdist builds: pip turns it into a wheel with maturin, in its own build tree.
    from_sdist = tmp_path / "from_sdist"
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation", "--wheel-dir",
          str(from_sdist), str(sdist)], env=build_env)  # fmt: skip
    # The same abi3 wheel; built by pip through PEP 517, maturin tags it plain "linux"
    # (its manylinux check runs in `maturin build`, above).
    built = [w.name for w in from_sdist.glob("*.whl")]
    assert len(built) == 1 and re.fullmatch(
        rf"uamgpr-{re.escape(version)}-cp310-abi3-(manylinux_\d+_\d+|linux)_x86_64\.whl", built[0]
    ), built

    # The wheelhouse, while the registry is reachable: the wheel's dependencies and its
    # test extras.
    _run([sys.executable, "-m", "pip", "download", "--quiet", "--dest", str(wheelhouse), "--find-links", str(dist),
          "--only-binary", ":all:", f"uamgpr[test]=={version}"])  # fmt: skip
    _run([sys.executable, "-m", "venv", str(venv)])
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "PYTHON", "UAMGPR_SLOW", "CI")}
    env["PATH"] = os.pathsep.join([str(venv / "bin"), *SYSTEM_PATH])
    env["VIRTUAL_ENV"] = str(venv)
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    assert shutil.which("cargo", path=env["PATH"]) is None and shutil.which("rustc", path=env["PATH"]) is None
    python = str(venv / "bin" / "python")
    start = time.perf_counter()
    _run([python, "-m", "pip", "install", "--quiet", "--no-index", "--find-links", str(dist), "--find-links",
          str(wheelhouse), f"uamgpr[test]=={version}"], env=env, cwd=work)  # fmt: skip
    install_s = time.perf_counter() - start
    print(f"\n{wheels[0].name}: installed with its test extras, offline, in {install_s:.1f} s")

    # The installed package, not the checkout, with the wheel's metadata as its version.
    where = _run([python, "-c", "import uamgpr, importlib.metadata as m; print(uamgpr.__file__); "
                  "print(uamgpr.__version__, m.version('uamgpr'))"], env=env, cwd=work).stdout.split("\n")  # fmt: skip
    assert where[0].startswith(str(venv)), where
    assert where[1] == f"{version} {version}", where
    assert _run([str(venv / "bin" / "uamgpr"), "--version"], env=env, cwd=work).stdout.strip() == f"uamgpr {version}"

    # The suite against it, from another directory (the checkout's python/ is on no path).
    suite = subprocess.run(
        [python, "-m", "pytest", str(ROOT / "tests"), "-q", "-x", "-p", "no:cacheprovider", "--rootdir", str(ROOT),
         "-c", str(ROOT / "pyproject.toml")],
        env=env, cwd=work, capture_output=True, text=True, timeout=3000,
    )  # fmt: skip
    assert suite.returncode == 0, suite.stdout[-6000:] + suite.stderr[-3000:]
    summary = suite.stdout.strip().splitlines()[-1]
    assert " passed" in summary and not re.search(r"\b\d+ (failed|error)", summary), summary
    print(f"the suite against the installed wheel: {summary}")

    # An FMU from the installed wheel, with no cargo: its binary is the wheel's.
    _run([str(venv / "bin" / "uamgpr"), "fmu", "--controller", "observer", "--out", str(work / "observer.fmu")],
         env=env, cwd=work)  # fmt: skip
    with zipfile.ZipFile(work / "observer.fmu") as z:
        assert "binaries/linux64/uamgpr_autopilot.so" in z.namelist()

    _run([str(venv / "bin" / "uamgpr"), "reproduce", "--out", str(work / "results")], env=env, cwd=work, timeout=3000)
    metrics = json.loads((work / "results" / "metrics.json").read_text())
    assert metrics["case1"]["gpr"]["roll"]["steady_state_error_deg"] <= 0.03
