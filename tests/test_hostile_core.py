"""Hostile input against the vehicle, autopilot, allocator and flight entry points: every
case ends in a uamgpr exception naming the field (never a Rust panic, a hang or garbage),
or in a correct result. Resource bounds are checked before anything is allocated."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import uamgpr
from uamgpr import ParameterError

# Values that are not real numbers, or not finite ones (None is the documented default).
NOT_REAL = [
    "320", b"abc", bytearray(b"x"), True, 1 + 2j, np.complex128(1 + 1j), np.complex64(2), object(), {"a": 1},
    [1.0, "x"], np.array(["a", "b", "c"]), np.array([1 + 1j, 2, 3]), np.array([True, False, True]),
]  # fmt: skip
NON_FINITE = [math.nan, math.inf, -math.inf]


def _assert_clean(err: BaseException) -> None:
    assert isinstance(err, uamgpr.UamgprError) or type(err) is TypeError, type(err)
    assert "PanicException" not in type(err).__name__


@pytest.mark.parametrize("value", NOT_REAL + NON_FINITE)
@pytest.mark.parametrize("field", ["mass", "inertia", "arm", "thrust_max", "gravity"])
def test_vehicle_params_refuse_non_numbers_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ParameterError) as info:
        uamgpr.VehicleParams(**{field: value})  # type: ignore[arg-type]
    assert info.value.field.startswith(field), info.value
    assert info.value.problem and str(info.value).startswith(info.value.field)


def test_complex_and_bytes_are_not_cast_silently() -> None:
    with pytest.raises(ParameterError, match="^inertia must be real numbers, not complex"):
        uamgpr.VehicleParams(inertia=np.array([40 + 1j, 240, 220]))
    with pytest.raises(ParameterError, match="^inertia must be real numbers, not bytes"):
        uamgpr.VehicleParams(inertia=b"abc")  # type: ignore[arg-type]
    ap = uamgpr.Autopilot(uamgpr.VehicleParams())
    for arg in ("euler", "rates", "velocity", "command", "disturbance_estimate"):
        kwargs: dict[str, object] = {"euler": [0, 0, 0], "rates": [0, 0, 0], "velocity": [0, 0, 0], "command": [0, 0, 0]}
        kwargs[arg] = [0.1 + 1j, 0, 0]
        with pytest.raises(ParameterError) as info:
            ap.step(**kwargs)  # type: ignore[arg-type]
        assert info.value.field == arg


def test_with_inertia_scaled_refuses_an_overflow() -> None:
    with pytest.raises(ParameterError, match="^factor "):
        uamgpr.VehicleParams().with_inertia_scaled(1e307)
    with pytest.raises(ParameterError, match="^factor "):
        uamgpr.VehicleParams().with_inertia_scaled("2")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"failed_rotors": [9]}, "failed_rotors[0]"),
        ({"failed_rotors": [-1]}, "failed_rotors[0]"),
        ({"failed_rotors": [1.0]}, "failed_rotors[0]"),
        ({"failed_rotors": "12"}, "failed_rotors"),
        ({"failed_rotors": [1, 2, 3, 4, 5, 6]}, "failed_rotors"),
    ],
)
def test_allocator_failed_rotors(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ParameterError) as info:
        uamgpr.Allocator(uamgpr.VehicleParams(), **kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_allocator_without_counter_torque_blames_the_coefficient() -> None:
    with pytest.raises(ParameterError) as info:
        uamgpr.Allocator(uamgpr.VehicleParams(torque_coefficient=0.0))
    assert info.value.field == "torque_coefficient"


def test_allocate_many_names_the_shape() -> None:
    alloc = uamgpr.Allocator(uamgpr.VehicleParams())
    with pytest.raises(ParameterError, match=r"^wrenches must have shape \(n, 4\), got \[4\]"):
        alloc.allocate_many(np.zeros(4))


def test_a_batch_over_its_budget_is_refused_before_anything_is_allocated() -> None:
    """Issue 22: this used to abort the interpreter ("memory allocation of N bytes
    failed"). A broadcast view has the rows without the memory, so only a check made
    before the copy can refuse it."""
    alloc = uamgpr.Allocator(uamgpr.VehicleParams())
    budget = uamgpr._core.MAX_BATCH_ROWS
    huge = np.broadcast_to(np.array([-3000.0, 0.0, 0.0, 0.0]), (budget + 1, 4))
    with pytest.raises(ParameterError, match=rf"^wrenches has {budget + 1} rows, more than the budget of {budget} rows") as info:
        alloc.allocate_many(huge)
    assert info.value.field == "wrenches"
    # Within the budget it allocates, row by row as allocate() does.
    few = alloc.allocate_many(huge[:3])
    np.testing.assert_array_equal(few[0], alloc.allocate(-3000.0, (0.0, 0.0, 0.0)).throttle)


def test_a_series_over_its_budget_names_the_duration() -> None:
    """Issue 22: ``gyro_errors(1e5, 1e-3)`` asked for 2.4 GB and aborted; the budget is a
    flight's (DEFAULT_MAX_SAMPLES samples), checked before the series is allocated, and
    the error names the input (the duration), the size asked and the budget."""
    budget = uamgpr.DEFAULT_MAX_SAMPLES
    sensors, turbulence = uamgpr.Sensors.adis16470(seed=1), uamgpr.Turbulence()
    for series in (sensors.gyro_errors, turbulence.series):
        with pytest.raises(ParameterError, match=rf"^duration asks for 100000000 samples of dt = 0.001 s, more than the budget of {budget}") as info:
            series(1e5, 1e-3)
        assert info.value.field == "duration"
        with pytest.raises(ParameterError, match=r"^duration is shorter than one sample of dt = 0.001 s"):
            series(1e-4, 1e-3)
        with pytest.raises(ParameterError, match=r"^dt must be strictly positive"):
            series(1.0, 0.0)
    # The length is round(duration / dt) with halves to even, as Python rounds.
    assert turbulence.series(2.5, 1.0).shape == (round(2.5), 3) == (2, 3)
    assert turbulence.series(3.5, 1.0).shape == (round(3.5), 3) == (4, 3)
    assert sensors.gyro_errors(budget * 1e-3, 1e-3)[0].shape == (budget, 3)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"duration": 1e6}, "duration"),
        ({"duration": 1e300}, "duration"),
        ({"rate_hz": 1e12}, "duration"),
        ({"duration": 1e-6}, "duration"),
        ({"duration": 0.002, "substeps": 2**31}, "substeps"),
    ],
)
def test_flights_too_large_or_too_short_are_refused_before_flying(changes: dict[str, object], field: str) -> None:
    with pytest.raises(ParameterError) as info:
        uamgpr.simulate(uamgpr.scenarios.get("case1").with_(**changes))
    assert info.value.field == field


def test_max_samples_can_be_raised() -> None:
    sc = uamgpr.scenarios.get("case1").with_(duration=0.5)
    with pytest.raises(ParameterError, match="max_samples"):
        uamgpr.simulate(sc, max_samples=100)
    assert uamgpr.simulate(sc, max_samples=500).t.shape == (500,)


def test_scenario_validation_at_construction() -> None:
    for kwargs, field in [
        ({"failed_rotors": (9,)}, "failed_rotors[0]"),
        ({"allocation": "foo"}, "allocation"),
        ({"vehicle": None}, "vehicle"),
        ({"gains": "fast"}, "gains"),
        ({"duration": math.nan}, "duration"),
        ({"substeps": 1.5}, "substeps"),
        ({"steps": (uamgpr.StepCommand(1.0), uamgpr.StepCommand(0.5))}, "steps"),
    ]:
        with pytest.raises(ParameterError) as info:
            uamgpr.Scenario(**kwargs)  # type: ignore[arg-type]
        assert info.value.field == field, (kwargs, info.value)


def test_unsorted_command_times_are_refused_by_the_core() -> None:
    sc = uamgpr.scenarios.get("case1")
    with pytest.raises(ParameterError, match="^commands must be sorted by time"):
        uamgpr._core.simulate(
            sc.plant, sc.autopilot(), disturbance=(0, 0, 0), command_times=[1.0, 0.0],
            command_euler=[[0.1, 0, 0], [0.2, 0, 0]], duration=1.0, dt=1e-3,
        )  # fmt: skip


def test_a_diverging_flight_says_when_and_what() -> None:
    # A disturbance beyond the roll authority: the roll runs away past the Euler limit.
    sc = uamgpr.scenarios.get("case1").with_(disturbance=uamgpr.Disturbance((1e3, 0.0, 0.0)))
    with pytest.raises(uamgpr.SingularityError, match=r"^roll angle beyond ±85 deg \(at t = 0\.\d{4} s\)") as info:
        uamgpr.simulate(sc)
    assert info.value.field == "roll"
    # One so large that the state overflows within a step: which part, and when.
    sc = sc.with_(disturbance=uamgpr.Disturbance((1e308, 0.0, 0.0)))
    with pytest.raises(uamgpr.DivergenceError, match=r"the plant's \w+ became NaN or infinite \(at t = \d\.\d{4} s\)"):
        uamgpr.simulate(sc)


def test_parameter_error_is_structured_and_pickles() -> None:
    err = ParameterError("turbulence.altitude", "must be within 3.048..304.8 m")
    assert (err.field, err.problem) == ("turbulence.altitude", "must be within 3.048..304.8 m")
    assert str(err) == "turbulence.altitude must be within 3.048..304.8 m"
    back = pickle.loads(pickle.dumps(err))
    assert (back.field, back.problem, str(back)) == (err.field, err.problem, str(err))
    assert ParameterError("mass must be strictly positive").field == "mass"


anything = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
    st.binary(max_size=5), st.complex_numbers(), st.lists(st.floats(), max_size=5),
    st.lists(st.integers(-10, 10), max_size=9),
)  # fmt: skip


@settings(max_examples=300, deadline=None)
@given(anything, anything, anything, anything)
def test_autopilot_step_any_input(euler: object, rates: object, velocity: object, command: object) -> None:
    ap = uamgpr.Autopilot(uamgpr.VehicleParams())
    try:
        out = ap.step(euler, rates, velocity, command)  # type: ignore[arg-type]
    except BaseException as err:  # noqa: BLE001 - the point is what escapes
        _assert_clean(err)
        return
    assert np.all(np.isfinite(out.throttle)) and np.all((out.throttle >= 0) & (out.throttle <= 1))


@settings(max_examples=200, deadline=None)
@given(st.dictionaries(
    st.sampled_from(["mass", "inertia", "arm", "actuator_time_constant", "thrust_max", "coaxial_efficiency",
                     "torque_coefficient", "gravity"]),
    anything, max_size=3,
))  # fmt: skip
def test_vehicle_params_any_input(kwargs: dict[str, object]) -> None:
    try:
        p = uamgpr.VehicleParams(**kwargs)  # type: ignore[arg-type]
    except BaseException as err:  # noqa: BLE001
        _assert_clean(err)
        return
    assert p.mass > 0 and min(p.inertia) > 0 and math.isfinite(p.gravity)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(min_value=-1e300, max_value=1e300) | st.sampled_from([math.nan, math.inf, 0.0, 1e-320]),
    st.floats(min_value=-1e12, max_value=1e12) | st.sampled_from([math.nan, 0.0]),
)
def test_scenario_duration_and_rate_any_magnitude(duration: float, rate_hz: float) -> None:
    try:
        sc = uamgpr.scenarios.get("case1").with_(duration=duration, rate_hz=rate_hz)
        r = uamgpr.simulate(sc, max_samples=20_000)
    except BaseException as err:  # noqa: BLE001
        _assert_clean(err)
        return
    assert 1 <= r.t.shape[0] <= 20_000 and np.all(np.isfinite(r.euler))


def test_allocator_health_reload_from_python() -> None:
    from conftest import effectiveness_by_hand

    p = uamgpr.VehicleParams()
    alloc = uamgpr.Allocator(p)
    failed = alloc.with_health([0, 1, 1, 1, 1, 1, 1, 1])
    np.testing.assert_array_equal(failed.effectiveness, uamgpr.Allocator(p, failed_rotors=[1]).effectiveness)
    half = alloc.with_health([1, 1, 0.5, 1, 1, 1, 1, 1])
    by_hand = effectiveness_by_hand(p)
    by_hand[:, 2] *= 0.5
    np.testing.assert_allclose(half.effectiveness, by_hand, rtol=1e-14)
    np.testing.assert_allclose(np.asarray(half.effectiveness) @ np.asarray(half.pseudo_inverse), np.eye(4), atol=1e-12)
    assert alloc.health == [1.0] * 8 and half.health[2] == 0.5
    ap = uamgpr.Autopilot(p).with_rotor_health([0, 1, 1, 1, 1, 1, 1, 1])
    assert ap.failed_rotors == [1]
    for bad, field in (([1.0] * 7, "health"), ([1.5] * 8, "health"), ([1, 1, 0, 0, 0, 0, 0, 0], "rotor health")):
        with pytest.raises(ParameterError) as info:
            alloc.with_health(bad)
        assert info.value.field == field
