"""The hostile probe's second round (issue 22): every refusal names what the caller gave.
A path argument that is no path, a whole number too large for a float, a gymnasium seed,
a log-hyperparameter, a NaN inside a re-signed model file, a cutoff above the Nyquist
frequency of the period given, an allocator's method, a vehicle that cannot allocate, a
time constant or weight that overflows, a command that overflows the inner loop, a
payload released from where it never was, a campaign dispersion that draws a refused
value, and a run id out of range."""

from __future__ import annotations

import hashlib
import json
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uamgpr
from uamgpr import Estimator, ModelFileError, ParameterError, VehicleParams
from uamgpr.campaign import Campaign
from uamgpr.campaign.spec import EXAMPLE_SPEC
from uamgpr.cli import main

from contexts import context

ZERO = [0.0, 0.0, 0.0]


def refused(call: Any, field: str, match: str | None = None) -> ParameterError:
    with pytest.raises(ParameterError, match=match) as raised:
        call()
    assert raised.value.field == field, raised.value
    return raised.value


@pytest.mark.parametrize("source", [3, None, b"s.toml", "x\x00y"])
def test_a_source_that_is_no_path_is_named(source: object) -> None:
    refused(lambda: uamgpr.Scenario.from_toml(source), "source")  # type: ignore[arg-type]
    refused(lambda: Campaign.from_toml(source), "source")  # type: ignore[arg-type]


def test_empty_sources_and_texts_say_what_from_toml_takes(tmp_path: Path) -> None:
    for source in ("", "   "):
        refused(lambda: uamgpr.Scenario.from_toml(source), "source", "TOML text or the path")
    e = refused(lambda: uamgpr.Scenario.from_toml(str(tmp_path / ("a" * 300))), "source", "File name too long")
    assert len(str(e)) < 200  # the path is elided, not printed whole
    with pytest.raises(ParameterError, match="nor TOML text"):
        uamgpr.Scenario.from_toml("# a comment only")


def test_output_paths_of_the_wrong_type_are_named() -> None:
    from uamgpr.firmware.fmu import build_fmu

    for out in (3, None, b"a.fmu"):
        refused(lambda: build_fmu(out, controller="observer"), "out", "str or os.PathLike")  # type: ignore[arg-type]
    refused(lambda: build_fmu("a.fmu", controller="observer", binary=3), "binary")  # type: ignore[arg-type]
    refused(lambda: uamgpr.scenarios.get("case1").save_toml("a\x00.toml"), "path", "NUL")


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: uamgpr.Disturbance(rate=(0.0, -(10**400), 0.0)), "disturbance.rate[1]"),
        (lambda: uamgpr.StepCommand(time=10**400), "steps.time"),
        (lambda: uamgpr.Sensors(gyro_noise_density=10**400), "sensors.gyro_noise_density"),
        (lambda: uamgpr.Disturbance(inertia_error=10**400), "disturbance.inertia_error"),
    ],
)
def test_whole_numbers_beyond_a_float_are_named(call: Any, field: str) -> None:
    refused(call, field, "too large for a float")


def test_gymnasium_seeds_are_checked_by_name_and_numpy_integers_accepted() -> None:
    gym = pytest.importorskip("gymnasium")
    del gym
    from uamgpr.gym import AttitudeEnv

    env = AttitudeEnv(uamgpr.scenarios.get("case1").with_(duration=0.05), "rates")
    for seed in (True, -1, 1.0, "3", 2**63):
        refused(lambda: env.reset(seed=seed), "seed")
    a, _ = env.reset(seed=np.uint8(3))
    b, _ = env.reset(seed=3)
    np.testing.assert_array_equal(a, b)


def test_theta_is_named_for_a_log_hyperparameter_the_gp_refuses() -> None:
    x = np.linspace(0.0, 1.0, 8).reshape(-1, 1)
    gp = uamgpr.GaussianProcess(optimize=False).fit(x, np.sin(3.0 * x[:, 0]))
    for value in (800.0, -800.0):
        refused(lambda: gp.log_marginal_likelihood(np.full(gp.theta_.shape, value)), "theta", "log hyperparameters")
    # θ within range is the value scikit-learn's convention gives at the fitted θ.
    assert gp.log_marginal_likelihood(gp.theta_) == pytest.approx(gp.log_marginal_likelihood_value_, rel=1e-12)


def test_a_nan_in_a_re_signed_model_file_names_its_key(tmp_path: Path) -> None:
    x = np.linspace(0.0, 1.0, 8).reshape(-1, 1)
    path = tmp_path / "m.json"
    uamgpr.GaussianProcess(optimize=False).fit(x, np.sin(3.0 * x[:, 0]), context=context(1)).save(path)
    header, body = path.read_bytes().split(b"\n", 1)
    payload = json.loads(body)
    key = next(k for k, v in payload.items() if isinstance(v, list) and v and isinstance(v[0], float))
    payload[key][0] = float("nan")
    # Re-signed by hand (the writer refuses NaN): the size and hash match, the value is NaN.
    text = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode() + b"\n"
    head = json.loads(header) | {"bytes": len(text), "sha256": hashlib.sha256(text).hexdigest()}
    path.write_bytes(json.dumps(head, sort_keys=True).encode() + b"\n" + text)
    with pytest.raises(ModelFileError, match=rf"'s {key}\[0\] is NaN, which is not a valid number"):
        uamgpr.GaussianProcess.load(path)


def test_a_cutoff_above_nyquist_says_it_is_the_period() -> None:
    for dt in (0.5, 2.0, 1e308):
        refused(lambda: Estimator.indi(VehicleParams(), dt), "cutoff_hz", r"Nyquist frequency 1/\(2 dt\)")
    # 1/(2 dt) = 50 Hz at dt = 10 ms: 49 Hz is designed, 50 Hz is not.
    Estimator.indi(VehicleParams(), 0.01, cutoff_hz=49.0)
    refused(lambda: Estimator.indi(VehicleParams(), 0.01, cutoff_hz=50.0), "cutoff_hz", "Nyquist")


def test_an_allocator_names_its_own_method_argument() -> None:
    for method in ("", "bogus", "SATURATION_AWARE"):
        refused(lambda: uamgpr.Allocator(VehicleParams(), method=method), "method")
        refused(lambda: uamgpr.Autopilot(VehicleParams(), allocation=method), "allocation")


@pytest.mark.parametrize(
    "field, value, names",
    [
        ("torque_coefficient", 1e-300, "params"),
        ("coaxial_efficiency", 5e-324, "params"),
        ("gravity", 1.7976931348623157e308, "gravity"),
        ("mass", 1e308, "mass"),
        ("actuator_time_constant", 5e-324, "actuator_time_constant"),
    ],
)
def test_a_vehicle_that_overflows_or_cannot_allocate_is_named(field: str, value: float, names: str) -> None:
    def build() -> None:
        uamgpr.Autopilot(VehicleParams(**{field: value}))

    e = refused(build, names)
    assert field in str(e)  # the message names the coefficient too


def test_a_time_constant_whose_reciprocal_overflows_is_refused_at_once() -> None:
    refused(lambda: uamgpr.AutopilotGains(tau_inner=(0.1, 0.1, 5e-324)), "tau_inner[2]", "overflows")


@pytest.mark.parametrize(
    "argument, step",
    [
        ("rates", dict(rates=[0.0, 0.0, 1.7976931348623157e308])),
        ("disturbance_estimate", dict(disturbance_estimate=[1.7976931348623157e308, 0.0, 0.0])),
        ("command", dict(command=[1.7976931348623157e308, 0.0, 0.0])),
    ],
)
def test_an_overflowing_command_names_the_input(argument: str, step: dict[str, Any]) -> None:
    ap = uamgpr.Autopilot(VehicleParams())
    kwargs = dict(euler=ZERO, rates=ZERO, velocity=ZERO, command=ZERO) | step
    refused(lambda: ap.step(**kwargs), argument, "overflows")


def test_step_commands_beyond_the_euler_limit_are_refused() -> None:
    refused(lambda: uamgpr.StepCommand(0.3, pitch=1e308), "steps.pitch", "85 deg")
    refused(lambda: uamgpr.StepCommand.degrees(0.3, roll=-86.0), "steps.roll", "85 deg")
    assert uamgpr.StepCommand.degrees(0.3, roll=84.9).roll == pytest.approx(np.radians(84.9))


def test_a_payload_released_from_afar_names_its_position() -> None:
    release = uamgpr.PayloadChange(time=0.3, mass=-10.0, position=(0.0, 100.0, 0.0))
    sc = uamgpr.scenarios.get("case1").with_(duration=0.5, events=(release,))
    refused(lambda: uamgpr.simulate(sc), "position", "t = 0.3")


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("low = -0.3\nhigh = 0.3", "low = -5.0\nhigh = 0.3", "dispersions[0].low"),
        ("low = -0.3\nhigh = 0.3", "low = -0.3\nhigh = 2.0", None),  # inertia may grow
        ("weights = [0.8, 0.2]", "weights = [1e308, 1e308]", "dispersions[3].weights"),
        ('values = ["saturation_aware", "pseudo_inverse"]', 'values = ["saturation_aware", "magic"]',
         "dispersions[3].values"),
        ('dist = "uniform"', "dist = [1.0, 2.0]", "dispersions[0].dist"),
        ('dist = "uniform"', "dist = { a = 1 }", "dispersions[0].dist"),
    ],
)  # fmt: skip
def test_a_dispersion_that_can_draw_a_refused_value_is_refused_at_load(old: str, new: str, field: str | None) -> None:
    text = EXAMPLE_SPEC.replace(old, new)
    assert text != EXAMPLE_SPEC
    if field is None:
        assert Campaign.from_toml(text).dispersions[0].high == 2.0
        return
    with pytest.raises(ParameterError) as raised:
        Campaign.from_toml(text)
    assert raised.value.field.startswith(field), raised.value


def test_a_run_id_out_of_range_is_refused_by_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = EXAMPLE_SPEC.replace('controllers = ["baseline", "observer", "gpr"]', 'controllers = ["baseline"]')
    text = text.replace("runs = 200", "runs = 1")
    text = text[: text.index("[models]")] + text[text.index("[report]") :]  # no models for the baseline
    out = tmp_path / "store"
    Campaign.from_toml(text).run(out=out)
    replay = tmp_path / "replay.npz"
    for run_id in (10**60, 10**7):
        code = main(["campaign", "replay", str(out), str(run_id), "--controller", "baseline", "--out", str(replay)])
        err = capsys.readouterr().err
        assert code != 0 and "RUN_ID must be within 0..9999999" in err and "Traceback" not in err, err
    assert sqlite3.connect(out / "campaign.sqlite").execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 1
    assert not replay.exists()


def test_sensor_errors_are_bounded_by_one_radian_in_their_unit() -> None:
    # 1 rad = 57.2958 deg: just under is a (terrible) sensor, just over is refused by name.
    uamgpr.Sensors(gyro_noise_density=57.29, gyro_bias_random_walk=57.29, attitude_noise=57.29)
    for field in ("gyro_noise_density", "gyro_bias_random_walk", "attitude_noise"):
        refused(lambda: uamgpr.Sensors(**{field: 57.3}), f"sensors.{field}", "at most 57.3")
    for value in (1.7976931348623157e308, -60.0):
        refused(lambda: uamgpr.Sensors(attitude_bias=(0.0, value, 0.0)), "sensors.attitude_bias[1]", "ADIS16470")


def test_every_command_line_argument_says_what_it_is() -> None:
    import argparse

    from uamgpr.cli import _parser

    missing = []

    def walk(parser: argparse.ArgumentParser, path: str) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, f"{path} {name}")
            elif not isinstance(action, (argparse._HelpAction, argparse._VersionAction)) and not action.help:
                missing.append(f"{path} {'/'.join(action.option_strings) or action.dest}")

    walk(_parser()[0], "uamgpr")
    assert not missing, f"arguments without a help text: {missing}"


def test_an_input_at_the_gps_scale_floor_is_reported() -> None:
    import warnings

    x = np.c_[np.linspace(0.0, 1.0, 10), 0.1 + 1e-10 * np.arange(10), np.full(10, 3.0)]
    with pytest.warns(uamgpr.GPScaleFloorWarning, match=r"X\[:, 1\] varies by a standard deviation of 2.87e-10") as w:
        gp = uamgpr.GaussianProcess(optimize=False).fit(x, np.sin(x[:, 0]))
    assert len(w) == 1  # the constant column is not warned about, the varying one is not floored
    np.testing.assert_array_equal(gp.input_scale_[1:], [1.0, 1.0])  # both standardised as constants
    assert gp.input_scale_[0] == pytest.approx(np.std(x[:, 0]), rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error", uamgpr.GPScaleFloorWarning)
        uamgpr.GaussianProcess(optimize=False).fit(x[:, :1] * 1e-6, np.sin(x[:, 0]))  # small but above the floor
