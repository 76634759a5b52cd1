"""The FMI 2.0 co-simulation FMU of ``uamgpr fmu`` (issue 21, item 1): fmpy validates it;
``fmpy.simulate_fmu`` driven by an input table recorded from one of our flights (with a
rotor failure mid-table) reproduces ``_core.Autopilot.step`` for gpr, observer and indi
to 1e-12 at every step; two instances in one process are independent; bad inputs, a
wrong step size, an unknown value reference and a corrupt or mismatched resource file
are refused with a message through the logger, never a crash; the CLI end to end; the
file is written atomically. The FMU's binary is built with cargo as
tests/test_ffi_golden.py builds the C ABI (or, where there is no cargo, the one the
installed wheel carries is tested)."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from ctypes import byref
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from uamgpr import AutopilotGains, VehicleParams, _core, scenarios
from uamgpr.cli import main
from uamgpr.data import DEFAULT_FEATURES, paper_dataset
from uamgpr.errors import ParameterError
from uamgpr.export import core_parts
from uamgpr.firmware import fmu as fmu_module
from uamgpr.firmware.fmu import RESOURCE_FILE, VARIABLES, build_fmu, find_binary, guid
from uamgpr.learn.controllers import INDI_CUTOFF_HZ, OBSERVER_GAIN, gpr_estimator
from uamgpr.reproduce import train_models
from uamgpr.simulation import simulate

fmpy = pytest.importorskip("fmpy", reason="needs fmpy (pip install 'uamgpr[fmu]')")
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE, free,
)  # fmt: skip
from fmpy.logging import addLoggerProxy  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "release" / "libuam_fmu.so"

CARGO = shutil.which("cargo")
pytestmark = pytest.mark.skipif(
    sys.platform != "linux" or (CARGO is None and not fmu_module.PACKAGED_BINARY.is_file()),
    reason="needs the FMU binary: cargo (to build crates/uam-fmu) or the one an installed wheel carries, on Linux",
)

DT = 1e-3
#: Steps of the recorded flight (2 s at 1 kHz), and the step at which rotor 3 fails.
STEPS = 2000
FAILURE = 1200
INPUTS = [v.name for v in VARIABLES if v.causality == "input"]
OUTPUTS = [v.name for v in VARIABLES if v.causality == "output" and v.name != "status"]


@pytest.fixture(scope="module")
def binary() -> Path:
    """The checkout's build (cargo, up to date), or without cargo the installed wheel's."""
    if CARGO is None:
        return fmu_module.PACKAGED_BINARY
    subprocess.run([CARGO, "build", "--quiet", "--release", "-p", "uam-fmu"], cwd=ROOT, check=True)
    return LIBRARY


@pytest.fixture(scope="module")
def models() -> list[Any]:
    """Case 1's compensator, trained as the golden test trains it (fewer points)."""
    scenario = scenarios.get("case1")
    dataset = paper_dataset(
        scenario.disturbance, n_points=30, seed=0, features=DEFAULT_FEATURES, control_rate_hz=scenario.rate_hz
    )
    return list(train_models(dataset, seed=0, n_restarts=0))


@pytest.fixture(scope="module")
def table(models: list[Any]) -> np.ndarray:
    """fmpy's input table from a 2 s flight of case 1 with the gpr controller: the
    measured Euler angles and rates, the velocity and the command of each step, at the
    times fmpy steps (k·dt exactly, so nothing is interpolated), and rotor 3 failed from
    step FAILURE on."""
    flight = simulate(scenarios.get("case1").with_(duration=STEPS * DT), gpr_estimator(models, DEFAULT_FEATURES))
    assert len(flight.t) == STEPS
    rows = np.zeros(STEPS, dtype=[("time", np.float64)] + [(name, np.float64) for name in INPUTS])
    rows["time"] = np.arange(STEPS) * DT
    for group, data in (("euler", flight.measured_euler), ("rates", flight.measured_rates),
                        ("velocity", flight.velocity), ("command", flight.command)):  # fmt: skip
        for i in range(3):
            rows[f"{group}[{i + 1}]"] = data[:, i]
    for i in range(8):
        rows[f"rotor_health[{i + 1}]"] = 1.0
    rows["rotor_health[3]"][FAILURE:] = 0.0
    return rows


def estimator(controller: str, models: list[Any]) -> _core.Estimator:
    """A fresh estimator of the FMU's controller, as Python builds it (gpr: the core
    models rebuilt from the exported parts, predicting every step, as the C ABI does)."""
    if controller == "gpr":
        cores = [_core.core_gp_from_parts("float64", core_parts(m)) for m in models]
        return _core.Estimator.gpr(cores, list(DEFAULT_FEATURES), with_variance=True)
    if controller == "observer":
        return _core.Estimator.observer(VehicleParams(), (OBSERVER_GAIN,) * 3)
    return _core.Estimator.indi(VehicleParams(), DT, INDI_CUTOFF_HZ)


def reference(controller: str, models: list[Any], table: np.ndarray, steps: int = STEPS) -> np.ndarray:
    """Python's ``Autopilot.step`` over the table: per step the 21 outputs."""
    est = estimator(controller, models)
    autopilot = _core.Autopilot(VehicleParams(), AutopilotGains(), allocation="saturation_aware")
    out = np.empty((steps, len(OUTPUTS)))
    col = lambda group: np.array([table[f"{group}[{i + 1}]"] for i in range(3)]).T  # noqa: E731
    euler, rates, velocity, command = col("euler"), col("rates"), col("velocity"), col("command")
    for k in range(steps):
        if k == FAILURE:
            autopilot = autopilot.with_rotor_health([table[f"rotor_health[{i + 1}]"][k] for i in range(8)])
        o = autopilot.step(euler[k], rates[k], velocity[k], command[k], estimator=est, dt=DT, time=table["time"][k])
        out[k] = [*o.throttle, *o.estimate, *o.estimate_variance, *o.rate_command, *o.moment_command,
                  o.thrust_command]  # fmt: skip
    return out


def make(controller: str, models: list[Any], binary: Path, out: Path) -> Path:
    if controller == "gpr":
        return build_fmu(out, models, binary=binary)
    return build_fmu(out, controller=controller, binary=binary)


class Log:
    """What an FMU logged through fmpy's callbacks (the C proxy formats the variadic
    message)."""

    def __init__(self) -> None:
        self.messages: list[tuple[str, int, str, str]] = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self.record)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))

    def record(self, component: Any, instance: bytes, status: int, category: bytes, message: bytes) -> None:
        self.messages.append((instance.decode(), status, category.decode(), message.decode()))

    def last(self) -> str:
        return self.messages[-1][3]


def slave(path: Path, name: str, log: Log, guid_: str | None = None, unzipped: Path | None = None) -> FMU2Slave:
    """An instantiated FMU2Slave of ``path``, unzipped beside it (or of the directory
    ``unzipped``)."""
    if unzipped is None:
        unzipped = path.with_suffix("")
        if not unzipped.exists():
            fmpy.extract(str(path), unzipdir=str(unzipped))
    unzipdir = str(unzipped)
    md = fmpy.read_model_description(unzipdir)
    s = FMU2Slave(guid=guid_ or md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)  # fmt: skip
    s.instantiate(callbacks=log.callbacks)
    return s


def started(s: FMU2Slave) -> FMU2Slave:
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s


VR = {v.name: vr for vr, v in enumerate(VARIABLES)}
IN_VRS = [VR[n] for n in INPUTS]
OUT_VRS = [VR[n] for n in OUTPUTS]


def test_fmpy_validates_every_kind_of_fmu(models: list[Any], binary: Path, tmp_path: Path) -> None:
    for controller in ("gpr", "observer", "indi"):
        path = make(controller, models, binary, tmp_path / f"{controller}.fmu")
        assert validate_fmu(str(path)) == [], controller
        run = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(path)], capture_output=True, text=True)
        assert run.returncode == 0 and "No problems found" in run.stdout, run.stdout + run.stderr
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            assert names == {"modelDescription.xml", "binaries/linux64/uamgpr_autopilot.so",
                             f"resources/{RESOURCE_FILE}", "documentation/index.html"}  # fmt: skip
            assert zf.read("binaries/linux64/uamgpr_autopilot.so") == binary.read_bytes()
            root = ET.fromstring(zf.read("modelDescription.xml"))
            config = zf.read(f"resources/{RESOURCE_FILE}")
        assert root.get("fmiVersion") == "2.0" and root.get("guid") == guid(config)
        cs = root.find("CoSimulation")
        assert cs is not None and cs.get("canHandleVariableCommunicationStepSize") == "false"
        assert cs.get("modelIdentifier") == "uamgpr_autopilot"
        experiment = root.find("DefaultExperiment")
        assert experiment is not None and float(experiment.get("stepSize", "nan")) == DT
        units = {u.get("name") for u in root.iter("Unit")}
        assert {"rad", "rad/s", "m/s", "N.m", "s", "1"} <= units
        reals = [sv.find("Real") for sv in root.iter("ScalarVariable") if sv.find("Real") is not None]
        assert len(reals) == len(VARIABLES) - 1 and all(r is not None and r.get("unit") for r in reals)
        # The outputs change only in fmi2DoStep: no direct feedthrough, no algebraic loop.
        structure = root.find("ModelStructure")
        assert structure is not None
        assert all(u.get("dependencies") == "" for u in structure.iter("Unknown"))
        assert hashlib.sha256(config[:-32]).digest() == config[-32:]
    # The same inputs give the same file.
    again = make("observer", models, binary, tmp_path / "again.fmu")
    assert again.read_bytes() == (tmp_path / "observer.fmu").read_bytes()


@pytest.mark.parametrize("controller", ["gpr", "observer", "indi"])
def test_simulate_fmu_reproduces_autopilot_step(
    controller: str, models: list[Any], binary: Path, table: np.ndarray, tmp_path: Path
) -> None:
    """fmpy applies the inputs at t and records the outputs after fmi2DoStep(t, dt), at
    t + dt: row k + 1 of the result is step k (row 0 the outputs after initialisation).
    Without output_interval fmpy would double the step to record at most 1000 points, a
    step size the FMU refuses (a test below)."""
    path = make(controller, models, binary, tmp_path / f"{controller}.fmu")
    log: list[str] = []
    # output_interval: fmpy would otherwise double the step to record at most 1000 points.
    result = fmpy.simulate_fmu(
        str(path), input=table, stop_time=STEPS * DT, output_interval=DT, output=[*OUTPUTS, "status"],
        logger=lambda c, i, s, cat, m: log.append(m.decode()),
    )
    assert len(result) == STEPS + 1 and np.array_equal(result["time"], np.arange(STEPS + 1) * DT)
    assert np.all(result["status"] == 0), log
    got = np.array([result[name] for name in OUTPUTS]).T
    expected = reference(controller, models, table)
    np.testing.assert_allclose(got[1:], expected, rtol=0, atol=1e-12)
    identical = np.all(got[1:].view(np.uint64) == expected.view(np.uint64), axis=1)
    print(f"{controller}: {identical.sum()} of {STEPS} steps bit for bit")
    # The flight is what it says: rotor 3 off after the failure, the estimator working.
    assert np.all(got[FAILURE + 1:, 2] == 0.0) and np.any(got[1:FAILURE, 2] > 0.0)
    assert np.abs(got[:, 8:11]).max() > 1e-3
    # Before the first step: the hover trim and nothing else.
    assert np.allclose(got[0, :8], got[0, 0]) and 0.2 < got[0, 0] < 0.8 and np.all(got[0, 8:] == 0.0)


def test_two_instances_in_one_process_are_independent(
    models: list[Any], binary: Path, table: np.ndarray, tmp_path: Path
) -> None:
    gpr = make("gpr", models, binary, tmp_path / "gpr.fmu")
    obs = make("observer", models, binary, tmp_path / "observer.fmu")
    log = Log()
    a, b, c = (started(slave(p, n, log)) for p, n in ((gpr, "a"), (gpr, "b"), (obs, "c")))
    steps = 300
    expected = reference("gpr", models, table, steps)
    expected_observer = reference("observer", models, table, steps)
    try:
        for k in range(steps):
            row = [float(table[name][k]) for name in INPUTS]
            other = list(row)
            other[INPUTS.index("command[1]")] = -0.2
            a.setReal(IN_VRS, row)
            b.setReal(IN_VRS, other)
            c.setReal(IN_VRS, row)
            for s in (b, a, c):
                s.doStep(k * DT, DT)
            np.testing.assert_allclose(a.getReal(OUT_VRS), expected[k], rtol=0, atol=1e-12)
            np.testing.assert_allclose(c.getReal(OUT_VRS), expected_observer[k], rtol=0, atol=1e-12)
        assert not np.allclose(b.getReal(OUT_VRS), a.getReal(OUT_VRS))
    finally:
        for s in (a, b, c):
            s.terminate()
            s.freeInstance()
    assert {m[0] for m in log.messages} <= {"a", "b", "c"}


def test_bad_inputs_are_refused_with_a_logged_message_never_a_crash(
    models: list[Any], binary: Path, table: np.ndarray, tmp_path: Path
) -> None:
    path = make("gpr", models, binary, tmp_path / "gpr.fmu")
    log = Log()
    s = started(slave(path, "bad", log))
    try:
        row = [float(table[name][0]) for name in INPUTS]
        s.setReal(IN_VRS, row)
        s.doStep(0.0, DT)
        last = s.getReal(OUT_VRS)
        # A NaN measurement: fmi2Discard, the C ABI's safe output (the last valid throttles).
        s.setReal([VR["rates[2]"]], [float("nan")])
        with pytest.raises(FMICallException, match="discard"):
            s.doStep(DT, DT)
        assert log.messages[-1][1:3] == (2, "logStatusDiscard")
        assert "input rates[2] (value reference 5) = NaN: a measurement is NaN or infinite (uamgpr status 8)" in (
            log.last()
        )
        assert s.getInteger([VR["status"]]) == [8]
        out = s.getReal(OUT_VRS)
        assert out[:8] == last[:8] and all(v == 0.0 for v in out[8:])
        assert s.getBooleanStatus(3) is True and s.getRealStatus(2) == DT
        # A step size other than the declared period: fmi2Error, nothing changed.
        s.setReal(IN_VRS, row)
        with pytest.raises(FMICallException, match="error"):
            s.doStep(DT, 2 * DT)
        assert log.messages[-1][1:3] == (3, "logStatusError")
        assert "communicationStepSize = 0.002 s is not the control period dt = 0.001 s" in log.last()
        assert s.getReal(OUT_VRS) == out
        # An unknown value reference, an output set, a Real read as an Integer: errors naming them.
        with pytest.raises(FMICallException):
            s.getReal([99])
        assert "value reference 99 is no variable of this FMU" in log.last()
        with pytest.raises(FMICallException):
            s.setReal([VR["throttle[1]"]], [0.5])
        assert "throttle[1] (value reference 21) is an output" in log.last()
        with pytest.raises(FMICallException):
            s.getInteger([VR["euler[1]"]])
        assert "euler[1] (value reference 1) is not an Integer" in log.last()
        # Valid inputs again: it flies on.
        s.doStep(DT, DT)
        assert s.getInteger([VR["status"]]) == [0]
    finally:
        s.terminate()
        s.freeInstance()
    # Through simulate_fmu: a NaN in the table ends the run at that step, with the message.
    bad = table[:100].copy()
    bad["euler[2]"][60] = np.nan
    messages: list[str] = []
    result = fmpy.simulate_fmu(str(path), input=bad, stop_time=100 * DT,
                               logger=lambda c, i, st, cat, m: messages.append(m.decode()))  # fmt: skip
    assert result["time"][-1] == pytest.approx(60 * DT) and result["status"][-1] == 8
    assert any("input euler[2] (value reference 2) = NaN" in m for m in messages)
    # A master stepping at another size: an error it raises, the reason logged.
    messages.clear()
    with pytest.raises(FMICallException):
        fmpy.simulate_fmu(str(path), input=bad[:10], stop_time=10 * DT, output_interval=2 * DT,
                          logger=lambda c, i, st, cat, m: messages.append(m.decode()))  # fmt: skip
    assert any("is not the control period" in m for m in messages)


def test_a_corrupt_or_mismatched_resource_file_refuses_to_instantiate(
    models: list[Any], binary: Path, tmp_path: Path
) -> None:
    path = make("gpr", models, binary, tmp_path / "gpr.fmu")
    unzipped = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "unzipped")))
    config_path = unzipped / "resources" / RESOURCE_FILE
    good = config_path.read_bytes()
    n = core_parts(models[0])["n"]
    alpha = 208 + 12 + 8 * (n * 7 + n * n)  # the p model's alpha[0] (crates/uam-fmu/src/resource.rs)
    cases = []
    corrupt = bytearray(good)
    corrupt[alpha] ^= 0x01
    cases.append((bytes(corrupt), None, "closing SHA-256 does not match its contents"))
    body = bytes(corrupt[:-32])
    rehashed = body + hashlib.sha256(body).digest()
    cases.append((rehashed, guid(rehashed), "do not hash to config.sha256"))
    cases.append((good, "{00000000-0000-0000-0000-000000000000}", "come from different FMUs"))
    for data, forced_guid, expected in cases:
        config_path.write_bytes(data)
        log = Log()
        with pytest.raises(Exception, match="Failed to instantiate"):
            slave(path, "corrupt", log, guid_=forced_guid, unzipped=unzipped)
        assert log.messages and log.messages[-1][1] == 3
        assert log.last().startswith("fmi2Instantiate: ") and expected in log.last(), log.last()
    config_path.write_bytes(good)
    log = Log()
    s = slave(path, "good", log, unzipped=unzipped)
    s.freeInstance()


def test_the_cli_writes_an_fmu_and_names_what_is_wrong(
    models: list[Any], binary: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("UAMGPR_FMU_BINARY", str(binary))
    files = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", models)]
    out = tmp_path / "autopilot.fmu"
    assert main(["fmu", *files, "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out and validate_fmu(str(out)) == []
    assert main(["fmu", "--controller", "indi", "--dt", "0.002", "--out", str(tmp_path / "indi.fmu")]) == 0
    md = fmpy.read_model_description(str(tmp_path / "indi.fmu"))
    assert md.defaultExperiment.stepSize == "0.002" or float(md.defaultExperiment.stepSize) == 0.002
    capsys.readouterr()
    for args, message in (
        (["--out", str(tmp_path / "x.fmu")], "MODEL files: give three (p, q, r) for the gpr controller"),
        ([*files[:2], "--out", str(tmp_path / "x.fmu")], "got 2"),
        (["--controller", "observer", *files, "--out", str(tmp_path / "x.fmu")], "observer flies no models"),
        (["--controller", "gpr", "--out", str(tmp_path / "x.fmu")], "gpr needs three model files"),
        (["--controller", "indi", "--out", str(tmp_path / "x.zip")], "an FMU's file name ends in .fmu"),
        (["--controller", "indi", "--dt", "0", "--out", str(tmp_path / "x.fmu")], "argument --dt: must be > 0"),
        (["--controller", "pid", "--out", str(tmp_path / "x.fmu")], "argument --controller: invalid choice"),
    ):
        assert main(["fmu", *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("uamgpr: error: ") and message in err and err.count("\n") == 1, err
    assert not (tmp_path / "x.fmu").exists() and not (tmp_path / "x.zip").exists()
    # The command itself, in a new process.
    run = subprocess.run([sys.executable, "-m", "uamgpr", "fmu", "--controller", "observer", "--out",
                          str(tmp_path / "cli.fmu")], capture_output=True, text=True, env=dict(os.environ))  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert validate_fmu(str(tmp_path / "cli.fmu")) == []


def test_build_fmu_names_the_bad_field(models: list[Any], binary: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.fmu"
    for kwargs, field in (
        ({"controller": "pid"}, "controller"),
        ({"controller": "observer", "dt": 0.0}, "dt"),
        ({"controller": "indi", "dt": float("nan")}, "dt"),
        ({"controller": "observer", "allocation": "greedy"}, "allocation"),
        ({"controller": "observer", "observer_gain": (10.0, -1.0, 10.0)}, "observer_gain[1]"),
        ({"controller": "indi", "indi_cutoff_hz": 600.0}, "cutoff_hz"),
        ({"controller": "observer", "model_identifier": "1abc"}, "model_identifier"),
        ({}, "models"),
        ({"models": models, "controller": "observer"}, "models"),
        ({"models": models, "vehicle": VehicleParams()}, "vehicle"),
        ({"models": models[:2]}, "models"),
    ):
        with pytest.raises(ParameterError) as err:
            build_fmu(out, binary=binary, **kwargs)
        assert err.value.field.startswith(field) or field in str(err.value), (kwargs, str(err.value))
    not_a_library = tmp_path / "lib.so"
    not_a_library.write_text("not ELF")
    with pytest.raises(ParameterError, match="not an x86-64 Linux shared library"):
        build_fmu(out, controller="observer", binary=not_a_library)
    assert not out.exists()


def test_find_binary_says_how_to_build_it(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, binary: Path) -> None:
    monkeypatch.delenv("UAMGPR_FMU_BINARY", raising=False)
    monkeypatch.setattr(fmu_module, "PACKAGED_BINARY", tmp_path / "none.so")
    monkeypatch.setattr(fmu_module, "_SOURCE_ROOT", tmp_path)
    with pytest.raises(ParameterError, match=r"cargo build --release -p uam-fmu"):
        find_binary()
    monkeypatch.setenv("UAMGPR_FMU_BINARY", str(tmp_path / "missing.so"))
    with pytest.raises(ParameterError, match="UAMGPR_FMU_BINARY .*missing.so.*cannot read"):
        find_binary()
    monkeypatch.setenv("UAMGPR_FMU_BINARY", str(binary))
    assert find_binary() == binary


def test_a_failure_mid_write_leaves_no_file(
    models: list[Any], binary: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "a.fmu"
    calls = []

    def failing(zf: zipfile.ZipFile, name: str, data: bytes, mode: int = 0o644) -> None:
        calls.append(name)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        real(zf, name, data, mode)

    real = fmu_module._stored
    monkeypatch.setattr(fmu_module, "_stored", failing)
    with pytest.raises(OSError, match="No space left"):
        build_fmu(out, controller="observer", binary=binary)
    assert list(tmp_path.iterdir()) == []
    # Over an existing FMU: the old one stays whole.
    monkeypatch.setattr(fmu_module, "_stored", real)
    build_fmu(out, controller="observer", binary=binary)
    before = out.read_bytes()
    calls.clear()
    monkeypatch.setattr(fmu_module, "_stored", failing)
    with pytest.raises(OSError):
        build_fmu(out, controller="indi", binary=binary)
    assert out.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["a.fmu"]
