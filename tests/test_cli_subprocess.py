"""The command line through a real subprocess (``python -m uamgpr.cli``): exit status,
exactly one line on stderr for every usage or input error and no traceback, nothing left
behind on error, outputs checked before any work, files written with the user's umask,
--version and --help, and the controllers of ``simulate``."""

from __future__ import annotations

import importlib.metadata
import json
import os
import shlex
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from uamgpr.reproduce import CASES

import uamgpr
from uamgpr.cli import main

from contexts import context

ROOT = Path(__file__).resolve().parents[1]


def run(args: list[str], cwd: Path, umask: int | None = None, python_flags: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    """``uamgpr ARGS`` in ``cwd``; with ``umask`` through a shell that sets it first, as a
    user's shell would."""
    command = [sys.executable, *python_flags, "-m", "uamgpr.cli", *args]
    if umask is not None:
        command = ["sh", "-c", f"umask {umask:03o} && exec {shlex.join(command)}"]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)


def tree(path: Path) -> set[str]:
    return {str(p.relative_to(path)) for p in path.rglob("*")}


def assert_one_line_error(proc: subprocess.CompletedProcess[str], match: str, code: int = 2) -> None:
    lines = proc.stderr.splitlines()
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("uamgpr: error: "), lines[0]
    assert "Traceback" not in proc.stderr
    assert match in lines[0], lines[0]
    assert proc.stdout == "", proc.stdout


@pytest.fixture()
def workdir(tmp_path: Path) -> Path:
    """A directory with things to trip over: a directory named like an output, a file
    where a directory is wanted, a symlink to an output, garbage model files."""
    (tmp_path / "adir.npz").mkdir()
    (tmp_path / "pdir.png").mkdir()
    (tmp_path / "afile").write_text("not a directory\n")
    (tmp_path / "x.npz").write_bytes(b"old data")
    (tmp_path / "alias.png").symlink_to(tmp_path / "x.npz")
    (tmp_path / "garbage.json").write_bytes(b"\x00garbage" * 100)
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "metrics.json").mkdir()
    return tmp_path


ERRORS = [
    # simulate: outputs
    (["simulate", "case1", "--out", "adir.npz"], "--out 'adir.npz': is a directory"),
    (["simulate", "case1", "--out", "out"], "--out must end in .npz"),
    (["simulate", "case1", "--out", "afile/x.npz"], "--out 'afile/x.npz': Not a directory"),
    (["simulate", "case1", "--out", "/proc/uamgpr-test.npz"], "--out '/proc/uamgpr-test.npz': cannot write in '/proc'"),
    (["simulate", "case1", "--out", "new.npz", "--plot", "new.npz"], "--plot must end in .png, .pdf, .svg"),
    (["simulate", "case1", "--out", "new.npz", "--plot", "new.jpg"], "--plot must end in .png, .pdf, .svg"),
    (["simulate", "case1", "--out", "x.npz", "--plot", "alias.png"], "--plot 'alias.png' is the same file as --out"),
    (["simulate", "case1", "--out", "new.npz", "--plot", "pdir.png"], "--plot 'pdir.png': is a directory"),
    (["simulate", "case1", "--out", "new.npz", "--plot", "afile/p.png"], "--plot 'afile/p.png': Not a directory"),
    # simulate: inputs
    (["simulate", "case9", "--out", "new.npz"], "scenario 'case9' is unknown; choose one of case1"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "0"], "argument --duration: must be > 0 and at most 600 s"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "-1"], "argument --duration: must be > 0"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "nan"], "argument --duration: must be finite"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "inf"], "argument --duration: must be finite"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "1e9"], "argument --duration: must be > 0 and at most 600 s"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "abc"], "argument --duration: must be a number, got 'abc'"),
    (["simulate", "case1", "--out", "new.npz", "--duration", "1e-5"], "--duration must be at least one control step (0.001 s)"),
    (["simulate", "case1", "--out", "new.npz", "--controller", "magic"], "argument --controller: invalid choice: 'magic'"),
    (["simulate", "case1", "--out", "new.npz", "--model", "a", "b", "c"], "--model needs --controller gpr"),
    (["simulate", "case1", "--out", "new.npz", "--model", "a"], "argument --model: expected 3 arguments"),
    (["simulate", "case1", "--out", "new.npz", "--seed", "1"], "--seed applies only to --controller gpr"),
    (["simulate", "case1", "--out", "new.npz", "--controller", "gpr", "--model", "/dev/zero", "a", "b"],
     "/dev/zero: is a character device, not a regular file"),
    (["simulate", "case1", "--out", "new.npz", "--controller", "gpr", "--model", "garbage.json", "a", "b"],
     "garbage.json: not a uamgpr.GaussianProcess file"),
    (["simulate", "case1", "--out", "new.npz", "--controller", "gpr", "--model", "missing.json", "a", "b"],
     "missing.json: cannot read the model file: No such file or directory"),
    (["simulate", "case1", "--out", "new.npz", "--controller", "gpr", "--model", "res", "a", "b"],
     "res: is a directory, not a regular file"),
    # reproduce
    (["reproduce", "--out", "afile"], "--out 'afile': is a file; give a directory"),
    (["reproduce", "--out", "afile/sub"], "--out 'afile/sub': Not a directory"),
    (["reproduce", "--out", "res"], "--out 'res': metrics.json in it is a directory, not a file"),
    (["reproduce", "--out", "/proc/uamgpr-test"], "cannot write in '/proc'"),
    (["reproduce", "--out", "new", "--seed", "-1"], "argument --seed: must be an integer in 0 … 2147483647, got '-1'"),
    (["reproduce", "--out", "new", "--seed", str(2**40)], "argument --seed: must be an integer in 0 … 2147483647"),
    (["reproduce", "--out", "new", "--seed", "1.5"], "argument --seed: must be an integer, got '1.5'"),
    (["reproduce", "--out", "new", "--n-points", "0"], "argument --n-points: must be from 1 to 256, got '0'"),
    (["reproduce", "--out", "new", "--n-points", "257"], "the flight computer's GP holds at most 256 points per axis"),
    (["reproduce"], "the following arguments are required: --out"),
    # the command itself
    ([], "a command is required: one of {reproduce,"),
    (["fly"], "argument {reproduce,study,simulate,scenarios,list,campaign,export,fmu,upgrade-model}: invalid choice: 'fly'"),
    (["list", "--verbose"], "unrecognized arguments: --verbose"),
]


@pytest.mark.parametrize(("args", "match"), ERRORS, ids=[" ".join(a) or "(none)" for a, _ in ERRORS])
def test_usage_and_input_errors_are_one_line_and_leave_nothing(workdir: Path, args: list[str], match: str) -> None:
    before = tree(workdir)
    proc = run(args, workdir)
    assert_one_line_error(proc, match)
    assert tree(workdir) == before  # nothing created (no output, no temporary, no directory)
    assert (workdir / "x.npz").read_bytes() == b"old data"


def test_a_model_of_the_wrong_size_is_refused(workdir: Path) -> None:
    X = np.random.default_rng(0).uniform(-1, 1, (20, 2))
    small = uamgpr.GaussianProcess(optimize=False).fit(X, X[:, 0], context=context(2))
    paths = [str(small.save(workdir / f"{axis}.json")) for axis in ("roll", "pitch", "yaw")]
    before = tree(workdir)
    proc = run(["simulate", "case1", "--out", "new.npz", "--controller", "gpr", "--model", *paths], workdir)
    assert_one_line_error(proc, "(roll): its inputs are u, v; simulate flies models of the 7 default features")
    assert tree(workdir) == before


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write into a read-only directory")
def test_unwritable_directory(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        proc = run(["simulate", "case1", "--out", "locked/x.npz"], tmp_path)
        assert_one_line_error(proc, "cannot write in 'locked': Permission denied")
        proc = run(["reproduce", "--out", "locked/results"], tmp_path)
        assert_one_line_error(proc, "cannot write in 'locked': Permission denied")
    finally:
        locked.chmod(0o755)


def test_version_and_help(tmp_path: Path) -> None:
    proc = run(["--version"], tmp_path)
    assert proc.returncode == 0 and proc.stdout.strip() == f"uamgpr {importlib.metadata.version('uamgpr')}"
    for args in (["--help"], ["reproduce", "--help"], ["simulate", "--help"], ["list", "--help"]):
        proc = run(args, tmp_path)
        assert proc.returncode == 0 and proc.stderr == ""
        assert "``" not in proc.stdout and ":class:" not in proc.stdout and ":func:" not in proc.stdout
        assert proc.stdout.startswith("usage: uamgpr")
    assert "--controller {baseline,observer,indi,gpr,truth}" in run(["simulate", "--help"], tmp_path).stdout


@pytest.mark.parametrize(("suffix", "magic"), [(".png", b"\x89PNG\r\n\x1a\n"), (".pdf", b"%PDF-"), (".svg", b"<?xml")])
def test_plot_is_written_in_the_format_its_suffix_names(tmp_path: Path, suffix: str, magic: bytes) -> None:
    proc = run(["simulate", "case1", "--out", "c.npz", "--plot", f"c{suffix}", "--duration", "1"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / f"c{suffix}").read_bytes().startswith(magic)
    assert proc.stdout.splitlines()[0] == f"case1: 1000 steps flown with baseline (no compensation), written to c.npz"
    assert sorted(os.listdir(tmp_path)) == sorted(["c.npz", f"c{suffix}"])


@pytest.mark.parametrize(("controller", "words"), [("indi", "flown with INDI (its 50 Hz Butterworth"),
                                                   ("truth", "flown with truth (the plant's true lumped")])
def test_indi_and_truth_fly_and_say_so(tmp_path: Path, controller: str, words: str) -> None:
    proc = run(["simulate", "case1", "--out", "f.npz", "--controller", controller, "--duration", "2"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert words in proc.stdout
    f = np.load(tmp_path / "f.npz")
    # Both remove case 1's constant disturbance: the estimate settles on it (deg/s²).
    assert np.abs(f["estimate"][-1] - f["disturbance"][-1]).max() < 1e-6


def test_observer_and_gpr_controllers_fly_and_say_so(tmp_path: Path) -> None:
    # Observer: the estimate converges to the disturbance with the observer's lag.
    proc = run(["simulate", "case1", "--out", "obs.npz", "--controller", "observer", "--duration", "2"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "flown with nonlinear disturbance observer (Chen 2004)" in proc.stdout
    obs = np.load(tmp_path / "obs.npz")
    assert np.degrees(obs["estimate"][-1, 0]) == pytest.approx(50.0, abs=0.5)
    assert obs["estimate"][0, 0] == 0.0

    # GPR trained on the spot (seed 0): the estimate is the disturbance from the start.
    proc = run(["simulate", "case1", "--out", "gpr.npz", "--controller", "gpr", "--duration", "2"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "flown with GPR compensation (trained on this disturbance, seed 0)" in proc.stdout
    trained = np.load(tmp_path / "gpr.npz")
    np.testing.assert_allclose(np.degrees(trained["estimate"][:, :2]), 50.0, rtol=1e-3)

    # The same models written to files and flown from them: the same flight, bit for bit.
    from uamgpr.data import paper_dataset
    from uamgpr.reproduce import train_models

    scenario = uamgpr.scenarios.get("case1")
    models = train_models(paper_dataset(scenario.disturbance, seed=0, control_rate_hz=scenario.rate_hz), seed=0)
    paths = [str(m.save(tmp_path / f"{axis}.json")) for m, axis in zip(models, ("roll", "pitch", "yaw"))]
    proc = run(["simulate", "case1", "--out", "files.npz", "--controller", "gpr", "--duration", "2", "--model", *paths], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "flown with GPR compensation (models roll.json, pitch.json, yaw.json)" in proc.stdout
    from_files = np.load(tmp_path / "files.npz")
    for key in ("euler", "estimate", "estimate_variance", "throttle"):
        np.testing.assert_array_equal(from_files[key], trained[key])


def test_the_plot_legend_says_what_flew(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import uamgpr.study.plotting as plotting

    seen: list[list[str]] = []
    save = plotting.save_figure

    def capture(fig, path):  # type: ignore[no-untyped-def]
        seen.append([t.get_text() for legend in fig.legends for t in legend.get_texts()])
        return save(fig, path)

    monkeypatch.setattr(plotting, "save_figure", capture)
    out, png = tmp_path / "o.npz", tmp_path / "o.png"
    assert main(["simulate", "case1", "--out", str(out), "--plot", str(png), "--controller", "observer", "--duration", "0.5"]) == 0
    assert seen == [["command", "nonlinear disturbance observer (Chen 2004)"]]


# ---------------------------------------------------------------- permissions (umask)


@pytest.mark.parametrize(("umask", "file_mode"), [(0o022, 0o644), (0o027, 0o640)], ids=["umask022", "umask027"])
def test_files_get_the_users_umask(tmp_path: Path, umask: int, file_mode: int) -> None:
    proc = run(["simulate", "case1", "--out", "s.npz", "--plot", "s.png", "--duration", "0.5"], tmp_path, umask=umask)
    assert proc.returncode == 0, proc.stderr
    for name in ("s.npz", "s.png"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == file_mode, name
    # A model file saved by the library, under the same umask.
    code = (
        "import numpy as np, uamgpr; X = np.arange(20.0).reshape(10, 2); "
        "c = uamgpr.TrainingContext(('u', 'v'), uamgpr.VehicleParams(), uamgpr.AutopilotGains()); "
        "uamgpr.GaussianProcess(optimize=False).fit(X, X[:, 0], context=c).save('m.json')"
    )
    subprocess.run(["sh", "-c", f"umask {umask:03o} && exec {shlex.join([sys.executable, '-c', code])}"], cwd=tmp_path, check=True)
    assert stat.S_IMODE((tmp_path / "m.json").stat().st_mode) == file_mode


def test_an_existing_file_keeps_its_mode(tmp_path: Path) -> None:
    """Overwriting keeps the permission bits of the file replaced (as a shell's ``>``
    does), whatever the umask: a file a user shared stays shared, a private one private."""
    for name, mode in (("private.npz", 0o600), ("shared.npz", 0o664)):
        path = tmp_path / name
        path.write_bytes(b"old")
        path.chmod(mode)
        proc = run(["simulate", "case1", "--out", name, "--duration", "0.1"], tmp_path, umask=0o022)
        assert proc.returncode == 0, proc.stderr
        assert stat.S_IMODE(path.stat().st_mode) == mode
        assert np.load(path)["t"].shape == (100,)


def test_reproduce_writes_everything_with_the_umask_and_no_warning(tmp_path: Path) -> None:
    """The README's main command: with Python's warnings turned into errors (-W error),
    under umask 027. It trains and flies (the progress lines are on stderr), writes the
    metrics and six figures and leaves no temporary file."""
    proc = run(["reproduce", "--out", "results"], tmp_path, umask=0o027, python_flags=("-W", "error"))
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr and "Traceback" not in proc.stderr
    out = tmp_path / "results"
    assert stat.S_IMODE(out.stat().st_mode) == 0o750
    names = {"metrics.json", "metrics.md"} | {f"{c}_{k}.png" for c in CASES for k in ("attitude", "estimates")}
    assert set(os.listdir(out)) == names
    for name in names:
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o640, name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["case1"]["gpr"]["roll"]["steady_state_error_deg"] <= 0.03
    # Quiet by default (issue 22): a summary on stdout, the full tables in metrics.md.
    assert "roll RMSE against the disturbance-free flight" in proc.stdout and "## case1" not in proc.stdout
    assert "Fig. 5(a)" in (out / "metrics.md").read_text()
    for case in ("case1", "case2_plus30", "case2_minus30"):
        assert (out / f"{case}_attitude.png").read_bytes()[:4] == b"\x89PNG"
