"""Small single-axis steps against the linear cascade of the two first-order loops and
the actuator lag, discretised independently with a zero-order hold (scipy's expm)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

import uamgpr


def linear_cascade(tau_outer: float, tau_inner: float, tau_a: float, dt: float, n: int, step: float) -> np.ndarray:
    """Angle history of: angle' = rate, rate' = a, tau_a a' = a_cmd - a, with the
    sampled law a_cmd = (( step - angle)/tau_outer - rate)/tau_inner held for dt."""
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau_a]])
    b = np.array([[0.0], [0.0], [1.0 / tau_a]])
    m = expm(np.block([[a, b], [np.zeros((1, 4))]]) * dt)
    ad, bd = m[:3, :3], m[:3, 3]
    x = np.zeros(3)
    out = np.empty(n)
    for k in range(n):
        out[k] = x[0]
        u = ((step - x[0]) / tau_outer - x[1]) / tau_inner
        x = ad @ x + bd * u
    return out


@pytest.mark.parametrize("axis", [0, 1, 2], ids=["roll", "pitch", "yaw"])
def test_small_step_matches_linear_cascade(axis: int) -> None:
    step = np.radians(1.0)
    angles = [0.0, 0.0, 0.0]
    angles[axis] = step
    gains = uamgpr.AutopilotGains(tau_outer=(0.5, 0.4, 0.6), tau_inner=(0.1, 0.08, 0.12))
    scenario = uamgpr.Scenario(
        steps=(uamgpr.StepCommand(0.0, *angles),), duration=3.0, gains=gains
    )
    result = uamgpr.simulate(scenario)
    expected = linear_cascade(
        gains.tau_outer[axis],
        gains.tau_inner[axis],
        scenario.vehicle.actuator_time_constant,
        1.0 / scenario.rate_hz,
        len(result.t),
        step,
    )
    # A single-axis step keeps the kinematics exactly linear (the other angles and rates
    # stay zero), so only RK4's truncation separates the two: the fastest mode, the
    # rotor lag, has h = dt/τ_a = 0.1 and a local RK4 error of h⁵/120 ≈ 1e-7 of its
    # amplitude, which two integrations reduce to below 1e-8 of the step.
    np.testing.assert_allclose(result.euler[:, axis], expected, rtol=0, atol=1e-8 * step)
    others = [i for i in range(3) if i != axis]
    assert np.abs(result.euler[:, others]).max() < 1e-12
    # The response is a real transient, not a trivially matched constant.
    assert expected[len(expected) // 10] < 0.9 * step < expected[-1]
