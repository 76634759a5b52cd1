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


def _rate_command_by_hand(euler: np.ndarray, rates: np.ndarray, command: np.ndarray, tau: float) -> np.ndarray:
    """Eqs. 13-21 derived independently: ask for the Euler-angle rates of the desired
    first-order error dynamics (eqs. 10-12; the yaw error wrapped to (−π, π]) and solve
    each row of the kinematics (eqs. 3-5), ė = W(φ, θ) ω, for its own rate, holding the
    other rates at their measured values (the paper's bias terms p_b, q_b, r_b)."""
    phi, theta, _ = euler
    W = np.array(
        [
            [1.0, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
            [0.0, np.cos(phi), -np.sin(phi)],
            [0.0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)],
        ]
    )
    error = command - euler
    error[2] = np.angle(np.exp(1j * error[2]))
    wanted = error / tau
    p, q, r = rates
    return np.array(
        [
            (wanted[0] - W[0, 1] * q - W[0, 2] * r) / W[0, 0],
            (wanted[1] - W[1, 2] * r) / W[1, 1],
            (wanted[2] - W[2, 1] * q) / W[2, 2],
        ]
    )


@pytest.mark.parametrize(
    ("euler", "rates", "command"),
    [
        ((0.3, -0.4, 2.9), (0.1, 0.2, -0.3), (0.5, 0.1, -2.9)),  # the yaw error wraps through ±π
        ((-0.7, 0.6, -1.0), (-0.5, 0.4, 0.25), (0.0, 0.0, 0.0)),
        ((0.05, 1.2, 0.0), (0.3, -0.1, 0.2), (0.1, 1.0, 0.3)),  # θ = 69 deg: tan θ ≈ 2.6
    ],
)
def test_autopilot_step_is_eqs_13_to_36_corrected(
    paper: uamgpr.VehicleParams, euler: tuple[float, ...], rates: tuple[float, ...], command: tuple[float, ...]
) -> None:
    """Rate command (eqs. 13-21), moment command (eqs. 28-36 with the errata of the paper
    notes) and collective, against a hand computation at attitudes where every bias
    term of eqs. 19-21 and the gyroscopic terms are nonzero."""
    e, w, c = np.array(euler), np.array(rates), np.array(command)
    d_hat = np.array([0.3, -0.2, 0.1])
    out = uamgpr.Autopilot(paper).step(e, w, [0, 0, 0], c, d_hat)
    w_c = _rate_command_by_hand(e, w, c, tau=0.5)
    np.testing.assert_allclose(out.rate_command, w_c, rtol=1e-12, atol=1e-14)
    # Euler's equations (eq. 2): I ω̇ = M − ω × (I ω), with ω̇ the desired first-order
    # rate dynamics (eqs. 25-27) less the disturbance estimate, so M = I ω̇ + ω × (I ω).
    inertia = np.array(paper.inertia)
    omega_dot = (w_c - w) / 0.1 - d_hat
    moment = inertia * omega_dot + np.cross(w, inertia * w)
    np.testing.assert_allclose(out.moment_command, moment, rtol=1e-12, atol=1e-9)
    assert out.thrust_command == pytest.approx(-paper.mass * paper.gravity / (np.cos(e[0]) * np.cos(e[1])), rel=1e-12)
    # The attitude-dependent gains and bias terms matter here: the plain proportional
    # command (e_c − e)/τ (yaw error wrapped) is far from it.
    plain = (c - e) / 0.5
    plain[2] = np.angle(np.exp(1j * (c[2] - e[2]))) / 0.5
    assert np.max(np.abs(out.rate_command - plain)) > 0.05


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


@pytest.mark.parametrize(("gain", "field"), [("abc", "gain"), ([1.0, 2.0], "gain"), ([1.0, -1.0, 1.0], "gain[1]")])
def test_an_observer_gain_error_names_the_argument_as_python_spells_it(
    paper: uamgpr.VehicleParams, gain: object, field: str
) -> None:
    """Estimator.observer(model, gain=...): the field is the argument's name, gain (it
    said observer_gain, which no Python signature has)."""
    with pytest.raises(uamgpr.ParameterError) as raised:
        uamgpr.Estimator.observer(paper, gain=gain)
    assert raised.value.field == field
