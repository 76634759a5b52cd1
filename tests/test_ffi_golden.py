"""Golden vectors through the C ABI: Python trains a case's compensator (case 1, and
case 2 with the plant's inertia 30 % above and below the model), exports it
(``uamgpr.export``), flies the case and replays its measured steps through
``_core.Autopilot.step`` with the GPR estimator (the reference); a C program compiled
with the system's ``cc`` against ``target/release/libuam_ffi.a`` and the exported header
flies the same steps and must match bit for bit (f64: the same operations in the same
order on the same data)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from uamgpr import _core, scenarios
from uamgpr.data import DEFAULT_FEATURES, paper_dataset
from uamgpr.export import HEADER_NAME, RUST_NAME, core_parts, data_hash, export_compensator
from uamgpr.reproduce import train_models
from uamgpr.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
# Where cargo builds it: CARGO_TARGET_DIR when set, else the workspace's target/.
LIBRARY = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "release" / "libuam_ffi.a"

pytestmark = pytest.mark.skipif(
    shutil.which("cc") is None or shutil.which("cargo") is None, reason="needs a C compiler and cargo"
)


#: The cases flown, and their number of recorded steps (duration × rate).
CASES = {"case1": 10_000, "case2_plus30": 25_000, "case2_minus30": 25_000}


def trained(name: str) -> dict[str, Any]:
    """A case's scenario and its compensator, trained as ``uamgpr.reproduce.run_case``
    does (on the case's disturbance, inertia error included), with one restart."""
    scenario = scenarios.get(name)
    dataset = paper_dataset(
        scenario.disturbance, n_points=50, seed=0, features=DEFAULT_FEATURES, control_rate_hz=scenario.rate_hz
    )
    models = train_models(dataset, seed=0, n_restarts=1)
    return {"scenario": scenario, "models": models}


def export(case: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """The case's compensator exported for its autopilot (vehicle model, gains, allocation)."""
    scenario = case["scenario"]
    # The vehicle and gains come from the models' training context: the case's own.
    assert all(m.context_.vehicle == scenario.vehicle and m.context_.gains == scenario.gains for m in case["models"])
    return export_compensator(case["models"], out, allocation=scenario.allocation)


@pytest.fixture(scope="module")
def case1() -> dict[str, Any]:
    return trained("case1")


def reference(case: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The measured steps of a flight of the case, and the outputs of replaying them
    through the Python API (core models rebuilt from the exported parts, as the C side
    does): per step 14 inputs (time, dt, euler, rates, velocity, command) and 21 outputs
    (throttle[8], estimate, estimate_variance, rate_command, moment_command,
    thrust_command)."""
    scenario, models = case["scenario"], case["models"]
    flight = simulate(scenario, _core.Estimator.gpr([m.to_core() for m in models], list(DEFAULT_FEATURES)))
    cores = [_core.core_gp_from_parts("float64", core_parts(m)) for m in models]
    estimator = _core.Estimator.gpr(cores, list(DEFAULT_FEATURES), with_variance=True)
    autopilot = scenario.autopilot()
    dt = 1.0 / scenario.rate_hz
    n = len(flight.t)
    inputs = np.empty((n, 14))
    expected = np.empty((n, 21))
    for k in range(n):
        euler, rates, velocity = flight.measured_euler[k], flight.measured_rates[k], flight.velocity[k]
        command = flight.command[k]
        out = autopilot.step(euler, rates, velocity, command, estimator=estimator, dt=dt, time=flight.t[k])
        inputs[k] = [flight.t[k], dt, *euler, *rates, *velocity, *command]
        expected[k] = [
            *out.throttle, *out.estimate, *out.estimate_variance, *out.rate_command, *out.moment_command,
            out.thrust_command,
        ]  # fmt: skip
    return inputs, expected


def build(tmp: Path, source: str) -> Path:
    """``source`` compiled with the system's ``cc`` against the static library, with the
    header of ``uamgpr export`` in ``tmp``."""
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "uam-ffi"], cwd=ROOT, check=True)
    exe = tmp / Path(source).stem
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{ROOT / 'crates/uam-ffi/include'}", f"-I{tmp}",
         source, str(LIBRARY), "-lm", "-lpthread", "-ldl", "-o", str(exe)],
        check=True,
    )  # fmt: skip
    return exe


def fly_c(exe: Path, tmp: Path, inputs: np.ndarray) -> dict[str, str]:
    """Run a golden program on ``inputs``; its report (one "name value" per line)."""
    (tmp / "inputs.bin").write_bytes(inputs.tobytes())
    run = subprocess.run([str(exe), str(tmp / "inputs.bin"), str(tmp / "outputs.bin")],
                         capture_output=True, text=True, check=True)  # fmt: skip
    return dict(line.split(" ", 1) for line in run.stdout.splitlines())


def fly_bit_for_bit(case: dict[str, Any], tmp: Path) -> tuple[dict[str, str], np.ndarray]:
    """Export the case's compensator, fly its measured steps through ``golden.c`` and
    assert that every step succeeds and all 21 outputs agree bit for bit with the Python
    replay (compare the bits, so that a signed zero or a NaN would count as a difference
    too: the same core code on the same data). Returns the C program's report and the
    expected outputs."""
    header, rust = export(case, tmp)
    assert header.name == HEADER_NAME and rust.name == RUST_NAME
    inputs, expected = reference(case)
    exe = build(tmp, str(ROOT / "tests/ffi/golden.c"))
    report = fly_c(exe, tmp, inputs)
    outputs = np.fromfile(tmp / "outputs.bin").reshape(-1, 22)
    assert report["init"] == "0" and int(report["steps"]) == len(inputs) == CASES[case["scenario"].name]
    assert np.all(outputs[:, 21] == 0.0), "every recorded step succeeds"
    mismatched = np.flatnonzero(np.any(outputs[:, :21].view(np.uint64) != expected.view(np.uint64), axis=1))
    assert mismatched.size == 0, f"{mismatched.size} steps differ, first {mismatched[:5]}"
    return report, expected


@pytest.mark.parametrize("name", ["case2_plus30", "case2_minus30"])
def test_c_program_flies_case2_bit_for_bit(name: str, tmp_path: Path) -> None:
    _, expected = fly_bit_for_bit(trained(name), tmp_path)
    # The case is what it says: the compensator works against the inertia error's lumped
    # disturbance, and +30 % saturates rotors (some throttle at 0 or 1) while steps settle.
    assert np.abs(expected[:, 8:11]).max() > 0.1
    saturated = np.any((expected[:, :8] == 0.0) | (expected[:, :8] == 1.0), axis=1)
    print(f"{name}: {saturated.sum()} of {len(expected)} steps with a saturated rotor, all bit for bit")
    if name == "case2_plus30":
        assert saturated.any()


def test_c_program_flies_case1_bit_for_bit(case1: dict[str, Any], tmp_path: Path) -> None:
    report, expected = fly_bit_for_bit(case1, tmp_path)
    # The compensator did work: a nonzero estimate and variance.
    assert np.abs(expected[:, 8:11]).max() > 0.1 and expected[:, 11:14].max() > 0.0

    # Bad input at the boundary.
    assert int(report["not_initialised"]) == 0
    assert report["nan_status"] == "8" and report["nan_keeps_last"] == "1" and report["nan_output_has_nan"] == "0"
    assert report["inf_status"] == "8"
    assert report["command_status"] == "9" and report["dt_status"] == "10" and report["null_status"] == "1"
    # Issue 22: a null measurement or command on an initialised autopilot gives the
    # documented safe output, the throttles of the last valid command (it gave zeros).
    assert report["null_keeps_last"] == "1"
    assert report["null_command_status"] == "1" and report["null_command_keeps_last"] == "1"
    assert report["version_status"] == "3" and "ABI version mismatch" in report["version_message"]
    assert report["uninitialised_step"] == "4" and report["f32_on_f64_storage"] == "0"
    assert report["reset_status"] == "0" and report["reset_hover"] == "1"
    assert report["health_bad_status"] == "14" and report["health_status"] == "0" and report["health_null"] == "1"
    # Rotor 1 failed: no throttle on it, the others carry the hover (level, at rest).
    assert report["failed_rotor_step"] == "0" and float(report["failed_rotor_throttle"]) == 0.0
    assert float(report["healthy_rotor_throttle_sum"]) > 0.0
    assert report["corrupt_status"] == "6" and report["mismatch_status"] == "6"
    # A flipped lowest bit of one α entry passes from_parts; the SHA-256 refuses it.
    assert report["hash_status"] == "15"


def test_exported_files_carry_the_same_hash(case1: dict[str, Any], tmp_path: Path) -> None:
    header, rust = export(case1, tmp_path)
    parts = [core_parts(m) for m in case1["models"]]
    digest = data_hash(parts, [0, 1, 2, 3, 4, 5, 12])
    assert f'#define UAMGPR_MODEL_SHA256 "{digest}"' in header.read_text()
    assert f'pub const SHA256: &str = "{digest}";' in rust.read_text()
    # Another model, another hash.
    assert data_hash(parts[::-1], [0, 1, 2, 3, 4, 5, 12]) != digest
