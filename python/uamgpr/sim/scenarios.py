"""The paper's scenarios (section 4), named so that users can list, run and vary them.

Each is a :class:`~uamgpr.sim.scenario.Scenario`; vary one with ``scenario.with_(...)``.
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import ParameterError
from .conditions import (
    Disturbance,
    Gust,
    PayloadChange,
    RotorAero,
    RotorFault,
    Sensors,
    StepCommand,
    Turbulence,
    Wind,
)
from .scenario import Scenario

__all__ = ["CASE1_DISTURBANCE_DEG", "CASE2_STEPS", "PASSENGER_CG_OFFSET", "get", "names"]

#: The paper's case-1 disturbance on (ṗ, q̇, ṙ), deg/s².
CASE1_DISTURBANCE_DEG = (50.0, 50.0, 0.0)

#: Case 2's sequence of step commands (the paper shows several steps without listing
#: them): roll and pitch of both signs up to 20 deg, then a 10 deg yaw step, 5 s apart.
CASE2_STEPS = (
    StepCommand.degrees(0.0, 10.0, 10.0, 0.0),
    StepCommand.degrees(5.0, 20.0, -10.0, 0.0),
    StepCommand.degrees(10.0, -20.0, 20.0, 0.0),
    StepCommand.degrees(15.0, -10.0, -20.0, 0.0),
    StepCommand.degrees(20.0, 0.0, 0.0, 10.0),
)
_CASE2_DURATION = 25.0
_CASE1_STEP = (StepCommand.degrees(0.0, 10.0, 10.0, 0.0),)


def _case1() -> Scenario:
    return Scenario(
        name="case1",
        description="Case 1: d = (50, 50, 0) deg/s², step (10, 10, 0) deg, 10 s",
        steps=_CASE1_STEP,
        disturbance=Disturbance.constant_deg(*CASE1_DISTURBANCE_DEG),
    )


def _case1_nominal() -> Scenario:
    return _case1().with_(
        name="case1_nominal", description="Case 1 without disturbance", disturbance=Disturbance.none()
    )


def _case2(error: float) -> Callable[[], Scenario]:
    tag = "plus30" if error > 0 else "minus30"

    def make() -> Scenario:
        return Scenario(
            name=f"case2_{tag}",
            description=f"Case 2: d = (50, 50, 0) deg/s², plant inertia {1 + error:.1f}× the model, steps",
            steps=CASE2_STEPS,
            duration=_CASE2_DURATION,
            disturbance=Disturbance.constant_deg(*CASE1_DISTURBANCE_DEG, inertia_error=error),
        )

    return make


def _case2_nominal() -> Scenario:
    return _case2(0.3)().with_(
        name="case2_nominal",
        description="Case 2's steps without disturbance or inertia error",
        disturbance=Disturbance.none(),
    )


def _rotor_failure() -> Scenario:
    return _case1_nominal().with_(
        name="rotor_failure",
        description="Rotor 1 failed (known to the allocator), step (10, 10, 0) deg",
        failed_rotors=(1,),
    )


#: Passenger centre of gravity of the ``cg_offset`` scenario: one 90 kg passenger (part of
#: the 320 kg the autopilot assumes) seated 0.28 m ahead of and 0.07 m right of the
#: geometric centre moves the CG by 90/320 of that: (0.079, 0.020, 0) m.
PASSENGER_CG_OFFSET = (90.0 / 320.0 * 0.28, 90.0 / 320.0 * 0.07, 0.0)


def _gust() -> Scenario:
    return _case1_nominal().with_(
        name="gust",
        description="Case 1's step (10, 10, 0) deg without d; a 1-cos gust from the east (CS-25.341 shape, "
        "8 m/s, H = 30 m, penetrated at 10 m/s) from 2 s; rotor aerodynamics on",
        aero=RotorAero(),
        gusts=(Gust(onset=2.0, amplitude=(0.0, -8.0, 0.0), length=30.0, speed=10.0, shape="full"),),
    )


def _turbulence() -> Scenario:
    return _case2_nominal().with_(
        name="turbulence",
        description="Case 2's steps in moderate Dryden turbulence (W20 = 30 kt) at h = 30 m, mean wind "
        "10 m/s from the north, frozen field advected at 10 m/s; rotor aerodynamics on",
        aero=RotorAero(),
        wind=Wind.from_direction(10.0, 0.0),
        turbulence=Turbulence("moderate", altitude=30.0, airspeed=10.0, min_airspeed=1.0, direction_deg=180.0, seed=0),
    )


def _cg_offset() -> Scenario:
    return _case2_nominal().with_(
        name="cg_offset",
        description="Case 2's steps with a passenger's CG offset (0.079, 0.020, 0) m the autopilot does not know",
        cg_offset=PASSENGER_CG_OFFSET,
    )


def _payload_drop() -> Scenario:
    return _case1_nominal().with_(
        name="payload_drop",
        description="Step (10, 10, 0) deg; at 5 s a 40 kg cargo pod at (0.3, 0, 0.5) m (ahead, below) is released",
        events=(PayloadChange(time=5.0, mass=-40.0, position=(0.3, 0.0, 0.5)),),
    )


def _rotor_failure_midflight() -> Scenario:
    return _case1_nominal().with_(
        name="rotor_failure_midflight",
        description="Hold (10, 10, 0) deg; rotor 1 fails at 3 s, the allocator told 0.2 s later",
        events=(RotorFault(time=3.0, rotor=1, effectiveness=0.0, detection_delay=0.2),),
    )


def _sensor_noise() -> Scenario:
    return _case1().with_(
        name="sensor_noise",
        description="Case 1 measured through an ADIS16470 MEMS gyro (0.008 deg/s/√Hz, 8 deg/h) and "
        "0.05 deg attitude noise",
        sensors=Sensors.adis16470(seed=0),
    )


def _wind_steps_repeated() -> Scenario:
    # Case 2's steps, then the same steps again: a controller without memory in a steady
    # wind flies both passes alike; a learner should fly the second one better.
    again = tuple(StepCommand(s.time + _CASE2_DURATION, s.roll, s.pitch, s.yaw) for s in CASE2_STEPS)
    return _case2_nominal().with_(
        name="wind_steps_repeated",
        description="Case 2's steps flown twice (50 s) in a steady 10 m/s wind from the north, rotor "
        "aerodynamics on: learning by experience shows as a better second pass",
        steps=CASE2_STEPS + again,
        duration=2 * _CASE2_DURATION,
        aero=RotorAero(),
        wind=Wind.from_direction(10.0, 0.0),
    )


_REGISTRY: dict[str, Callable[[], Scenario]] = {
    "case1": _case1,
    "case1_nominal": _case1_nominal,
    "case2_plus30": _case2(0.3),
    "case2_minus30": _case2(-0.3),
    "case2_nominal": _case2_nominal,
    "rotor_failure": _rotor_failure,
    "gust": _gust,
    "turbulence": _turbulence,
    "cg_offset": _cg_offset,
    "payload_drop": _payload_drop,
    "rotor_failure_midflight": _rotor_failure_midflight,
    "sensor_noise": _sensor_noise,
    "wind_steps_repeated": _wind_steps_repeated,
}


def names() -> list[str]:
    """Names of the built-in scenarios."""
    return list(_REGISTRY)


def get(name: str) -> Scenario:
    """The built-in scenario ``name`` (see :func:`names`)."""
    try:
        return _REGISTRY[name]()
    except KeyError:
        raise ParameterError("scenario", f"{name!r} is unknown; choose one of {', '.join(_REGISTRY)}") from None
