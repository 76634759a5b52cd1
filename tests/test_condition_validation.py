"""Flight conditions are validated once, by the core (issue 17, item 2): each condition's
bad input raises ParameterError naming the full path, with the core's words for the
problem; the W20 and altitude tables come from the core; the native configuration is
hidden from equality, repr, pickling and TOML."""

from __future__ import annotations

import math
import pickle
import re
from dataclasses import fields
from pathlib import Path

import pytest

import uamgpr
from uamgpr import _core
from uamgpr.errors import ParameterError
from uamgpr.sim import conditions
from uamgpr.sim.conditions import (
    DisturbanceChange,
    Gust,
    PayloadChange,
    RotorAero,
    RotorFault,
    Sensors,
    Turbulence,
    Wind,
)

NAN = float("nan")
INF = float("inf")

# The core's words (uam_core::Problem::describe); Python's own checks say "must be >= 0.0,
# got -1.0" and "must be within 0..64, got 65", never these.
NOT_FINITE = "is NaN or infinite"
NEGATIVE = "must not be negative"
NOT_POSITIVE = "must be strictly positive"
OUT_OF_RANGE = "is outside the allowed range"

# (id, construction, full path, the core's problem at the start of the message)
CORE_REFUSES = [
    ("wind_nan", lambda: Wind(1.0, NAN, 0.0), "wind.east", NOT_FINITE),
    ("gust_onset_inf", lambda: Gust(INF, (1.0, 0.0, 0.0)), "gust.onset", NOT_FINITE),
    ("gust_amplitude_nan", lambda: Gust(0.0, (1.0, 0.0, NAN)), "gust.amplitude[2]", NOT_FINITE),
    ("gust_length_component", lambda: Gust(0.0, (1.0, 0.0, 0.0), (30.0, 0.0, 30.0)), "gust.length[1]", NOT_POSITIVE),
    ("gust_length_one_number", lambda: Gust(0.0, (1.0, 0.0, 0.0), -1.0), "gust.length", NOT_POSITIVE),
    ("gust_speed_negative", lambda: Gust(0.0, (1.0, 0.0, 0.0), speed=-1.0), "gust.speed", NOT_POSITIVE),
    ("turbulence_altitude_low", lambda: Turbulence(altitude=1.0), "turbulence.altitude", OUT_OF_RANGE),
    ("turbulence_altitude_nan", lambda: Turbulence(altitude=NAN), "turbulence.altitude", NOT_FINITE),
    ("turbulence_w20_negative", lambda: Turbulence(-1.0), "turbulence.intensity", NEGATIVE),
    ("turbulence_airspeed_negative", lambda: Turbulence(airspeed=-1.0), "turbulence.airspeed", NEGATIVE),
    ("turbulence_min_airspeed_zero", lambda: Turbulence(min_airspeed=0.0), "turbulence.min_airspeed", NOT_POSITIVE),
    ("turbulence_direction_nan", lambda: Turbulence(direction_deg=NAN), "turbulence.direction_deg", NOT_FINITE),
    ("aero_drag_negative", lambda: RotorAero(rotor_drag=-1.0), "aero.rotor_drag", NEGATIVE),
    ("aero_thrust_zero", lambda: RotorAero(reference_thrust=0.0), "aero.reference_thrust", NOT_POSITIVE),
    ("aero_area_component", lambda: RotorAero(drag_area=(1.0, -2.0, 1.0)), "aero.drag_area[1]", NEGATIVE),
    ("aero_cop_nan", lambda: RotorAero(centre_of_pressure=(0.0, 0.0, NAN)), "aero.centre_of_pressure[2]", NOT_FINITE),
    ("aero_density_inf", lambda: RotorAero(air_density=INF), "aero.air_density", NOT_FINITE),
    ("sensors_noise_negative", lambda: Sensors(gyro_noise_density=-1.0), "sensors.gyro_noise_density", NEGATIVE),
    ("sensors_walk_nan", lambda: Sensors(gyro_bias_random_walk=NAN), "sensors.gyro_bias_random_walk", NOT_FINITE),
    ("sensors_bias_inf", lambda: Sensors(gyro_bias=(0.0, INF, 0.0)), "sensors.gyro_bias[1]", NOT_FINITE),
    ("sensors_attitude_bias_nan", lambda: Sensors(attitude_bias=(NAN, 0.0, 0.0)), "sensors.attitude_bias[0]", NOT_FINITE),
    ("sensors_delay_65", lambda: Sensors(delay_steps=65), "sensors.delay_steps", OUT_OF_RANGE),
    # 1 rad (57.30 deg) in each field's unit is the largest sensor error (MAX_SENSOR_ERROR)
    ("sensors_noise_beyond_1_rad", lambda: Sensors(gyro_noise_density=57.3), "sensors.gyro_noise_density", OUT_OF_RANGE),
    ("sensors_bias_beyond_1_rad", lambda: Sensors(gyro_bias=(0.0, 0.0, -57.3)), "sensors.gyro_bias[2]", OUT_OF_RANGE),
    ("sensors_attitude_noise_1e308", lambda: Sensors(attitude_noise=1e308), "sensors.attitude_noise", OUT_OF_RANGE),
    ("fault_rotor_0", lambda: RotorFault(1.0, 0), "rotor_fault.rotor", OUT_OF_RANGE),
    ("fault_rotor_9", lambda: RotorFault(1.0, 9), "rotor_fault.rotor", OUT_OF_RANGE),
    ("fault_effectiveness", lambda: RotorFault(1.0, 2, effectiveness=1.5), "rotor_fault.effectiveness", OUT_OF_RANGE),
    ("fault_effectiveness_nan", lambda: RotorFault(1.0, 2, effectiveness=NAN), "rotor_fault.effectiveness", NOT_FINITE),
    ("fault_delay_negative", lambda: RotorFault(1.0, 2, detection_delay=-0.1), "rotor_fault.detection_delay", NEGATIVE),
    ("fault_time_nan", lambda: RotorFault(NAN, 2), "rotor_fault.time", NOT_FINITE),
    ("payload_mass_nan", lambda: PayloadChange(1.0, NAN), "payload_change.mass", NOT_FINITE),
    ("payload_position_inf", lambda: PayloadChange(1.0, 2.0, (0.0, INF, 0.0)), "payload_change.position[1]", NOT_FINITE),
    ("change_rate_nan", lambda: DisturbanceChange(1.0, rate=(NAN, 0.0, 0.0)), "disturbance_change.rate[0]", NOT_FINITE),
    ("change_time_inf", lambda: DisturbanceChange(INF, wind=Wind()), "disturbance_change.time", NOT_FINITE),
]


@pytest.mark.parametrize(("case", "make", "path", "problem"), CORE_REFUSES, ids=[c[0] for c in CORE_REFUSES])
def test_the_core_refuses_bad_conditions_naming_the_full_path(case: str, make, path: str, problem: str) -> None:
    with pytest.raises(ParameterError) as err:
        make()
    assert err.value.field == path
    assert err.value.problem.startswith(problem), err.value.problem
    assert str(err.value).startswith(f"{path} {problem}")


# Wrong types: refused in the binding's conversion (or, for a value Python converts
# from degrees, by the type check it needs first), naming the field.
WRONG_TYPES = [
    ("wind_str", lambda: Wind("north"), "wind.north"),  # type: ignore[arg-type]
    ("gust_bool", lambda: Gust(True, (1.0, 0.0, 0.0)), "gust.onset"),
    ("gust_two_numbers", lambda: Gust(0.0, (1.0, 0.0)), "gust.amplitude"),  # type: ignore[arg-type]
    ("gust_shape", lambda: Gust(0.0, (1.0, 0.0, 0.0), shape="square"), "gust.shape"),  # type: ignore[arg-type]
    ("turbulence_name", lambda: Turbulence("extreme"), "turbulence.intensity"),
    ("turbulence_altitude_str", lambda: Turbulence(altitude="high"), "turbulence.altitude"),  # type: ignore[arg-type]
    ("turbulence_seed_float", lambda: Turbulence(seed=1.5), "turbulence.seed"),  # type: ignore[arg-type]
    ("turbulence_seed_negative", lambda: Turbulence(seed=-1), "turbulence.seed"),
    ("turbulence_direction_str", lambda: Turbulence(direction_deg="north"), "turbulence.direction_deg"),  # type: ignore[arg-type]
    ("aero_complex", lambda: RotorAero(flapping=1j), "aero.flapping"),  # type: ignore[arg-type]
    ("sensors_delay_float", lambda: Sensors(delay_steps=1.0), "sensors.delay_steps"),  # type: ignore[arg-type]
    ("sensors_bias_str", lambda: Sensors(gyro_bias="abc"), "sensors.gyro_bias"),  # type: ignore[arg-type]
    ("fault_rotor_float", lambda: RotorFault(1.0, 1.5), "rotor_fault.rotor"),  # type: ignore[arg-type]
    ("payload_mass_str", lambda: PayloadChange(1.0, "heavy"), "payload_change.mass"),  # type: ignore[arg-type]
    ("change_wind_tuple", lambda: DisturbanceChange(1.0, wind=(1.0, 0.0, 0.0)), "disturbance_change.wind"),  # type: ignore[arg-type]
]


@pytest.mark.parametrize(("case", "make", "path"), WRONG_TYPES, ids=[c[0] for c in WRONG_TYPES])
def test_wrong_types_name_the_full_path(case: str, make, path: str) -> None:
    with pytest.raises(ParameterError) as err:
        make()
    assert err.value.field.startswith(path), err.value.field


def test_the_binding_puts_the_core_field_under_the_callers_path() -> None:
    with pytest.raises(ParameterError) as err:
        _core.GustConfig(onset=0.0, amplitude=(1, 0, 0), length=(1, 1, -1), speed=1.0, shape="full", path="gusts[2]")
    assert (err.value.field, err.value.problem) == ("gusts[2].length[2]", NOT_POSITIVE)
    with pytest.raises(ParameterError) as err:
        _core.RotorFaultEvent(time=1.0, rotor=3, health=2.0, detection_delay=0.0, path="events[0]")
    assert err.value.field == "events[0].health" and err.value.problem.startswith(OUT_OF_RANGE)
    with pytest.raises(ParameterError) as err:
        _core.TurbulenceConfig(wind_speed_20ft=1.0, altitude=1.0, airspeed=0.0, min_airspeed=1.0, direction=0.0, seed=0)
    assert str(err.value) == (
        "turbulence.altitude is outside the allowed range: 3.048..304.8 m (10..1000 ft, the low-altitude "
        "Dryden form of MIL-F-8785C)"
    )


def test_a_toml_file_names_the_key_and_its_line_with_the_cores_problem() -> None:
    text = uamgpr.scenarios.get("turbulence").to_toml().replace("altitude = 30.0", "altitude = 1.0")
    with pytest.raises(ParameterError) as err:
        uamgpr.Scenario.from_toml(text)
    m = re.fullmatch(r"turbulence\.altitude \(<toml>, line (\d+)\)", err.value.field)
    assert m, err.value.field
    assert text.splitlines()[int(m.group(1)) - 1].strip() == "altitude = 1.0"
    assert err.value.problem.startswith(OUT_OF_RANGE)
    # A component keeps its index.
    text = uamgpr.scenarios.get("gust").to_toml()
    bad = re.sub(r"amplitude = \[[^\]]*\]", "amplitude = [1.0, nan, 0.0]", text, count=1)
    with pytest.raises(ParameterError) as err:
        uamgpr.Scenario.from_toml(bad)
    assert re.fullmatch(r"gusts\[0\]\.amplitude\[1\] \(<toml>, line \d+\)", err.value.field), err.value.field
    assert err.value.problem == NOT_FINITE


def test_the_tables_come_from_the_core() -> None:
    # The core's constants (MIL-F-8785C: 15, 30, 45 kt; 10 to 1000 ft).
    assert _core.TURBULENCE_W20 == {"light": 15 * 1852 / 3600, "moderate": 30 * 1852 / 3600, "severe": 45 * 1852 / 3600}
    assert _core.DRYDEN_ALTITUDE_RANGE == (10 * 0.3048, 1000 * 0.3048)
    # Python re-exports them and holds no copy.
    assert conditions.TURBULENCE_W20 == _core.TURBULENCE_W20
    assert conditions.TURBULENCE_ALTITUDE is _core.DRYDEN_ALTITUDE_RANGE
    assert uamgpr.sim.TURBULENCE_W20 == _core.TURBULENCE_W20
    source = Path(conditions.__file__).read_text(encoding="utf-8")
    assert "1852" not in source and "0.3048" not in source
    for name, w20 in _core.TURBULENCE_W20.items():
        assert Turbulence(name).wind_speed_20ft == w20
    lo, hi = _core.DRYDEN_ALTITUDE_RANGE
    Turbulence(altitude=lo)
    Turbulence(altitude=hi)
    for h in (math.nextafter(lo, 0.0), math.nextafter(hi, INF)):
        with pytest.raises(ParameterError, match="^turbulence.altitude is outside the allowed range"):
            Turbulence(altitude=h)


EXAMPLES = [
    Wind(1.0, -2.0, 0.5),
    Gust(1.0, (2.0, 0.0, -1.0), 25.0, 8.0, "ramp_hold"),
    Turbulence(7.5, 50.0, 3.0, 0.5, 45.0, 2**40),
    Turbulence("severe"),
    RotorAero(),
    Sensors.adis16470(seed=3, delay_steps=2),
    RotorFault(2.0, 8, 0.25, 0.1),
    PayloadChange(3.0, -10.0, (0.1, 0.0, 0.0)),
    DisturbanceChange(4.0, rate=(0.1, 0.0, 0.0), wind=Wind(0.0, 3.0, 0.0)),
    DisturbanceChange.rate_deg(5.0, 1.0, 2.0, 3.0),
]


@pytest.mark.parametrize("cond", EXAMPLES, ids=[type(c).__name__ for c in EXAMPLES])
def test_the_native_configuration_is_hidden(cond) -> None:
    assert "_native" not in repr(cond)
    assert "_native" not in [f.name for f in fields(cond) if f.init]
    back = pickle.loads(pickle.dumps(cond))
    assert back == cond and repr(back) == repr(cond)
    assert back._native == cond._native
    assert type(cond._native).__module__ == "uamgpr._core"


def test_the_native_configuration_holds_what_flies() -> None:
    t = Turbulence(direction_deg=30.0, seed=5)
    assert t._native.direction == math.radians(30.0) and t._native.seed == 5
    s = Sensors.adis16470()
    assert s._native.gyro_bias == tuple(math.radians(0.1) for _ in range(3))
    assert s._native.gyro_noise_density == math.radians(0.008)
    f = RotorFault(1.0, 8, 0.5)
    assert (f._native.rotor, f._native.health) == (8, 0.5)
    assert Gust(0.0, (1, 0, 0), 10).length == (10.0, 10.0, 10.0)


def test_no_dict_protocol_is_left() -> None:
    t = Turbulence()
    with pytest.raises(TypeError):
        _core.turbulence_scales({"altitude": 30.0})  # type: ignore[arg-type]
    assert _core.turbulence_scales(t._native) == tuple(t.scales().values())
    sc = uamgpr.scenarios.get("case1")
    with pytest.raises(ParameterError, match=r"^gusts\[0\] must be a GustConfig"):
        _core.simulate(
            sc.plant, sc.autopilot(), disturbance=(0, 0, 0), command_times=[0.0], command_euler=[[0, 0, 0]],
            duration=0.01, dt=1e-3, gusts=[{"shape": "full"}],
        )  # fmt: skip
    with pytest.raises(ParameterError, match=r"^events\[0\] must be a RotorFaultEvent"):
        _core.simulate(
            sc.plant, sc.autopilot(), disturbance=(0, 0, 0), command_times=[0.0], command_euler=[[0, 0, 0]],
            duration=0.01, dt=1e-3, events=[{"kind": "payload"}],
        )  # fmt: skip
