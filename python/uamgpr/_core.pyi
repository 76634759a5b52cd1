"""Type stubs of the native module ``uamgpr._core`` (checked by mypy's stubtest)."""

from collections.abc import Sequence
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

__all__ = [
    "Allocation",
    "Allocator",
    "Autopilot",
    "AutopilotGains",
    "AutopilotOutput",
    "CORE_GP_CAPACITY",
    "CORE_GP_MAX_INPUTS",
    "CoreGaussianProcess",
    "DRYDEN_ALTITUDE_RANGE",
    "DRYDEN_MAX_SPEED",
    "DEFAULT_HYBRID_OBSERVER_GAIN",
    "DEFAULT_MAX_SAMPLES",
    "MAX_BATCH_ROWS",
    "DEFAULT_INDI_CUTOFF_HZ",
    "DEFAULT_OBSERVER_GAIN",
    "DEFAULT_ONLINE_ERROR_THRESHOLD",
    "DEFAULT_ONLINE_MAX_RATE",
    "DEFAULT_ONLINE_MIN_INTERVAL",
    "DEFAULT_ONLINE_WINDOW",
    "DisturbanceEvent",
    "EULER_LIMIT_DEG",
    "Estimator",
    "FEATURE_VARIANTS",
    "FlightStepper",
    "GpPosterior",
    "GpTrainer",
    "GustConfig",
    "MAX_DELAY_STEPS",
    "MAX_GUSTS",
    "NUM_ROTORS",
    "PayloadEvent",
    "RotorAeroConfig",
    "RotorFaultEvent",
    "SensorConfig",
    "TURBULENCE_W20",
    "TurbulenceConfig",
    "VehicleParams",
    "WindConfig",
    "core_gp_from_parts",
    "data_sha256",
    "reduce_flight",
    "gyro_errors",
    "simulate",
    "turbulence_scales",
    "turbulence_series",
]

NUM_ROTORS: int
EULER_LIMIT_DEG: float
MAX_GUSTS: int
MAX_DELAY_STEPS: int
DEFAULT_MAX_SAMPLES: int
# Most rows one ``Allocator.allocate_many`` call takes.
MAX_BATCH_ROWS: int
# The estimators' defaults, written once in the core.
DEFAULT_OBSERVER_GAIN: float
DEFAULT_INDI_CUTOFF_HZ: float
DEFAULT_HYBRID_OBSERVER_GAIN: float
DEFAULT_ONLINE_WINDOW: int
DEFAULT_ONLINE_ERROR_THRESHOLD: float
DEFAULT_ONLINE_MIN_INTERVAL: float
DEFAULT_ONLINE_MAX_RATE: float

# --- Flight conditions: frozen, validated once by the core; errors name `path.field` ---

#: W20 of MIL-F-8785C by intensity name (m/s), the core's table.
TURBULENCE_W20: dict[str, float]
#: Altitudes of the low-altitude Dryden form (m), the core's range.
DRYDEN_ALTITUDE_RANGE: tuple[float, float]
DRYDEN_MAX_SPEED: float

@final
class WindConfig:
    def __new__(cls, *, north: float, east: float, down: float, path: str = "wind") -> WindConfig: ...
    @property
    def vector(self) -> tuple[float, float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class GustConfig:
    def __new__(
        cls, *, onset: float, amplitude: _ArrayLike, length: _ArrayLike, speed: float, shape: str, path: str = "gust"
    ) -> GustConfig: ...
    @property
    def onset(self) -> float: ...
    @property
    def amplitude(self) -> tuple[float, float, float]: ...
    @property
    def length(self) -> tuple[float, float, float]: ...
    @property
    def speed(self) -> float: ...
    @property
    def shape(self) -> Literal["full", "ramp_hold"]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class TurbulenceConfig:
    def __new__(
        cls,
        *,
        wind_speed_20ft: float,
        altitude: float,
        airspeed: float,
        min_airspeed: float,
        direction: float,
        seed: int,
        path: str = "turbulence",
    ) -> TurbulenceConfig: ...
    @property
    def wind_speed_20ft(self) -> float: ...
    @property
    def altitude(self) -> float: ...
    @property
    def airspeed(self) -> float: ...
    @property
    def min_airspeed(self) -> float: ...
    @property
    def direction(self) -> float: ...
    @property
    def seed(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class RotorAeroConfig:
    def __new__(
        cls,
        *,
        rotor_drag: float,
        flapping: float,
        reference_thrust: float,
        rotor_height: float,
        drag_area: _ArrayLike,
        centre_of_pressure: _ArrayLike,
        air_density: float,
        path: str = "aero",
    ) -> RotorAeroConfig: ...
    @property
    def rotor_drag(self) -> float: ...
    @property
    def flapping(self) -> float: ...
    @property
    def reference_thrust(self) -> float: ...
    @property
    def rotor_height(self) -> float: ...
    @property
    def drag_area(self) -> tuple[float, float, float]: ...
    @property
    def centre_of_pressure(self) -> tuple[float, float, float]: ...
    @property
    def air_density(self) -> float: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class SensorConfig:
    def __new__(
        cls,
        *,
        gyro_noise_density: float,
        gyro_bias_random_walk: float,
        gyro_bias: _ArrayLike,
        attitude_noise: float,
        attitude_bias: _ArrayLike,
        delay_steps: int,
        seed: int,
        path: str = "sensors",
    ) -> SensorConfig: ...
    @property
    def gyro_noise_density(self) -> float: ...
    @property
    def gyro_bias_random_walk(self) -> float: ...
    @property
    def gyro_bias(self) -> tuple[float, float, float]: ...
    @property
    def attitude_noise(self) -> float: ...
    @property
    def attitude_bias(self) -> tuple[float, float, float]: ...
    @property
    def delay_steps(self) -> int: ...
    @property
    def seed(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class RotorFaultEvent:
    def __new__(
        cls, *, time: float, rotor: int, health: float, detection_delay: float, path: str = "rotor_fault"
    ) -> RotorFaultEvent: ...
    @property
    def time(self) -> float: ...
    @property
    def rotor(self) -> int: ...
    @property
    def health(self) -> float: ...
    @property
    def detection_delay(self) -> float: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class PayloadEvent:
    def __new__(
        cls, *, time: float, mass: float, position: _ArrayLike, path: str = "payload_change"
    ) -> PayloadEvent: ...
    @property
    def time(self) -> float: ...
    @property
    def mass(self) -> float: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class DisturbanceEvent:
    def __new__(
        cls,
        *,
        time: float,
        rate: _ArrayLike | None = None,
        wind: WindConfig | None = None,
        path: str = "disturbance_change",
    ) -> DisturbanceEvent: ...
    @property
    def time(self) -> float: ...
    @property
    def rate(self) -> tuple[float, float, float] | None: ...
    @property
    def wind(self) -> tuple[float, float, float] | None: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class VehicleParams:
    def __new__(
        cls,
        *,
        mass: float | None = None,
        inertia: _ArrayLike | None = None,
        arm: _ArrayLike | None = None,
        actuator_time_constant: float | None = None,
        thrust_max: float | None = None,
        coaxial_efficiency: float | None = None,
        torque_coefficient: float | None = None,
        gravity: float | None = None,
    ) -> VehicleParams: ...
    @property
    def mass(self) -> float: ...
    @property
    def inertia(self) -> tuple[float, float, float]: ...
    @property
    def arm(self) -> tuple[float, float]: ...
    @property
    def actuator_time_constant(self) -> float: ...
    @property
    def thrust_max(self) -> float: ...
    @property
    def coaxial_efficiency(self) -> float: ...
    @property
    def torque_coefficient(self) -> float: ...
    @property
    def gravity(self) -> float: ...
    def with_inertia_scaled(self, factor: float) -> VehicleParams: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class AutopilotGains:
    def __new__(
        cls, *, tau_outer: _ArrayLike | None = None, tau_inner: _ArrayLike | None = None
    ) -> AutopilotGains: ...
    @property
    def tau_outer(self) -> tuple[float, float, float]: ...
    @property
    def tau_inner(self) -> tuple[float, float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class Allocation:
    @property
    def throttle(self) -> _F64: ...
    @property
    def achieved(self) -> _F64: ...
    @property
    def unallocated(self) -> _F64: ...

@final
class Allocator:
    def __new__(
        cls, params: VehicleParams, *, method: str = "saturation_aware", failed_rotors: Sequence[int] | None = None
    ) -> Allocator: ...
    @property
    def effectiveness(self) -> _F64: ...
    @property
    def pseudo_inverse(self) -> _F64: ...
    @property
    def method(self) -> str: ...
    @property
    def failed_rotors(self) -> list[int]: ...
    @property
    def health(self) -> list[float]: ...
    def with_health(self, health: _ArrayLike) -> Allocator: ...
    def allocate(self, thrust: float, moment: _ArrayLike) -> Allocation: ...
    def allocate_many(self, wrenches: _ArrayLike) -> _F64: ...

@final
class AutopilotOutput:
    @property
    def throttle(self) -> _F64: ...
    @property
    def rate_command(self) -> _F64: ...
    @property
    def moment_command(self) -> _F64: ...
    @property
    def thrust_command(self) -> float: ...
    @property
    def allocation(self) -> Allocation: ...
    @property
    def estimate(self) -> _F64: ...
    @property
    def estimate_variance(self) -> _F64: ...

@final
class Autopilot:
    def __new__(
        cls,
        params: VehicleParams,
        gains: AutopilotGains | None = None,
        *,
        allocation: str = "saturation_aware",
        failed_rotors: Sequence[int] | None = None,
    ) -> Autopilot: ...
    @property
    def params(self) -> VehicleParams: ...
    @property
    def gains(self) -> AutopilotGains: ...
    @property
    def allocation(self) -> str: ...
    @property
    def failed_rotors(self) -> list[int]: ...
    def with_rotor_health(self, health: _ArrayLike) -> Autopilot: ...
    def step(
        self,
        euler: _ArrayLike,
        rates: _ArrayLike,
        velocity: _ArrayLike,
        command: _ArrayLike,
        disturbance_estimate: _ArrayLike | None = None,
        *,
        estimator: Estimator | None = None,
        dt: float | None = None,
        time: float | None = None,
    ) -> AutopilotOutput: ...

@final
class Estimator:
    @staticmethod
    def none() -> Estimator: ...
    @staticmethod
    def oracle(disturbance: _ArrayLike) -> Estimator: ...
    @staticmethod
    def truth(delay_steps: int | None = None) -> Estimator: ...
    @staticmethod
    def truth_indi(model: VehicleParams, dt: float, cutoff_hz: float | None = None) -> Estimator: ...
    @staticmethod
    def observer(model: VehicleParams, gain: _ArrayLike | None = None) -> Estimator: ...
    @staticmethod
    def indi(model: VehicleParams, dt: float, cutoff_hz: float | None = None) -> Estimator: ...
    @staticmethod
    def gpr(
        models: list[CoreGaussianProcess],
        features: list[str],
        with_variance: bool = True,
        actuator_time_constant: float = 0.0,
        dtype: Literal["float64", "float32"] = "float64",
        prediction_interval: int | None = None,
        variance_interval: int | None = None,
    ) -> Estimator: ...
    @staticmethod
    def hybrid(
        models: list[CoreGaussianProcess], features: list[str], model: VehicleParams, gain: _ArrayLike | None = None,
        prediction_interval: int | None = None, variance_interval: int | None = None,
    ) -> Estimator: ...
    @staticmethod
    def hybrid_indi(
        models: list[CoreGaussianProcess], features: list[str], model: VehicleParams, dt: float,
        cutoff_hz: float | None = None, prediction_interval: int | None = None, variance_interval: int | None = None,
    ) -> Estimator: ...
    @staticmethod
    def online(
        models: list[CoreGaussianProcess],
        features: list[str],
        model: VehicleParams,
        gain: _ArrayLike | None = None,
        window: int | None = None,
        error_threshold: float | None = None,
        variance_threshold: float | None = None,
        min_interval: float | None = None,
        max_rate: float | None = None,
        removal: str = "nearest",
        max_age: float | None = None,
        prediction_interval: int | None = None,
        variance_interval: int | None = None,
    ) -> Estimator: ...
    @staticmethod
    def online_indi(
        models: list[CoreGaussianProcess],
        features: list[str],
        model: VehicleParams,
        dt: float,
        cutoff_hz: float | None = None,
        window: int | None = None,
        error_threshold: float | None = None,
        variance_threshold: float | None = None,
        min_interval: float | None = None,
        max_rate: float | None = None,
        removal: str = "nearest",
        max_age: float | None = None,
        prediction_interval: int | None = None,
        variance_interval: int | None = None,
    ) -> Estimator: ...
    def learning_stats(self) -> dict[str, list[int]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]: ...
    @property
    def kind(self) -> str: ...
    def estimate(
        self, euler: _ArrayLike, rates: _ArrayLike, velocity: _ArrayLike, command: _ArrayLike, time: float | None = None
    ) -> tuple[_F64, _F64]: ...
    def update(self, allocated_moment: _ArrayLike, dt: float) -> None: ...
    def reset(self) -> None: ...

def simulate(
    plant: VehicleParams,
    autopilot: Autopilot,
    *,
    disturbance: _ArrayLike,
    command_times: _ArrayLike,
    command_euler: _ArrayLike,
    duration: float,
    dt: float,
    substeps: int | None = None,
    plant_failed_rotors: Sequence[int] | None = None,
    estimator: Estimator | None = None,
    cg_offset: _ArrayLike | None = None,
    aero: RotorAeroConfig | None = None,
    wind: WindConfig | None = None,
    gusts: Sequence[GustConfig] | None = None,
    turbulence: TurbulenceConfig | None = None,
    sensors: SensorConfig | None = None,
    events: Sequence[RotorFaultEvent | PayloadEvent | DisturbanceEvent] | None = None,
    max_samples: int | None = None,
    reduce: dict[str, Any] | None = None,
) -> dict[str, Any]: ...

@final
class FlightStepper:
    def __new__(
        cls,
        plant: VehicleParams,
        autopilot: Autopilot,
        *,
        disturbance: _ArrayLike,
        command_times: _ArrayLike,
        command_euler: _ArrayLike,
        duration: float,
        dt: float,
        substeps: int | None = None,
        plant_failed_rotors: Sequence[int] | None = None,
        estimator: Estimator | None = None,
        cg_offset: _ArrayLike | None = None,
        aero: RotorAeroConfig | None = None,
        wind: WindConfig | None = None,
        gusts: Sequence[GustConfig] | None = None,
        turbulence: TurbulenceConfig | None = None,
        sensors: SensorConfig | None = None,
        events: Sequence[RotorFaultEvent | PayloadEvent | DisturbanceEvent] | None = None,
        level: Literal["attitude", "rates", "moments", "throttles"] = "attitude",
        action_low: _ArrayLike | None = None,
        action_high: _ArrayLike | None = None,
        observe_estimate: bool = False,
        loss_cost: float | None = None,
        info_sample: bool = False,
    ) -> FlightStepper: ...
    def observation(self) -> _F64: ...
    def transition(self, action: _ArrayLike | None = None) -> tuple[_F64, float, bool, bool, dict[str, Any]]: ...
    @property
    def steps(self) -> int: ...
    @property
    def duration_steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @staticmethod
    def layout() -> dict[str, tuple[int, int]]: ...

def core_gp_from_parts(dtype: str, parts: dict[str, Any]) -> CoreGaussianProcess: ...
def turbulence_scales(
    turbulence: TurbulenceConfig,
) -> tuple[tuple[float, float, float], tuple[float, float, float], float]: ...
def turbulence_series(turbulence: TurbulenceConfig, duration: float, dt: float) -> _F64: ...
def gyro_errors(sensors: SensorConfig, duration: float, dt: float) -> tuple[_F64, _F64]: ...
def reduce_flight(
    t: _F64,
    euler: _F64,
    command: _F64,
    moment_command: _F64,
    throttle: _F64,
    estimate: _F64,
    disturbance: _F64,
    reduce: dict[str, Any],
) -> dict[str, Any]: ...

# --- Gaussian process (issue 3) ---

CORE_GP_CAPACITY: int
CORE_GP_MAX_INPUTS: int
# (name, the core's ``Feature`` variant) per feature, a feature's code being its index
# (the core's list: ``Feature::ALL``).
FEATURE_VARIANTS: list[tuple[str, str]]

def data_sha256(parts: Sequence[dict[str, Any]], codes: Sequence[int], dtype: str = "float64") -> str: ...

@final
class GpTrainer:
    def __new__(cls, x: _ArrayLike, y: _ArrayLike, *, kernel: str = "ard", noise_floor: float = 1e-6) -> GpTrainer: ...
    @property
    def n(self) -> int: ...
    @property
    def d(self) -> int: ...
    @property
    def kernel(self) -> str: ...
    @property
    def noise_floor(self) -> float: ...
    @property
    def num_parameters(self) -> int: ...
    @property
    def input_offset(self) -> _F64: ...
    @property
    def input_scale(self) -> _F64: ...
    @property
    def output_offset(self) -> float: ...
    @property
    def output_scale(self) -> float: ...
    def log_marginal_likelihood(self, theta: _ArrayLike) -> float: ...
    def log_marginal_likelihoods(self, thetas: _ArrayLike, *, threads: int = 1) -> _F64: ...
    def log_marginal_likelihood_and_gradient(self, theta: _ArrayLike) -> tuple[float, _F64]: ...
    def maximise(
        self,
        starts: _ArrayLike,
        bounds: _ArrayLike,
        *,
        gtol: float = 1e-6,
        ftol: float = 1e-10,
        max_iterations: int = 1000,
        threads: int = 1,
    ) -> tuple[_F64, float, list[tuple[_F64, float, int, int, int, str]]]: ...
    def posterior(self, theta: _ArrayLike) -> GpPosterior: ...

@final
class GpPosterior:
    @property
    def n(self) -> int: ...
    @property
    def d(self) -> int: ...
    @property
    def kernel(self) -> str: ...
    @property
    def signal_variance(self) -> float: ...
    @property
    def length_scales(self) -> _F64: ...
    @property
    def noise_variance(self) -> float: ...
    @property
    def jitter(self) -> float: ...
    @property
    def input_offset(self) -> _F64: ...
    @property
    def input_scale(self) -> _F64: ...
    @property
    def output_offset(self) -> float: ...
    @property
    def output_scale(self) -> float: ...
    @property
    def log_marginal_likelihood(self) -> float: ...
    @property
    def inputs(self) -> _F64: ...
    @property
    def cholesky_factor(self) -> _F64: ...
    @property
    def alpha(self) -> _F64: ...
    def predict(self, x: _ArrayLike, return_std: bool = False, include_noise: bool = False) -> Any: ...
    def predict_one(self, x: _ArrayLike, return_std: bool = False, include_noise: bool = False) -> Any: ...
    def to_core(self, dtype: str = "float64") -> CoreGaussianProcess: ...
    def check_stored(self, cholesky_factor: _ArrayLike, alpha: _ArrayLike, rtol: float) -> None: ...

@final
class CoreGaussianProcess:
    def __eq__(self, value: object, /) -> bool: ...
    @property
    def n(self) -> int: ...
    @property
    def capacity(self) -> int: ...
    @property
    def d(self) -> int: ...
    @property
    def dtype(self) -> str: ...
    @property
    def size_bytes(self) -> int: ...
    def mean(self, x: _ArrayLike) -> float: ...
    def mean_and_variance(self, x: _ArrayLike, include_noise: bool = False) -> tuple[float, float]: ...
    def predict(self, x: _ArrayLike, return_std: bool = False, include_noise: bool = False) -> Any: ...
    def __reduce__(self) -> tuple[Any, tuple[str, dict[str, Any]]]: ...
