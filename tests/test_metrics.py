"""The one metrics path (issue 17): ``uamgpr.sim.metrics`` reduces a flight's histories
through the core's reducer, the same code campaigns reduce flights with while they fly;
here it is held against an independent numpy implementation over boolean masks
(``reference_metrics``), on flights that exercise every metric: steps, saturation, a
failed rotor known from the start and one detected in flight, turbulence, an estimator,
a disturbance change that is recovered from and one that is not."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference_metrics as reference

import uamgpr
from uamgpr.metrics import change_metrics, flight_metrics, saturation_fraction
from uamgpr.reproduce import case_scenario


def close(got: object, want: object, where: str) -> None:
    if isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for g, w in zip(got, want):
            close(g, w, where)
        return
    if want is None:  # a recovery that never came
        assert got is None, where
        return
    assert isinstance(got, float) and isinstance(want, float), where
    if math.isnan(want):
        assert math.isnan(got), where
    else:
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12), where


@pytest.mark.parametrize(
    "name", ["case1", "case2_plus30", "rotor_failure", "rotor_failure_midflight", "turbulence", "payload_drop"]
)
def test_flight_metrics_are_the_numpy_reference(name: str) -> None:
    sc = uamgpr.scenarios.get(name)
    nominal = uamgpr.simulate(sc.disturbance_free())
    for est in (None, uamgpr.Estimator.observer(sc.vehicle)):
        flight = uamgpr.simulate(sc, est)
        for nom in (nominal, None):
            got = flight_metrics(flight, nom, est is not None)
            want = reference.flight_metrics(flight, nom, est is not None)
            assert {a: set(m) for a, m in got.items()} == {a: set(m) for a, m in want.items()}
            for axis in want:
                for key in want[axis]:
                    close(got[axis][key], want[axis][key], f"{name} {axis} {key}")
        assert saturation_fraction(flight) == pytest.approx(reference.saturation_fraction(flight), abs=1e-15)


def test_the_metrics_see_what_they_measure() -> None:
    # Case 1 without compensation keeps the bias τ_o τ_i d = 2.5 deg in roll and pitch
    # (the paper notes' closed form); the reduced steady error shows it.
    sc = uamgpr.scenarios.get("case1")
    m = flight_metrics(uamgpr.simulate(sc), None)
    d = math.radians(50.0)
    bias = math.degrees(sc.gains.tau_outer[0] * sc.gains.tau_inner[0] * d)
    assert m["roll"]["steady_state_error_deg"] == pytest.approx(bias, rel=0.02)
    assert m["yaw"]["steady_state_error_deg"] < 0.01


def test_the_throttle_rate_is_the_actuator_activity() -> None:
    # Hover without commands or disturbance: the throttles never move. Case 1's steps move
    # them; gyro and attitude noise on top make them work harder.
    hover = uamgpr.scenarios.get("case1").disturbance_free().with_(steps=(), duration=2.0)
    assert flight_metrics(uamgpr.simulate(hover))["roll"]["throttle_rate_rms_per_s"] == 0.0
    sc = uamgpr.scenarios.get("case1")
    quiet = flight_metrics(uamgpr.simulate(sc, uamgpr.Estimator.observer(sc.vehicle)))
    noisy_sc = sc.with_(sensors=uamgpr.Sensors.adis16470(seed=1))
    noisy = flight_metrics(uamgpr.simulate(noisy_sc, uamgpr.Estimator.observer(sc.vehicle)))
    assert noisy["roll"]["throttle_rate_rms_per_s"] > 2.0 * quiet["roll"]["throttle_rate_rms_per_s"] > 0.0
    # The same for every axis, like the saturation fraction.
    assert len({noisy[a]["throttle_rate_rms_per_s"] for a in ("roll", "pitch", "yaw")}) == 1


@pytest.mark.parametrize("controller", ["baseline", "observer", "gpr_like_oracle"])
def test_change_metrics_are_the_numpy_reference(controller: str) -> None:
    sc = case_scenario("disturbance_change")
    est = {
        "baseline": None,
        "observer": uamgpr.Estimator.observer(sc.vehicle),
        # Knows the old disturbance only: never recovers on the changed axes.
        "gpr_like_oracle": uamgpr.Estimator.oracle(sc.disturbance.rate),
    }[controller]
    flight = uamgpr.simulate(sc, est)
    change = sc.events[0].time
    got = change_metrics(flight, change, est is not None)
    want = reference.change_metrics(flight, change, est is not None)
    assert {a: set(m) for a, m in got.items()} == {a: set(m) for a, m in want.items()}
    for axis in want:
        for key in want[axis]:
            close(got[axis][key], want[axis][key], f"{controller} {axis} {key}")
    recovery = [got[a]["recovery_time_s"] for a in ("roll", "pitch", "yaw")]
    if controller == "observer":
        assert all(r is not None for r in recovery) and 0.0 < max(recovery) < 2.0  # type: ignore[type-var]
    if controller == "gpr_like_oracle":
        # Still outside the band at the end on the axes whose disturbance changed: never.
        changed = np.flatnonzero(np.asarray(sc.events[0].rate) != np.asarray(sc.disturbance.rate))
        assert changed.size and all(recovery[i] is None for i in changed), recovery
    # A change after the flight: nothing to recover from.
    late = change_metrics(flight, 1e3, est is not None)
    assert all(m["recovery_time_s"] == 0.0 for m in late.values())
    np.testing.assert_equal(
        [m["recovery_time_s"] for m in late.values()],
        [m["recovery_time_s"] for m in reference.change_metrics(flight, 1e3).values()],
    )
