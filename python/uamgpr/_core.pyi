"""Type stubs of the native module ``uamgpr._core`` (checked by mypy's stubtest)."""

from typing import Any, final

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

NUM_ROTORS: int
EULER_LIMIT_DEG: float

@final
class VehicleParams:
    def __new__(
        cls,
        *,
        mass: float = 320.0,
        inertia: _ArrayLike | None = None,
        arm: _ArrayLike | None = None,
        actuator_time_constant: float = 0.01,
        thrust_max: float = 925.0,
        coaxial_efficiency: float = 0.85,
        torque_coefficient: float = 0.05,
        gravity: float = 9.81,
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
    def __eq__(self, other: object) -> bool: ...

@final
class AutopilotGains:
    def __new__(
        cls, *, tau_outer: _ArrayLike | None = None, tau_inner: _ArrayLike | None = None
    ) -> AutopilotGains: ...
    @property
    def tau_outer(self) -> tuple[float, float, float]: ...
    @property
    def tau_inner(self) -> tuple[float, float, float]: ...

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
        cls, params: VehicleParams, *, method: str = "saturation_aware", failed_rotors: list[int] = ...
    ) -> Allocator: ...
    @property
    def effectiveness(self) -> _F64: ...
    @property
    def pseudo_inverse(self) -> _F64: ...
    @property
    def method(self) -> str: ...
    @property
    def failed_rotors(self) -> list[int]: ...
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

@final
class Autopilot:
    def __new__(
        cls,
        params: VehicleParams,
        gains: AutopilotGains | None = None,
        *,
        allocation: str = "saturation_aware",
        failed_rotors: list[int] = ...,
    ) -> Autopilot: ...
    @property
    def params(self) -> VehicleParams: ...
    @property
    def gains(self) -> AutopilotGains: ...
    @property
    def allocation(self) -> str: ...
    @property
    def failed_rotors(self) -> list[int]: ...
    def step(
        self,
        euler: _ArrayLike,
        rates: _ArrayLike,
        velocity: _ArrayLike,
        command: _ArrayLike,
        disturbance_estimate: _ArrayLike | None = None,
    ) -> AutopilotOutput: ...

def simulate(
    plant: VehicleParams,
    autopilot: Autopilot,
    *,
    disturbance: _ArrayLike,
    command_times: _ArrayLike,
    command_euler: _ArrayLike,
    duration: float,
    dt: float,
    substeps: int = 1,
    plant_failed_rotors: list[int] = ...,
) -> dict[str, Any]: ...

# --- Gaussian process (issue 3) ---
