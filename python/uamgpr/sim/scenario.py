"""Scenarios and closed-loop simulation.

A :class:`Scenario` is configuration only: the vehicle the autopilot believes in, what
differs in the real plant (inertia error, centre-of-gravity offset, aerodynamics), the
flight conditions (a constant rate disturbance, wind, gusts, turbulence, sensor errors),
events in mid-flight (rotor faults, payload changes, disturbance changes), gains,
allocation, the step commands, duration and rate. :func:`simulate` flies it inside the
Rust core with the interpreter released and returns a :class:`SimulationResult` of numpy
arrays. A scenario is fully described by a TOML file (:meth:`Scenario.to_toml`,
:meth:`Scenario.from_toml`).

Units: SI, angles in radians, disturbances in rad/s² (helpers take degrees where named);
:class:`Sensors` takes data-sheet units (deg/s/√Hz, deg/s/√s, deg).
"""

from __future__ import annotations

import io
import math
import os
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Literal, Union

import numpy as np
import numpy.typing as npt

from . import _core
from ._core import AutopilotGains, VehicleParams
from ._io import atomic_write
from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "StepCommand",
    "Disturbance",
    "Wind",
    "Gust",
    "Turbulence",
    "RotorAero",
    "Sensors",
    "RotorFault",
    "PayloadChange",
    "DisturbanceChange",
    "Scenario",
    "SimulationResult",
    "simulate",
    "DEFAULT_MAX_SAMPLES",
]

FloatArray = npt.NDArray[np.float64]
Vec3 = tuple[float, float, float]

#: Default bound on the samples (control steps) of one flight; raise it with
#: ``simulate(..., max_samples=...)``.
DEFAULT_MAX_SAMPLES: int = _core.DEFAULT_MAX_SAMPLES


def _number(name: str, value: Any) -> float:
    """A real number (int or float, numpy's too; not bool, complex, str or bytes)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(name, f"must be a real number, got {type(value).__name__}")
    return float(value)


def _finite(name: str, value: Any, *, low: float | None = None, high: float | None = None,
            strict_low: bool = False) -> float:  # fmt: skip
    v = _number(name, value)
    if not math.isfinite(v):
        raise ParameterError(name, "is NaN or infinite")
    if low is not None and (v <= low if strict_low else v < low):
        raise ParameterError(name, f"must be {'>' if strict_low else '>='} {low}, got {v!r}")
    if high is not None and v > high:
        raise ParameterError(name, f"must be <= {high}, got {v!r}")
    return v


def _vec3(name: str, value: Any) -> Vec3:
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ParameterError(name, f"must be 3 real numbers, got {type(value).__name__}")
    items = list(value)
    if len(items) != 3:
        raise ParameterError(name, f"must be 3 real numbers, got {len(items)}")
    x, y, z = (_finite(f"{name}[{i}]", v) for i, v in enumerate(items))
    return (x, y, z)


def _whole(name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterError(name, f"must be a whole number, got {type(value).__name__}")
    if not low <= int(value) <= high:
        raise ParameterError(name, f"must be within {low}..{high}, got {int(value)}")
    return int(value)


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class StepCommand:
    """From ``time`` (s) on, hold the attitude command (roll, pitch, yaw) in radians."""

    time: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for f in ("time", "roll", "pitch", "yaw"):
            _set(self, f, _finite(f"steps.{f}", getattr(self, f)))

    @classmethod
    def degrees(cls, time: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> StepCommand:
        """A step given in degrees."""
        return cls(time, math.radians(roll), math.radians(pitch), math.radians(yaw))


@dataclass(frozen=True)
class Disturbance:
    """What differs between the autopilot's model and the real plant in the paper.

    ``rate``: a constant disturbance (d_p, d_q, d_r) on the rate dynamics, rad/s²
    (eqs. 22-24). ``inertia_error``: the plant's moments of inertia are
    ``(1 + inertia_error)`` times the model's (the paper's case 2 uses ±0.3); three
    numbers give one error per axis (I_xx, I_yy, I_zz).
    """

    rate: Vec3 = (0.0, 0.0, 0.0)
    inertia_error: float | Vec3 = 0.0

    def __post_init__(self) -> None:
        _set(self, "rate", _vec3("disturbance.rate", self.rate))
        e = self.inertia_error
        if isinstance(e, (str, bytes)) or not isinstance(e, Iterable):
            _set(self, "inertia_error", _finite("disturbance.inertia_error", e, low=-1.0, strict_low=True))
        else:
            per_axis = _vec3("disturbance.inertia_error", e)
            for i, x in enumerate(per_axis):
                _finite(f"disturbance.inertia_error[{i}]", x, low=-1.0, strict_low=True)
            _set(self, "inertia_error", per_axis)

    @classmethod
    def none(cls) -> Disturbance:
        """No disturbance, no model error."""
        return cls()

    @classmethod
    def constant_deg(cls, dp: float, dq: float, dr: float, inertia_error: float = 0.0) -> Disturbance:
        """A constant rate disturbance given in deg/s²."""
        return cls((math.radians(dp), math.radians(dq), math.radians(dr)), inertia_error)


@dataclass(frozen=True)
class Wind:
    """A steady wind: the velocity of the air, NED (m/s). A wind *from* the north blows
    towards the south: ``Wind.from_direction(10, 0)`` is (−10, 0, 0)."""

    north: float = 0.0
    east: float = 0.0
    down: float = 0.0

    def __post_init__(self) -> None:
        for f in ("north", "east", "down"):
            _set(self, f, _finite(f"wind.{f}", getattr(self, f)))

    @classmethod
    def from_direction(cls, speed: float, from_deg: float) -> Wind:
        """A horizontal wind of ``speed`` (m/s) blowing *from* the heading ``from_deg``
        (deg from north, towards east), as meteorologists give it."""
        v = _finite("wind.speed", speed, low=0.0)
        a = math.radians(_finite("wind.from_deg", from_deg))
        return cls(-v * math.cos(a), -v * math.sin(a), 0.0)

    @property
    def vector(self) -> Vec3:
        """(north, east, down) (m/s)."""
        return (self.north, self.east, self.down)


@dataclass(frozen=True)
class Gust:
    """A discrete 1-cos gust, NED. From ``onset`` (s) the vehicle penetrates it at
    ``speed`` (m/s): s = speed (t − onset). ``shape="full"``: CS-25.341's
    U/2 (1 − cos(π s/H)) for 0 ≤ s ≤ 2H, up to ``amplitude`` at s = H and back to zero;
    ``shape="ramp_hold"``: MIL-HDBK-1797's ramp over 0 ≤ s ≤ H, then held. ``amplitude``
    (m/s) and gust length H = ``length`` (m) per NED axis (a single number for all three)."""

    onset: float
    amplitude: Vec3
    length: Vec3 | float = 30.0
    speed: float = 10.0
    shape: Literal["full", "ramp_hold"] = "full"

    def __post_init__(self) -> None:
        _set(self, "onset", _finite("gust.onset", self.onset))
        _set(self, "amplitude", _vec3("gust.amplitude", self.amplitude))
        length = self.length
        if isinstance(length, (int, float, np.integer, np.floating)) and not isinstance(length, bool):
            length = (length, length, length)
        length = _vec3("gust.length", length)
        if min(length) <= 0:
            raise ParameterError("gust.length", f"must be strictly positive (m), got {length}")
        _set(self, "length", length)
        _set(self, "speed", _finite("gust.speed", self.speed, low=0.0, strict_low=True))
        if self.shape not in ("full", "ramp_hold"):
            raise ParameterError("gust.shape", f"must be 'full' or 'ramp_hold', got {self.shape!r}")


#: W20 (wind speed at 20 ft) of MIL-F-8785C, m/s: 15, 30 and 45 kt.
TURBULENCE_W20 = {"light": 15 * 1852 / 3600, "moderate": 30 * 1852 / 3600, "severe": 45 * 1852 / 3600}
#: Altitudes of the low-altitude Dryden form (10 to 1000 ft), m.
TURBULENCE_ALTITUDE = (10 * 0.3048, 1000 * 0.3048)


@dataclass(frozen=True)
class Turbulence:
    """Dryden turbulence of MIL-F-8785C at low altitude (see ``uam_core::disturbance``):
    ``intensity`` "light", "moderate" or "severe" (W20 = 15, 30, 45 kt) or W20 in m/s;
    ``altitude`` (m, 3.05 to 304.8: the low-altitude form holds from 10 to 1000 ft);
    the frozen field advected at ``airspeed`` (m/s), raised to ``min_airspeed`` near
    hover; the longitudinal axis along ``direction_deg`` (deg from north: the direction
    the mean wind blows towards; v to its right, w down); ``seed`` of the noise."""

    intensity: str | float = "moderate"
    altitude: float = 30.0
    airspeed: float = 10.0
    min_airspeed: float = 1.0
    direction_deg: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.intensity, str):
            if self.intensity not in TURBULENCE_W20:
                raise ParameterError("turbulence.intensity", f"must be one of {list(TURBULENCE_W20)} or W20 in m/s, got {self.intensity!r}")
        else:
            _set(self, "intensity", _finite("turbulence.intensity", self.intensity, low=0.0))
        lo, hi = TURBULENCE_ALTITUDE
        h = _finite("turbulence.altitude", self.altitude)
        if not lo <= h <= hi:
            raise ParameterError(
                "turbulence.altitude",
                f"must be within {lo:.3f}..{hi:.1f} m (10..1000 ft, the low-altitude Dryden form of MIL-F-8785C), got {h!r}",
            )
        _set(self, "altitude", h)
        _set(self, "airspeed", _finite("turbulence.airspeed", self.airspeed, low=0.0))
        _set(self, "min_airspeed", _finite("turbulence.min_airspeed", self.min_airspeed, low=0.0, strict_low=True))
        _set(self, "direction_deg", _finite("turbulence.direction_deg", self.direction_deg))
        _set(self, "seed", _whole("turbulence.seed", self.seed, 0, 2**63 - 1))

    @property
    def wind_speed_20ft(self) -> float:
        """W20 (m/s)."""
        return TURBULENCE_W20[self.intensity] if isinstance(self.intensity, str) else float(self.intensity)

    def _core(self) -> dict[str, Any]:
        return {
            "altitude": self.altitude, "wind_speed_20ft": self.wind_speed_20ft, "airspeed": self.airspeed,
            "min_airspeed": self.min_airspeed, "direction": math.radians(self.direction_deg), "seed": self.seed,
        }  # fmt: skip

    def scales(self) -> dict[str, Vec3 | float]:
        """σ (m/s) and L (m) per axis (u, v, w) and the advection speed V, as the core
        computes them from MIL-F-8785C (h in ft): L_w = h, L_u = L_v = h/(0.177 + 0.000823 h)^1.2,
        σ_w = 0.1 W20, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4."""
        sigma, length, speed = _core.turbulence_scales(self._core())
        return {"sigma": sigma, "length": length, "speed": speed}

    def series(self, duration: float, dt: float) -> FloatArray:
        """A realisation (NED, m/s), shape (round(duration/dt), 3), sampled every ``dt`` s."""
        n = round(_finite("duration", duration, low=0.0, strict_low=True) / _finite("dt", dt, low=0.0, strict_low=True))
        return _core.turbulence_series(self._core(), dt, n)


@dataclass(frozen=True)
class RotorAero:
    """The plant's aerodynamics (``uam_core::aero``): per-rotor H-force k_d and flapping
    moment k_flap proportional to the in-plane air-relative velocity and to the rotor
    speed (√(T/T_ref)), the rotor plane ``rotor_height`` above the geometric centre, and
    parasitic body drag ½ρ(C_D A)|v|v at ``centre_of_pressure``. Defaults and their basis:
    the README's assumptions table."""

    rotor_drag: float = 6.3
    flapping: float = 0.5
    reference_thrust: float = 320.0 * 9.81 / 8.0
    rotor_height: float = 0.25
    drag_area: Vec3 = (1.5, 2.0, 5.0)
    centre_of_pressure: Vec3 = (0.0, 0.0, 0.0)
    air_density: float = 1.225

    def __post_init__(self) -> None:
        for f in ("rotor_drag", "flapping", "air_density"):
            _set(self, f, _finite(f"aero.{f}", getattr(self, f), low=0.0))
        _set(self, "reference_thrust", _finite("aero.reference_thrust", self.reference_thrust, low=0.0, strict_low=True))
        _set(self, "rotor_height", _finite("aero.rotor_height", self.rotor_height))
        area = _vec3("aero.drag_area", self.drag_area)
        if min(area) < 0:
            raise ParameterError("aero.drag_area", f"must not be negative (m²), got {area}")
        _set(self, "drag_area", area)
        _set(self, "centre_of_pressure", _vec3("aero.centre_of_pressure", self.centre_of_pressure))

    def _core(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Sensors:
    """Sensor errors in data-sheet units: gyro noise density (deg/s/√Hz), bias random walk
    (deg/s/√s) and initial bias (deg/s, per axis); attitude-estimate white noise (deg,
    standard deviation per sample) and bias (deg); a delay of ``delay_steps`` control
    steps; ``seed`` of the noise. What the autopilot and estimators see; metrics use the
    truth."""

    gyro_noise_density: float = 0.0
    gyro_bias_random_walk: float = 0.0
    gyro_bias: Vec3 = (0.0, 0.0, 0.0)
    attitude_noise: float = 0.0
    attitude_bias: Vec3 = (0.0, 0.0, 0.0)
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for f in ("gyro_noise_density", "gyro_bias_random_walk", "attitude_noise"):
            _set(self, f, _finite(f"sensors.{f}", getattr(self, f), low=0.0))
        _set(self, "gyro_bias", _vec3("sensors.gyro_bias", self.gyro_bias))
        _set(self, "attitude_bias", _vec3("sensors.attitude_bias", self.attitude_bias))
        _set(self, "delay_steps", _whole("sensors.delay_steps", self.delay_steps, 0, _core.MAX_DELAY_STEPS))
        _set(self, "seed", _whole("sensors.seed", self.seed, 0, 2**63 - 1))

    @classmethod
    def adis16470(cls, *, seed: int = 0, delay_steps: int = 0) -> Sensors:
        """Analog Devices ADIS16470 MEMS IMU, data sheet rev. C (typical): gyro noise density
        0.008 deg/s/√Hz (angle random walk 0.34 deg/√h) and in-run bias stability
        8 deg/h. The bias is modelled as a random walk whose Allan deviation K√(τ/3)
        reaches 8 deg/h at τ = 100 s (K = 8/3600 · √(3/100) deg/s/√s, an assumption: the
        data sheet gives no rate random walk), starting at 0.1 deg/s on every axis (a
        residual turn-on bias after calibration). Attitude from a complementary filter:
        0.05 deg white noise per sample, no bias."""
        k = 8.0 / 3600.0 * math.sqrt(3.0 / 100.0)
        return cls(0.008, k, (0.1, 0.1, 0.1), 0.05, (0.0, 0.0, 0.0), delay_steps, seed)

    def _core(self) -> dict[str, Any]:
        r = math.radians
        return {
            "gyro_noise_density": r(self.gyro_noise_density),
            "gyro_bias_random_walk": r(self.gyro_bias_random_walk),
            "gyro_bias": tuple(map(r, self.gyro_bias)),
            "attitude_noise": r(self.attitude_noise),
            "attitude_bias": tuple(map(r, self.attitude_bias)),
            "delay_steps": self.delay_steps,
            "seed": self.seed,
        }

    def gyro_errors(self, duration: float, dt: float) -> tuple[FloatArray, FloatArray]:
        """The gyro's errors (measured − true rates, deg/s) and its bias (deg/s), shape
        (round(duration/dt), 3) each, for control steps of ``dt`` s."""
        n = round(_finite("duration", duration, low=0.0, strict_low=True) / _finite("dt", dt, low=0.0, strict_low=True))
        errors, bias = _core.gyro_errors(self._core(), dt, n)
        return np.degrees(errors), np.degrees(bias)


@dataclass(frozen=True)
class RotorFault:
    """At ``time`` (s) rotor ``rotor`` (1..8) keeps ``effectiveness`` ∈ [0, 1] of its thrust
    (0: it fails); the allocator learns of it ``detection_delay`` s later (default 0.2 s,
    the order of PX4's actuator-failure detection and reporting) and allocates as if it
    were healthy until then."""

    time: float
    rotor: int
    effectiveness: float = 0.0
    detection_delay: float = 0.2

    def __post_init__(self) -> None:
        _set(self, "time", _finite("rotor_fault.time", self.time))
        _set(self, "rotor", _whole("rotor_fault.rotor", self.rotor, 1, _core.NUM_ROTORS))
        _set(self, "effectiveness", _finite("rotor_fault.effectiveness", self.effectiveness, low=0.0, high=1.0))
        _set(self, "detection_delay", _finite("rotor_fault.detection_delay", self.detection_delay, low=0.0))

    def _core(self) -> dict[str, Any]:
        return {"kind": "rotor_fault", "time": self.time, "rotor": self.rotor, "health": self.effectiveness,
                "detection_delay": self.detection_delay}  # fmt: skip


@dataclass(frozen=True)
class PayloadChange:
    """At ``time`` (s) a point payload of ``mass`` kg is added at ``position`` (body FRD,
    from the geometric centre, m), or released when ``mass`` is negative. Mass, centre of
    gravity and the principal moments of inertia of the plant change (parallel-axis
    theorem, products of inertia neglected); the autopilot's model does not know."""

    time: float
    mass: float
    position: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _set(self, "time", _finite("payload_change.time", self.time))
        _set(self, "mass", _finite("payload_change.mass", self.mass))
        _set(self, "position", _vec3("payload_change.position", self.position))

    def _core(self) -> dict[str, Any]:
        return {"kind": "payload", "time": self.time, "mass": self.mass, "position": self.position}


@dataclass(frozen=True)
class DisturbanceChange:
    """At ``time`` (s) the constant rate disturbance becomes ``rate`` (rad/s²) and/or the
    mean wind becomes ``wind``."""

    time: float
    rate: Vec3 | None = None
    wind: Wind | None = None

    def __post_init__(self) -> None:
        _set(self, "time", _finite("disturbance_change.time", self.time))
        if self.rate is None and self.wind is None:
            raise ParameterError("disturbance_change", "must change rate, wind or both")
        if self.rate is not None:
            _set(self, "rate", _vec3("disturbance_change.rate", self.rate))
        if self.wind is not None and not isinstance(self.wind, Wind):
            raise ParameterError("disturbance_change.wind", f"must be a Wind, got {type(self.wind).__name__}")

    @classmethod
    def rate_deg(cls, time: float, dp: float, dq: float, dr: float) -> DisturbanceChange:
        """A new constant rate disturbance in deg/s²."""
        return cls(time, rate=(math.radians(dp), math.radians(dq), math.radians(dr)))

    def _core(self) -> list[dict[str, Any]]:
        out: list[dict[str, Any]] = []
        if self.rate is not None:
            out.append({"kind": "rate_disturbance", "time": self.time, "value": self.rate})
        if self.wind is not None:
            out.append({"kind": "mean_wind", "time": self.time, "value": self.wind.vector})
        return out


Event = Union[RotorFault, PayloadChange, DisturbanceChange]
_EVENT_KINDS: dict[str, type] = {"rotor_fault": RotorFault, "payload_change": PayloadChange, "disturbance_change": DisturbanceChange}


def _check_type(name: str, value: Any, cls: type | tuple[type, ...]) -> None:
    if not isinstance(value, cls):
        want = cls.__name__ if isinstance(cls, type) else " or ".join(c.__name__ for c in cls)
        raise ParameterError(name, f"must be a {want}, got {type(value).__name__}")


@dataclass(frozen=True)
class Scenario:
    """A closed-loop flight to simulate (see the module docs). ``cg_offset`` is where the
    plant's centre of gravity is, from the geometric centre (body FRD, m); the autopilot
    assumes the geometric centre. ``aero`` is required for wind, gusts and turbulence to
    act (they act through it). ``events`` must be in time order."""

    name: str = "custom"
    description: str = ""
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    gains: AutopilotGains = field(default_factory=AutopilotGains)
    steps: tuple[StepCommand, ...] = ()
    disturbance: Disturbance = field(default_factory=Disturbance)
    duration: float = 10.0
    rate_hz: float = 1000.0
    substeps: int = 1
    allocation: str = "saturation_aware"
    failed_rotors: tuple[int, ...] = ()
    cg_offset: Vec3 = (0.0, 0.0, 0.0)
    aero: RotorAero | None = None
    wind: Wind | None = None
    gusts: tuple[Gust, ...] = ()
    turbulence: Turbulence | None = None
    sensors: Sensors | None = None
    events: tuple[Event, ...] = ()

    def __post_init__(self) -> None:
        _check_type("name", self.name, str)
        _check_type("description", self.description, str)
        _check_type("vehicle", self.vehicle, VehicleParams)
        _check_type("gains", self.gains, AutopilotGains)
        _check_type("disturbance", self.disturbance, Disturbance)
        steps = tuple(self.steps)
        for k, st in enumerate(steps):
            _check_type(f"steps[{k}]", st, StepCommand)
        times = [st.time for st in steps]
        if times != sorted(times):
            raise ParameterError("steps", "must be sorted by time")
        _set(self, "steps", steps)
        _set(self, "duration", _finite("duration", self.duration, low=0.0, strict_low=True))
        _set(self, "rate_hz", _finite("rate_hz", self.rate_hz, low=0.0, strict_low=True))
        _set(self, "substeps", _whole("substeps", self.substeps, 1, 10_000))
        if self.allocation not in ("saturation_aware", "pseudo_inverse"):
            raise ParameterError("allocation", f"must be 'saturation_aware' or 'pseudo_inverse', got {self.allocation!r}")
        if isinstance(self.failed_rotors, (str, bytes)) or not isinstance(self.failed_rotors, Iterable):
            raise ParameterError("failed_rotors", "must be a list of rotor numbers 1..8")
        failed = tuple(_whole(f"failed_rotors[{k}]", r, 1, _core.NUM_ROTORS) for k, r in enumerate(self.failed_rotors))
        _set(self, "failed_rotors", failed)
        _set(self, "cg_offset", _vec3("cg_offset", self.cg_offset))
        for name, cls in (("aero", RotorAero), ("wind", Wind), ("turbulence", Turbulence), ("sensors", Sensors)):
            if getattr(self, name) is not None:
                _check_type(name, getattr(self, name), cls)
        gusts = tuple(self.gusts)
        for k, g in enumerate(gusts):
            _check_type(f"gusts[{k}]", g, Gust)
        if len(gusts) > _core.MAX_GUSTS:
            raise ParameterError("gusts", f"holds {len(gusts)} gusts; at most {_core.MAX_GUSTS}")
        _set(self, "gusts", gusts)
        events = tuple(self.events)
        for k, e in enumerate(events):
            _check_type(f"events[{k}]", e, (RotorFault, PayloadChange, DisturbanceChange))
        etimes = [e.time for e in events]
        if etimes != sorted(etimes):
            raise ParameterError("events", "must be sorted by time")
        _set(self, "events", events)
        has_wind = self.wind is not None or self.gusts or self.turbulence is not None or any(
            isinstance(e, DisturbanceChange) and e.wind is not None for e in events
        )
        if has_wind and self.aero is None:
            raise ParameterError(
                "aero",
                "is needed: wind, gusts and turbulence act on the vehicle only through its aerodynamics; "
                "pass aero=RotorAero() (the documented defaults)",
            )
        try:
            self.plant
        except ParameterError:
            raise ParameterError("disturbance.inertia_error", "makes the plant's inertia overflow") from None

    @property
    def plant(self) -> VehicleParams:
        """The real plant: the model with the inertia error applied."""
        e = self.disturbance.inertia_error
        if isinstance(e, tuple):
            v = self.vehicle
            inertia = tuple(i * (1.0 + x) for i, x in zip(v.inertia, e))
            return VehicleParams(**{**{f: getattr(v, f) for f in VEHICLE_FIELDS}, "inertia": inertia})
        return self.vehicle.with_inertia_scaled(1.0 + e)

    def autopilot(self) -> _core.Autopilot:
        """The autopilot this scenario flies."""
        return _core.Autopilot(
            self.vehicle, self.gains, allocation=self.allocation, failed_rotors=list(self.failed_rotors)
        )

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ TOML

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain data (the TOML document): every field, None omitted."""
        return _scenario_to_dict(self)

    def to_toml(self) -> str:
        """The scenario as a TOML document that :meth:`from_toml` reads back equal."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())

    def save_toml(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_toml` to ``path``, atomically."""
        data = self.to_toml().encode()

        def write(f: Any) -> None:
            f.write(data)

        return atomic_write(path, write)

    @classmethod
    def from_toml(cls, source: str | os.PathLike[str]) -> Scenario:
        """A scenario from a TOML file path or a TOML string. Unknown keys, wrong types
        and invalid values raise :class:`ParameterError` naming the TOML key and line."""
        text, origin = _read_source(source)
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ParameterError(origin, f"is not valid TOML: {e}") from None
        return _scenario_from_dict(doc, text, origin)


def _read_source(source: str | os.PathLike[str]) -> tuple[str, str]:
    if isinstance(source, str) and ("\n" in source or "=" in source):
        return source, "<toml>"
    path = Path(source)
    if not path.is_file():
        raise ParameterError(str(path), "is not a readable TOML file")
    if path.stat().st_size > 16 * 2**20:
        raise ParameterError(str(path), "is larger than 16 MiB: not a scenario file")
    return path.read_text(encoding="utf-8"), str(path)


#: The fields of a ``VehicleParams``, in the order files and exported code list them.
VEHICLE_FIELDS = ("mass", "inertia", "arm", "actuator_time_constant", "thrust_max", "coaxial_efficiency",
                  "torque_coefficient", "gravity")  # fmt: skip


def vehicle_json(v: VehicleParams) -> dict[str, Any]:
    """A vehicle's parameters as JSON data (tuples as lists), in :data:`VEHICLE_FIELDS`'
    order: a scenario file's ``[vehicle]``, a model file's ``context.vehicle``, and what
    :mod:`uamgpr.export` writes."""
    return {f: list(x) if isinstance(x := getattr(v, f), tuple) else x for f in VEHICLE_FIELDS}


def gains_json(g: AutopilotGains) -> dict[str, list[float]]:
    """Autopilot gains as JSON data (``tau_outer``, ``tau_inner`` as lists)."""
    return {"tau_outer": list(g.tau_outer), "tau_inner": list(g.tau_inner)}


def _scenario_to_dict(sc: Scenario) -> dict[str, Any]:
    d: dict[str, Any] = {
        "name": sc.name, "description": sc.description, "duration": sc.duration, "rate_hz": sc.rate_hz,
        "substeps": sc.substeps, "allocation": sc.allocation, "failed_rotors": list(sc.failed_rotors),
        "cg_offset": list(sc.cg_offset),
        "vehicle": vehicle_json(sc.vehicle), "gains": gains_json(sc.gains),
        "disturbance": {"rate": list(sc.disturbance.rate), "inertia_error": _listed(sc.disturbance.inertia_error)},
        "steps": [{"time": s.time, "roll": s.roll, "pitch": s.pitch, "yaw": s.yaw} for s in sc.steps],
    }  # fmt: skip
    if sc.aero is not None:
        d["aero"] = _plain(sc.aero)
    if sc.wind is not None:
        d["wind"] = _plain(sc.wind)
    if sc.gusts:
        d["gusts"] = [_plain(g) for g in sc.gusts]
    if sc.turbulence is not None:
        d["turbulence"] = _plain(sc.turbulence)
    if sc.sensors is not None:
        d["sensors"] = _plain(sc.sensors)
    if sc.events:
        kinds = {v: k for k, v in _EVENT_KINDS.items()}
        d["events"] = [{"kind": kinds[type(e)], **_plain(e)} for e in sc.events]
    return d


def _listed(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _plain(obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        if v is None:
            continue
        if isinstance(v, Wind):
            v = _plain(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def _line_of(text: str, path: Sequence[str | int]) -> int | None:
    """The 1-based line of the TOML key at ``path`` (table names, array indices, key): in
    the table's ``[t]`` or ``[[t]]`` section, else on the line of an inline ``t = ...``;
    the section's or the inline line when the key itself is not found; None when the
    table is not in the text."""
    lines = text.splitlines()
    keys = [p for p in path if isinstance(p, str)]
    index = next((p for p in path if isinstance(p, int)), None)
    if not keys:
        return None

    def assigns(line: str, key: str) -> bool:
        stripped = line.strip()
        return stripped.startswith(f"{key} ") or stripped.startswith(f"{key}=")

    top_end = next((i for i, ln in enumerate(lines) if ln.strip().startswith("[")), len(lines))
    table = keys[0]
    headers = [i for i, ln in enumerate(lines) if ln.strip() in (f"[{table}]", f"[[{table}]]")]
    if headers:
        start = headers[index if index is not None and index < len(headers) else 0]
        if len(keys) > 1:
            for i in range(start + 1, len(lines)):
                if lines[i].strip().startswith("["):
                    break
                if assigns(lines[i], keys[-1]):
                    return i + 1
        return start + 1
    for i in range(top_end):
        if assigns(lines[i], table):
            # An inline array of tables written one element per line (as to_toml does).
            if index is not None and lines[i].rstrip().endswith("[") and i + 1 + index < len(lines):
                return i + 2 + index
            return i + 1
    return None


def _scenario_from_dict(doc: dict[str, Any], text: str = "", origin: str = "<dict>") -> Scenario:
    def where(path: Sequence[str | int]) -> str:
        dotted = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in path).replace(".[", "[")
        line = _line_of(text, path) if text else None
        return f"{dotted} ({origin}, line {line})" if line else f"{dotted} ({origin})"

    def table(value: Any, path: list[str | int], allowed: Iterable[str]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ParameterError(where(path), f"must be a table, got {type(value).__name__}")
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            raise ParameterError(where([*path, unknown[0]]), f"is not a known key; known keys: {', '.join(sorted(allowed))}")
        return value

    def build(path: list[str | int], make: Any, **kwargs: Any) -> Any:
        try:
            return make(**kwargs)
        except ParameterError as e:
            key = e.field.split(".")[-1].split("[")[0]
            raise ParameterError(where([*path, key] if key in kwargs else path), e.problem) from None
        except TypeError as e:
            raise ParameterError(where(path), f"is incomplete or has a wrong type: {e}") from None

    top = table(doc, [], [f.name for f in fields(Scenario)])
    kw: dict[str, Any] = {}
    for key in ("name", "description", "duration", "rate_hz", "substeps", "allocation"):
        if key in top:
            kw[key] = top[key]
    for key in ("failed_rotors", "cg_offset"):
        if key in top:
            if not isinstance(top[key], list):
                raise ParameterError(where([key]), "must be an array")
            kw[key] = tuple(top[key])
    if "vehicle" in top:
        v = table(top["vehicle"], ["vehicle"], VEHICLE_FIELDS)
        kw["vehicle"] = build(["vehicle"], VehicleParams, **v)
    if "gains" in top:
        g = table(top["gains"], ["gains"], ("tau_outer", "tau_inner"))
        kw["gains"] = build(["gains"], AutopilotGains, **g)
    if "disturbance" in top:
        d = table(top["disturbance"], ["disturbance"], ("rate", "inertia_error"))
        kw["disturbance"] = build(["disturbance"], Disturbance, **{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})
    if "steps" in top:
        if not isinstance(top["steps"], list):
            raise ParameterError(where(["steps"]), "must be an array of tables [[steps]]")
        kw["steps"] = tuple(
            build(["steps", k], StepCommand, **table(st, ["steps", k], ("time", "roll", "pitch", "yaw")))
            for k, st in enumerate(top["steps"])
        )

    def model(key: str, cls: type, value: Any, path: list[str | int]) -> Any:
        t = table(value, path, [f.name for f in fields(cls)])
        args = {k: (tuple(v) if isinstance(v, list) else v) for k, v in t.items()}
        if cls is DisturbanceChange and "wind" in args:
            args["wind"] = model("wind", Wind, t["wind"], [*path, "wind"])
        return build(path, cls, **args)

    for key, cls in (("aero", RotorAero), ("wind", Wind), ("turbulence", Turbulence), ("sensors", Sensors)):
        if key in top:
            kw[key] = model(key, cls, top[key], [key])
    if "gusts" in top:
        if not isinstance(top["gusts"], list):
            raise ParameterError(where(["gusts"]), "must be an array of tables [[gusts]]")
        kw["gusts"] = tuple(model("gusts", Gust, g, ["gusts", k]) for k, g in enumerate(top["gusts"]))
    if "events" in top:
        if not isinstance(top["events"], list):
            raise ParameterError(where(["events"]), "must be an array of tables [[events]]")
        events = []
        for k, e in enumerate(top["events"]):
            if not isinstance(e, dict) or e.get("kind") not in _EVENT_KINDS:
                raise ParameterError(where(["events", k, "kind"]), f"must be one of {', '.join(_EVENT_KINDS)}")
            rest = {a: b for a, b in e.items() if a != "kind"}
            events.append(model("events", _EVENT_KINDS[e["kind"]], rest, ["events", k]))
        kw["events"] = tuple(events)
    try:
        return Scenario(**kw)
    except ParameterError as e:
        root = e.field.split(".")[0].split("[")[0]
        raise ParameterError(where([root]), e.problem) from None


_FIELDS = (
    "t", "euler", "rates", "velocity", "position", "command", "rate_command",
    "moment_command", "throttle", "unallocated", "disturbance", "estimate", "estimate_variance",
    "wind", "measured_euler", "measured_rates",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time histories of one flight, one row per control step (sampled at its start).

    ``t`` (n,) s; ``euler``, ``command`` (n, 3) rad, the true attitude; ``rates`` (n, 3)
    rad/s, true; ``velocity`` (n, 3) m/s body; ``position`` (n, 3) m NED;
    ``rate_command`` (n, 3); ``moment_command`` (n, 3) N·m; ``throttle`` (n, 8) commanded
    rotor throttles; ``unallocated`` (n, 4) wrench [ΣF_z, L, M, N] the rotors could not
    produce; ``disturbance`` (n, 3) the true lumped disturbance on the rate dynamics as
    the autopilot's model sees it, rad/s²; ``estimate`` and ``estimate_variance`` (n, 3)
    the estimator's; ``wind`` (n, 3) the wind at the vehicle, NED m/s;
    ``measured_euler`` and ``measured_rates`` (n, 3) what the flight computer measured;
    ``event_times`` the times of the scenario's events (s).
    """

    scenario: Scenario
    t: FloatArray
    euler: FloatArray
    rates: FloatArray
    velocity: FloatArray
    position: FloatArray
    command: FloatArray
    rate_command: FloatArray
    moment_command: FloatArray
    throttle: FloatArray
    unallocated: FloatArray
    disturbance: FloatArray
    estimate: FloatArray
    estimate_variance: FloatArray
    wind: FloatArray
    measured_euler: FloatArray
    measured_rates: FloatArray

    @property
    def event_times(self) -> FloatArray:
        """Times of the scenario's events (s)."""
        return np.array([e.time for e in self.scenario.events], dtype=np.float64)

    def arrays(self) -> dict[str, FloatArray]:
        """The time histories by name."""
        return {name: getattr(self, name) for name in _FIELDS}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the arrays (and the scenario as TOML) to a ``.npz`` file, atomically."""

        def write(f: Any) -> None:
            buf = io.BytesIO()
            payload: dict[str, Any] = {
                "scenario": np.array(self.scenario.name),
                "scenario_toml": np.array(self.scenario.to_toml()),
                "event_times": self.event_times,
                **self.arrays(),
            }
            np.savez(buf, **payload)
            f.write(buf.getvalue())

        return atomic_write(path, write)


def simulate(
    scenario: Scenario, estimator: _core.Estimator | None = None, *, max_samples: int = DEFAULT_MAX_SAMPLES
) -> SimulationResult:
    """Fly ``scenario`` in closed loop (plant, sensors, autopilot, allocation) inside Rust,
    with ``estimator`` compensating the disturbance in the inner loop (none by default).
    A flight of more than ``max_samples`` control steps is refused before anything is
    allocated; a diverging flight raises :class:`uamgpr.DivergenceError` saying when."""
    raw = _simulate_raw(scenario, estimator, max_samples)
    # One (n, k) block from the core; each field is a view of its columns.
    data = raw["data"]
    arrays = {
        name: data[:, start] if width == 1 else data[:, start : start + width]
        for name, (start, width) in raw["layout"].items()
    }
    return SimulationResult(scenario=scenario, **arrays)


def _simulate_raw(
    scenario: Scenario, estimator: _core.Estimator | None, max_samples: int, reduce: dict[str, Any] | None = None
) -> dict[str, Any]:
    """What the core returns for a flight: ``data`` (n, k) and ``layout`` (name → start,
    width); with ``reduce``, only ``reduced``, the sums the core kept while flying
    instead of the histories (see :func:`uamgpr.campaign.reduction`)."""
    _check_type("scenario", scenario, Scenario)
    if estimator is not None:
        _check_type("estimator", estimator, _core.Estimator)
    steps: Sequence[StepCommand] = scenario.steps
    times = np.array([s.time for s in steps], dtype=np.float64)
    euler = np.array([[s.roll, s.pitch, s.yaw] for s in steps], dtype=np.float64).reshape(-1, 3)
    events: list[dict[str, Any]] = []
    for e in scenario.events:
        events.extend(e._core() if isinstance(e, DisturbanceChange) else [e._core()])
    return _core.simulate(
        scenario.plant,
        scenario.autopilot(),
        disturbance=scenario.disturbance.rate,
        command_times=times,
        command_euler=euler,
        duration=scenario.duration,
        dt=1.0 / scenario.rate_hz,
        substeps=scenario.substeps,
        plant_failed_rotors=list(scenario.failed_rotors),
        estimator=estimator,
        cg_offset=scenario.cg_offset,
        aero=None if scenario.aero is None else scenario.aero._core(),
        wind=None if scenario.wind is None else scenario.wind.vector,
        gusts=[{"shape": g.shape, "onset": g.onset, "amplitude": g.amplitude, "length": g.length, "speed": g.speed}
               for g in scenario.gusts],  # fmt: skip
        turbulence=None if scenario.turbulence is None else scenario.turbulence._core(),
        sensors=None if scenario.sensors is None else scenario.sensors._core(),
        events=events,
        max_samples=max_samples,
        reduce=reduce,
    )
