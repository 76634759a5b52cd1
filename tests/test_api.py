"""The Python API: validation errors that name the field, conversions, step-by-step use."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import uamgpr
from uamgpr import ParameterError, SingularityError


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mass": 0.0}, "mass"),
        ({"mass": math.nan}, "mass"),
        ({"inertia": (40.0, -1.0, 220.0)}, "inertia[1]"),
        ({"inertia": (40.0, 240.0)}, "inertia"),
        ({"inertia": (40.0, math.inf, 220.0)}, "inertia"),
        ({"arm": (2.0, 0.0)}, "arm[1]"),
        ({"actuator_time_constant": -0.01}, "actuator_time_constant"),
        ({"thrust_max": 0.0}, "thrust_max"),
        ({"coaxial_efficiency": 1.5}, "coaxial_efficiency"),
        ({"torque_coefficient": -0.1}, "torque_coefficient"),
    ],
)
def test_bad_vehicle_params_name_the_field(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ParameterError, match=rf"^{re.escape(field)}\s"):
        uamgpr.VehicleParams(**kwargs)  # type: ignore[arg-type]


def test_parameter_error_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="tau_inner"):
        uamgpr.AutopilotGains(tau_inner=(0.1, 0.0, 0.1))


def test_defaults_are_the_paper_and_notes(paper: uamgpr.VehicleParams) -> None:
    assert paper.mass == 320.0 and paper.inertia == (40.0, 240.0, 220.0) and paper.arm == (2.0, 1.0)
    assert paper.actuator_time_constant == 0.01
    gains = uamgpr.AutopilotGains()
    assert gains.tau_outer == (0.5, 0.5, 0.5) and gains.tau_inner == (0.1, 0.1, 0.1)


def test_inputs_of_other_dtypes_and_layouts_are_converted(paper: uamgpr.VehicleParams) -> None:
    ap = uamgpr.Autopilot(paper)
    ref = ap.step([0.1, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.2, 0.0, 0.0])
    ints = ap.step(np.array([0.1, 0, 0], dtype=np.float32), np.zeros(3, dtype=np.int64), (0, 0, 0), [0.2, 0, 0])
    strided = np.zeros((3, 2))
    strided[:, 0] = [0.1, 0.0, 0.0]
    view = ap.step(strided[:, 0], np.zeros(3), np.zeros(3), [0.2, 0.0, 0.0])
    np.testing.assert_allclose(ints.throttle, ref.throttle, rtol=1e-6)
    np.testing.assert_array_equal(view.throttle, ref.throttle)


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (([0.1, 0.0], [0, 0, 0], [0, 0, 0], [0, 0, 0]), "euler"),
        (([0, 0, 0], [0, math.nan, 0], [0, 0, 0], [0, 0, 0]), "rates"),
        (([0, 0, 0], [0, 0, 0], "abc", [0, 0, 0]), "velocity"),
        (([0, 0, 0], [0, 0, 0], [0, 0, 0], [[0, 0, 0]]), "command"),
    ],
)
def test_bad_step_inputs_name_the_field(paper: uamgpr.VehicleParams, args: tuple[object, ...], field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        uamgpr.Autopilot(paper).step(*args)  # type: ignore[arg-type]


def test_euler_singularity_is_a_clear_error(paper: uamgpr.VehicleParams) -> None:
    with pytest.raises(SingularityError, match="pitch"):
        uamgpr.Autopilot(paper).step([0, math.radians(88.0), 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])


def test_autopilot_step_reproduces_the_closed_loop_first_step(paper: uamgpr.VehicleParams) -> None:
    # Flying the autopilot step by step from Python gives what simulate() logs.
    scenario = uamgpr.scenarios.get("case1")
    result = uamgpr.simulate(scenario.with_(duration=0.01))
    ap = scenario.autopilot()
    for k in range(len(result.t)):
        out = ap.step(result.euler[k], result.rates[k], result.velocity[k], result.command[k])
        np.testing.assert_allclose(out.throttle, result.throttle[k], rtol=0, atol=1e-15)
        np.testing.assert_allclose(out.moment_command, result.moment_command[k], rtol=1e-15)


def test_moment_command_is_eq_28_corrected(paper: uamgpr.VehicleParams) -> None:
    # L_c = I_xx (K_p (p_c − p) − d̂_p) − (I_yy − I_zz) q r, with p_c from eq. 13.
    ap = uamgpr.Autopilot(paper)
    euler, rates, d_hat = np.array([0.05, 0.0, 0.0]), np.array([0.1, 0.2, 0.3]), np.array([0.3, -0.2, 0.1])
    cmd = np.array([0.15, 0.0, 0.0])
    out = ap.step(euler, rates, [0, 0, 0], cmd, d_hat)
    ixx, iyy, izz = paper.inertia
    phi = euler[0]
    p_c = (cmd[0] - phi) / 0.5 - rates[2] * np.cos(phi) * np.tan(0.0)
    expected_l = ixx * ((p_c - rates[0]) / 0.1 - d_hat[0]) - (iyy - izz) * rates[1] * rates[2]
    assert out.rate_command[0] == pytest.approx(p_c, rel=1e-12)
    assert out.moment_command[0] == pytest.approx(expected_l, rel=1e-12)
    assert out.thrust_command == pytest.approx(-320.0 * 9.81 / np.cos(phi), rel=1e-12)


def test_scenario_validation() -> None:
    with pytest.raises(ParameterError, match="duration"):
        uamgpr.Scenario(duration=-1.0)
    with pytest.raises(ParameterError, match="sorted"):
        uamgpr.Scenario(steps=(uamgpr.StepCommand(1.0), uamgpr.StepCommand(0.0)))
    with pytest.raises(ParameterError, match="unknown"):
        uamgpr.scenarios.get("case9")
    with pytest.raises(ParameterError, match="allocation"):
        uamgpr.simulate(uamgpr.Scenario(allocation="magic"))


def test_result_arrays_have_documented_shapes() -> None:
    result = uamgpr.simulate(uamgpr.scenarios.get("case1").with_(duration=0.5))
    n = 500
    assert result.t.shape == (n,) and result.throttle.shape == (n, 8) and result.unallocated.shape == (n, 4)
    for name in ("euler", "rates", "command", "disturbance", "estimate"):
        assert getattr(result, name).shape == (n, 3)
        assert getattr(result, name).dtype == np.float64
    assert ((result.throttle >= 0) & (result.throttle <= 1)).all()
