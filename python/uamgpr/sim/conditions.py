"""Flight conditions and events of a :class:`~uamgpr.sim.scenario.Scenario`: the step
commands, what differs in the real plant, wind, gusts, turbulence, rotor aerodynamics,
sensor errors, and the events of mid-flight (rotor faults, payload changes, disturbance
changes). Each is a frozen dataclass whose ``__post_init__`` converts units and builds
its native configuration (``_core.TurbulenceConfig``, ``_core.GustConfig``, ...), which
the core validates, once: its error names the field under the condition's path
(``turbulence.altitude``). A scenario file's tables are these classes' fields (the
native configuration, ``_native``, is not one).

Names that differ from the core's (kept because users import them):

* :class:`Disturbance` is the *model mismatch* of the paper: a constant rate disturbance
  d and an inertia error of the plant. It is not the core's ``uam_core::disturbance``
  trait (exogenous wind, gusts, turbulence), which this module's :class:`Wind`,
  :class:`Gust` and :class:`Turbulence` configure. :data:`ModelMismatch` is the same
  class under the name that says what it is.
* :class:`RotorFault`'s ``effectiveness`` is what the core calls the rotor's
  ``health`` (the fraction of its thrust it keeps); :attr:`RotorFault.health` reads it
  under the core's name.
* Rotors are numbered 1 … 8 (:mod:`uamgpr.validation`, "Rotors").

Units: SI, angles in radians, disturbances in rad/s² (helpers take degrees where named);
:class:`Sensors` takes data-sheet units (deg/s/√Hz, deg/s/√s, deg).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, fields
from typing import Any, Literal, TypeVar, Union

import numpy as np
import numpy.typing as npt

from .. import _core
from ..errors import ParameterError
from ..validation import finite, number, real, reals3, vec3

__all__ = [
    "EVENT_KINDS",
    "TURBULENCE_ALTITUDE",
    "TURBULENCE_W20",
    "Disturbance",
    "DisturbanceChange",
    "Event",
    "Gust",
    "ModelMismatch",
    "PayloadChange",
    "RotorAero",
    "RotorFault",
    "Sensors",
    "StepCommand",
    "Turbulence",
    "Wind",
]

FloatArray = npt.NDArray[np.float64]
Vec3 = tuple[float, float, float]
_N = TypeVar("_N")


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _radians(where: str, **degrees: object) -> tuple[float, ...]:
    """Values given in degrees, each checked a finite real number (``where.name``, the
    index of ``rateK`` as ``rate[K]``), in radians."""
    out = []
    for name, value in degrees.items():
        field_name = f"{where}.{name}" if not name.startswith("rate") else f"{where}[{name[4:]}]"
        out.append(math.radians(real(field_name, value)))
    return tuple(out)


@dataclass(frozen=True)
class StepCommand:
    """From ``time`` (s) on, hold the attitude command (roll, pitch, yaw) in radians;
    roll and pitch within ±:data:`uamgpr.EULER_LIMIT_DEG`, the attitudes the Euler-angle
    autopilot can fly."""

    time: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for f in ("time", "roll", "pitch", "yaw"):
            _set(self, f, finite(f"steps.{f}", getattr(self, f)))
        for f in ("roll", "pitch"):
            angle = getattr(self, f)
            if abs(angle) > math.radians(_core.EULER_LIMIT_DEG):
                raise ParameterError(f"steps.{f}", f"must be within ±{_core.EULER_LIMIT_DEG:g} deg, the Euler-angle "
                                     f"autopilot's limit, got {angle:.6g} rad")  # fmt: skip

    @classmethod
    def degrees(cls, time: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> StepCommand:
        """A step given in degrees."""
        return cls(time, *_radians("steps", roll=roll, pitch=pitch, yaw=yaw))


@dataclass(frozen=True)
class Disturbance:
    """The paper's model mismatch: what differs between the autopilot's model and the
    real plant (also :data:`ModelMismatch`). Not the core's ``Disturbance`` trait, the
    exogenous wind that :class:`Wind`, :class:`Gust` and :class:`Turbulence` configure;
    the name is the paper's ("disturbance" d) and users import it.

    ``rate``: a constant disturbance (d_p, d_q, d_r) on the rate dynamics, rad/s²
    (eqs. 22-24). ``inertia_error``: the plant's moments of inertia are
    ``(1 + inertia_error)`` times the model's (the paper's case 2 uses ±0.3); three
    numbers give one error per axis (I_xx, I_yy, I_zz).
    """

    rate: Vec3 = (0.0, 0.0, 0.0)
    inertia_error: float | Vec3 = 0.0

    def __post_init__(self) -> None:
        _set(self, "rate", vec3("disturbance.rate", self.rate))
        e = self.inertia_error
        if isinstance(e, (str, bytes)) or not isinstance(e, Iterable):
            _set(self, "inertia_error", finite("disturbance.inertia_error", e, low=-1.0, strict_low=True))
        else:
            per_axis = vec3("disturbance.inertia_error", e)
            for i, x in enumerate(per_axis):
                finite(f"disturbance.inertia_error[{i}]", x, low=-1.0, strict_low=True)
            _set(self, "inertia_error", per_axis)

    @classmethod
    def none(cls) -> Disturbance:
        """No disturbance, no model error."""
        return cls()

    @classmethod
    def constant_deg(cls, dp: float, dq: float, dr: float, inertia_error: float = 0.0) -> Disturbance:
        """A constant rate disturbance given in deg/s²."""
        p, q, r = _radians("rate", rate0=dp, rate1=dq, rate2=dr)
        return cls((p, q, r), inertia_error)


def _build(make: Callable[..., _N], path: str, renames: dict[str, str] | None = None, **kwargs: Any) -> _N:
    """The native configuration ``make(**kwargs, path=path)``: the core validates it, once,
    and its error names the field under ``path`` (``turbulence.altitude``). ``renames``
    maps a core keyword to the field the user gave (``direction`` → ``direction_deg``)."""
    try:
        return make(**kwargs, path=path)
    except ParameterError as e:
        for core_name, name in (renames or {}).items():
            stem = f"{path}.{core_name}"
            if e.field == stem or e.field.startswith(stem + "["):
                raise ParameterError(f"{path}.{name}{e.field[len(stem):]}", e.problem) from None
        raise


class _Native:
    """A condition that holds its native configuration (``_native``, built and validated
    by the core in ``__post_init__``; not compared, not shown, not a TOML key). Pickles as
    its fields, the native configuration rebuilt on loading."""

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        return (type(self), tuple(getattr(self, f.name) for f in fields(self) if f.init))  # type: ignore[arg-type]


def _hidden() -> Any:
    return field(init=False, repr=False, compare=False)


@dataclass(frozen=True)
class Wind(_Native):
    """A steady wind: the velocity of the air, NED (m/s). A wind *from* the north blows
    towards the south: ``Wind.from_direction(10, 0)`` is (−10, 0, 0)."""

    north: float = 0.0
    east: float = 0.0
    down: float = 0.0
    _native: _core.WindConfig = _hidden()

    def __post_init__(self) -> None:
        native = _build(_core.WindConfig, "wind", north=self.north, east=self.east, down=self.down)
        _set(self, "_native", native)
        for f, v in zip(("north", "east", "down"), native.vector):
            _set(self, f, v)

    @classmethod
    def from_direction(cls, speed: float, from_deg: float) -> Wind:
        """A horizontal wind of ``speed`` (m/s) blowing *from* the heading ``from_deg``
        (deg from north, towards east), as meteorologists give it."""
        v = finite("wind.speed", speed, low=0.0)
        a = math.radians(finite("wind.from_deg", from_deg))
        return cls(-v * math.cos(a), -v * math.sin(a), 0.0)

    @property
    def vector(self) -> Vec3:
        """(north, east, down) (m/s)."""
        return (self.north, self.east, self.down)


@dataclass(frozen=True)
class Gust(_Native):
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
    _native: _core.GustConfig = _hidden()

    def __post_init__(self) -> None:
        length: Any = self.length
        one = isinstance(length, (int, float, np.integer, np.floating)) and not isinstance(length, bool)
        if one:
            length = (length, length, length)
        try:
            native = _build(_core.GustConfig, "gust", onset=self.onset, amplitude=self.amplitude, length=length,
                            speed=self.speed, shape=self.shape)  # fmt: skip
        except ParameterError as e:
            if one and e.field.startswith("gust.length["):  # one number given: name it
                raise ParameterError("gust.length", e.problem) from None
            raise
        _set(self, "_native", native)
        for f in ("onset", "amplitude", "length", "speed"):
            _set(self, f, getattr(native, f))


#: W20 (wind speed at 20 ft) of MIL-F-8785C, m/s: 15, 30 and 45 kt (the core's table).
TURBULENCE_W20: dict[str, float] = dict(_core.TURBULENCE_W20)
#: Altitudes of the low-altitude Dryden form (10 to 1000 ft), m (the core's range).
TURBULENCE_ALTITUDE: tuple[float, float] = _core.DRYDEN_ALTITUDE_RANGE


@dataclass(frozen=True)
class Turbulence(_Native):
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
    _native: _core.TurbulenceConfig = _hidden()

    def __post_init__(self) -> None:
        if isinstance(self.intensity, str):
            if self.intensity not in _core.TURBULENCE_W20:
                raise ParameterError("turbulence.intensity", f"must be one of {list(_core.TURBULENCE_W20)} or W20 in m/s, got {self.intensity!r}")
            w20: Any = _core.TURBULENCE_W20[self.intensity]
        else:
            w20 = self.intensity
        direction_deg = number("turbulence.direction_deg", self.direction_deg)
        native = _build(
            _core.TurbulenceConfig, "turbulence", {"wind_speed_20ft": "intensity", "direction": "direction_deg"},
            wind_speed_20ft=w20, altitude=self.altitude, airspeed=self.airspeed, min_airspeed=self.min_airspeed,
            direction=math.radians(direction_deg), seed=self.seed,
        )  # fmt: skip
        _set(self, "_native", native)
        if not isinstance(self.intensity, str):
            _set(self, "intensity", native.wind_speed_20ft)
        for f in ("altitude", "airspeed", "min_airspeed", "seed"):
            _set(self, f, getattr(native, f))
        _set(self, "direction_deg", direction_deg)

    @property
    def wind_speed_20ft(self) -> float:
        """W20 (m/s)."""
        return self._native.wind_speed_20ft

    def scales(self) -> dict[str, Vec3 | float]:
        """σ (m/s) and L (m) per axis (u, v, w) and the advection speed V, as the core
        computes them from MIL-F-8785C (h in ft): L_w = h, L_u = L_v = h/(0.177 + 0.000823 h)^1.2,
        σ_w = 0.1 W20, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4."""
        sigma, length, speed = _core.turbulence_scales(self._native)
        return {"sigma": sigma, "length": length, "speed": speed}

    def series(self, duration: float, dt: float) -> FloatArray:
        """A realisation (NED, m/s), shape (round(duration/dt), 3), sampled every ``dt`` s."""
        # The core checks duration and dt, and the series against its budget
        # (DEFAULT_MAX_SAMPLES) before it allocates.
        return _core.turbulence_series(self._native, duration, dt)


@dataclass(frozen=True)
class RotorAero(_Native):
    """The plant's aerodynamics (``uam_core::aero``): per-rotor H-force k_d and flapping
    moment k_flap proportional to the in-plane air-relative velocity and to the rotor
    speed (√(T/T_ref)), the rotor plane ``rotor_height`` above the geometric centre, and
    parasitic body drag ½ρ(C_D A)|v|v at ``centre_of_pressure``. Defaults and their basis:
    docs/parameters.md."""

    rotor_drag: float = 6.3
    flapping: float = 0.5
    reference_thrust: float = 320.0 * 9.81 / 8.0
    rotor_height: float = 0.25
    drag_area: Vec3 = (1.5, 2.0, 5.0)
    centre_of_pressure: Vec3 = (0.0, 0.0, 0.0)
    air_density: float = 1.225
    _native: _core.RotorAeroConfig = _hidden()

    def __post_init__(self) -> None:
        names = [f.name for f in fields(self) if f.init]
        native = _build(_core.RotorAeroConfig, "aero", **{f: getattr(self, f) for f in names})
        _set(self, "_native", native)
        for f in names:
            _set(self, f, getattr(native, f))


@dataclass(frozen=True)
class Sensors(_Native):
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
    _native: _core.SensorConfig = _hidden()

    def __post_init__(self) -> None:
        # Data-sheet units to SI here (math.radians, as the core has always been given
        # them); the core checks the values.
        for f in ("gyro_noise_density", "gyro_bias_random_walk", "attitude_noise"):
            _set(self, f, number(f"sensors.{f}", getattr(self, f)))
        for f in ("gyro_bias", "attitude_bias"):
            _set(self, f, reals3(f"sensors.{f}", getattr(self, f)))
        r = math.radians
        native = _build(
            _core.SensorConfig, "sensors",
            gyro_noise_density=r(self.gyro_noise_density), gyro_bias_random_walk=r(self.gyro_bias_random_walk),
            gyro_bias=tuple(map(r, self.gyro_bias)), attitude_noise=r(self.attitude_noise),
            attitude_bias=tuple(map(r, self.attitude_bias)), delay_steps=self.delay_steps, seed=self.seed,
        )  # fmt: skip
        _set(self, "_native", native)
        _set(self, "delay_steps", native.delay_steps)
        _set(self, "seed", native.seed)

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

    def gyro_errors(self, duration: float, dt: float) -> tuple[FloatArray, FloatArray]:
        """The gyro's errors (measured − true rates, deg/s) and its bias (deg/s), shape
        (round(duration/dt), 3) each, for control steps of ``dt`` s."""
        errors, bias = _core.gyro_errors(self._native, duration, dt)
        return np.degrees(errors), np.degrees(bias)


@dataclass(frozen=True)
class RotorFault(_Native):
    """At ``time`` (s) rotor number ``rotor`` (1..8, as everywhere in Python) keeps
    ``effectiveness`` ∈ [0, 1] of its thrust (0: it fails); the allocator learns of it
    ``detection_delay`` s later (default 0.2 s, the order of PX4's actuator-failure
    detection and reporting) and allocates as if it were healthy until then.

    ``effectiveness`` is what the core and :meth:`uamgpr.Autopilot.with_rotor_health`
    call the rotor's *health* (the same fraction; :attr:`health` reads it under that
    name); the binding turns ``rotor`` into the core's 0-based index."""

    time: float
    rotor: int
    effectiveness: float = 0.0
    detection_delay: float = 0.2
    _native: _core.RotorFaultEvent = _hidden()

    def __post_init__(self) -> None:
        native = _build(_core.RotorFaultEvent, "rotor_fault", {"health": "effectiveness"}, time=self.time,
                         rotor=self.rotor, health=self.effectiveness, detection_delay=self.detection_delay)  # fmt: skip
        _set(self, "_native", native)
        for f in ("time", "rotor", "detection_delay"):
            _set(self, f, getattr(native, f))
        _set(self, "effectiveness", native.health)

    @property
    def health(self) -> float:
        """``effectiveness`` under the core's name: the fraction of its thrust the rotor keeps."""
        return self.effectiveness


@dataclass(frozen=True)
class PayloadChange(_Native):
    """At ``time`` (s) a point payload of ``mass`` kg is added at ``position`` (body FRD,
    from the geometric centre, m), or released when ``mass`` is negative. Mass, centre of
    gravity and the principal moments of inertia of the plant change (parallel-axis
    theorem, products of inertia neglected); the autopilot's model does not know."""

    time: float
    mass: float
    position: Vec3 = (0.0, 0.0, 0.0)
    _native: _core.PayloadEvent = _hidden()

    def __post_init__(self) -> None:
        native = _build(_core.PayloadEvent, "payload_change", time=self.time, mass=self.mass, position=self.position)
        _set(self, "_native", native)
        for f in ("time", "mass", "position"):
            _set(self, f, getattr(native, f))


@dataclass(frozen=True)
class DisturbanceChange(_Native):
    """At ``time`` (s) the constant rate disturbance becomes ``rate`` (rad/s²) and/or the
    mean wind becomes ``wind``."""

    time: float
    rate: Vec3 | None = None
    wind: Wind | None = None
    _native: _core.DisturbanceEvent = _hidden()

    def __post_init__(self) -> None:
        if self.rate is None and self.wind is None:
            raise ParameterError("disturbance_change", "must change rate, wind or both")
        if self.wind is not None and not isinstance(self.wind, Wind):
            raise ParameterError("disturbance_change.wind", f"must be a Wind, got {type(self.wind).__name__}")
        native = _build(_core.DisturbanceEvent, "disturbance_change", time=self.time, rate=self.rate,
                         wind=None if self.wind is None else self.wind._native)  # fmt: skip
        _set(self, "_native", native)
        _set(self, "time", native.time)
        if self.rate is not None:
            _set(self, "rate", native.rate)

    @classmethod
    def rate_deg(cls, time: float, dp: float, dq: float, dr: float) -> DisturbanceChange:
        """A new constant rate disturbance in deg/s²."""
        p, q, r = _radians("rate", rate0=dp, rate1=dq, rate2=dr)
        return cls(time, rate=(p, q, r))


#: :class:`Disturbance` under the name that says what it is: the model mismatch (constant
#: rate disturbance d and inertia error), not the core's exogenous ``Disturbance`` trait.
ModelMismatch = Disturbance

Event = Union[RotorFault, PayloadChange, DisturbanceChange]
EVENT_KINDS: dict[str, type] = {"rotor_fault": RotorFault, "payload_change": PayloadChange, "disturbance_change": DisturbanceChange}
