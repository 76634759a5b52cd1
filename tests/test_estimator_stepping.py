"""Estimators stepped from Python (estimate → control → allocate → update) reproduce the
core's closed loop sample by sample, and estimate() has no side effect."""

from __future__ import annotations

import numpy as np
import pytest

import uamgpr


def test_stepping_by_hand_reproduces_the_flight_of_simulate() -> None:
    sc = uamgpr.scenarios.get("case2_plus30").with_(duration=3.0)
    obs = uamgpr.Estimator.observer(sc.vehicle, [30.0, 30.0, 30.0])
    flight = uamgpr.simulate(sc, obs)
    ap = sc.autopilot()
    dt = 1.0 / sc.rate_hz
    for k in range(len(flight.t)):
        m = (flight.measured_euler[k], flight.measured_rates[k], flight.velocity[k], flight.command[k])
        again = obs.estimate(*m, time=flight.t[k])
        out = ap.step(*m, estimator=obs, dt=dt, time=flight.t[k])
        np.testing.assert_array_equal(out.estimate, flight.estimate[k])
        np.testing.assert_array_equal(again[0], out.estimate)  # estimate() changed nothing
        np.testing.assert_array_equal(out.throttle, flight.throttle[k])
    # A flight starts from the configuration, whatever the live state.
    np.testing.assert_array_equal(uamgpr.simulate(sc, obs).estimate, flight.estimate)
    obs.reset()
    first = ap.step(*(flight.measured_euler[0], flight.measured_rates[0], flight.velocity[0], flight.command[0]),
                    estimator=obs, dt=dt)  # fmt: skip
    np.testing.assert_array_equal(first.estimate, flight.estimate[0])


def test_update_without_estimate_and_exclusive_arguments() -> None:
    obs = uamgpr.Estimator.observer(uamgpr.VehicleParams())
    with pytest.raises(uamgpr.ParameterError) as info:
        obs.update([0.0, 0.0, 0.0], 1e-3)
    assert info.value.field == "update"
    ap = uamgpr.Autopilot(uamgpr.VehicleParams())
    zero = [0.0, 0.0, 0.0]
    with pytest.raises(uamgpr.ParameterError) as info:
        ap.step(zero, zero, zero, zero, zero, estimator=obs, dt=1e-3)
    assert info.value.field == "disturbance_estimate"
    with pytest.raises(uamgpr.ParameterError) as info:
        ap.step(zero, zero, zero, zero, estimator=obs)
    assert info.value.field == "dt"
