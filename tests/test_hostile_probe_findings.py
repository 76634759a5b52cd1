"""What the hostile probe of issue 22 found accepted or unclear (benches/hostile_probe.py,
5 000 inputs), each refused by name now: a step's or an estimate's time and period, a numpy
boolean as a number, bytes as rotor numbers, a feature named twice, an FMU's time constant
for any controller, a study's seed range before it is built, degrees given as non-numbers,
a scheduler address that is not one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uamgpr
from uamgpr import Estimator, ParameterError, VehicleParams
from uamgpr.cli import main

ZERO = [0.0, 0.0, 0.0]


def refused(call: Any, field: str, match: str = "") -> None:
    with pytest.raises(ParameterError, match=match) as raised:
        call()
    assert raised.value.field == field, raised.value


@pytest.mark.parametrize("time", [float("nan"), -float("inf"), np.float32("inf"), False])
def test_a_step_and_an_estimate_refuse_a_time_that_is_not_a_finite_number(time: object) -> None:
    ap = uamgpr.Autopilot(VehicleParams())
    refused(lambda: ap.step(ZERO, ZERO, ZERO, ZERO, time=time), "time")
    refused(lambda: ap.step(ZERO, ZERO, ZERO, ZERO, estimator=Estimator.observer(VehicleParams()), dt=1e-3,
                            time=time), "time")  # fmt: skip
    for est in (Estimator.none(), Estimator.oracle([0.1, 0.2, 0.3]), Estimator.observer(VehicleParams())):
        refused(lambda: est.estimate(ZERO, ZERO, ZERO, ZERO, time), "time")


@pytest.mark.parametrize("dt", [0.0, -1.0, -1e12])
def test_a_step_and_an_update_refuse_a_period_that_is_not_positive(dt: float) -> None:
    ap = uamgpr.Autopilot(VehicleParams())
    refused(lambda: ap.step(ZERO, ZERO, ZERO, ZERO, dt=dt), "dt", "strictly positive")
    est = Estimator.oracle([0.1, 0.2, 0.3])
    est.estimate(ZERO, ZERO, ZERO, ZERO)
    refused(lambda: est.update([10.0, 5.0, 1.0], dt), "dt", "strictly positive")
    # A valid step is the same with the time given as a numpy scalar or not at all.
    a = ap.step(ZERO, ZERO, ZERO, ZERO).throttle
    b = ap.step(ZERO, ZERO, ZERO, ZERO, time=np.float64(2.0)).throttle
    np.testing.assert_array_equal(a, b)


def test_numpy_booleans_and_bytes_are_not_numbers() -> None:
    refused(lambda: Estimator.indi(VehicleParams(), 1e-3, cutoff_hz=np.bool_(True)), "cutoff_hz", "boolean")
    refused(lambda: uamgpr.StepCommand.degrees(0.1, np.bool_(True)), "steps.roll", "real number")
    refused(lambda: uamgpr.Autopilot(VehicleParams(), None, failed_rotors=b"\x01"), "failed_rotors", "bytes")
    refused(lambda: uamgpr.Disturbance.constant_deg(-(10**400), 0.0, 0.0), "rate[0]", "too large")
    refused(lambda: uamgpr.DisturbanceChange.rate_deg(0.1, object(), 0, 0), "rate[0]", "real number")
    # Degrees still mean degrees.
    assert uamgpr.StepCommand.degrees(1.0, 10.0).roll == pytest.approx(np.radians(10.0), rel=1e-15)


def test_a_feature_named_twice_is_refused() -> None:
    data = uamgpr.data.paper_dataset(uamgpr.Disturbance.constant_deg(50, 50, 0), n_points=10, seed=0)
    gps = [uamgpr.GaussianProcess(kernel="ard", seed=0).fit(ds.X, ds.y, context=ds.context) for ds in data]
    cores = [gp.to_core() for gp in gps]
    features = list(data.roll.features)
    twice = [features[0], *features[:-1]]
    refused(lambda: Estimator.gpr(cores, twice), "features", "twice")


def test_an_fmus_time_constant_is_checked_for_every_controller(tmp_path: Path) -> None:
    from uamgpr.firmware.fmu import build_fmu

    for controller in ("observer", "indi"):
        for bad in (-1.0, float("nan"), float("inf"), "nan"):
            out = tmp_path / f"{controller}.fmu"
            refused(lambda: build_fmu(out, controller=controller, actuator_time_constant=bad), "actuator_time_constant")
            assert not out.exists()


def test_a_study_refuses_a_seed_range_before_building_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", "--out", str(tmp_path / "s"), "--seeds", "0-1000000000", "--scenarios", "case1"]) == 2
    err = capsys.readouterr().err
    assert "--seeds" in err and "1000000001 seeds" in err and "campaign" in err
    assert not (tmp_path / "s").exists()


def test_a_scheduler_address_that_is_not_one_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("dask.distributed")
    uamgpr.scenarios.get("case1").with_(duration=0.5).save_toml(tmp_path / "base.toml")
    (tmp_path / "spec.toml").write_text('name = "x"\nruns = 1\nseed = 1\nscenario = "base.toml"\n'
                                        'controllers = ["baseline"]\n')  # fmt: skip
    code = main(["campaign", "run", str(tmp_path / "spec.toml"), "--out", str(tmp_path / "mc"), "--scheduler",
                 "not a url"])  # fmt: skip
    assert code == 2
    assert "--scheduler" in capsys.readouterr().err


def test_an_empty_output_path_is_not_the_current_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                             monkeypatch: pytest.MonkeyPatch) -> None:  # fmt: skip
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--out", "", "--no-figures"]) == 2
    assert main(["study", "--out", "", "--seeds", "0-1", "--scenarios", "case1"]) == 2
    err = capsys.readouterr().err
    assert err.count("--out is an empty path") == 2
    assert not any(tmp_path.iterdir())
