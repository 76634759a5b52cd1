"""Scenarios and closed-loop simulation.

A :class:`Scenario` is configuration only: the vehicle the autopilot believes in, the
disturbance (which may make the real plant differ from that model), gains, allocation,
the step commands, duration and rate. :func:`simulate` flies it inside the Rust core
with the interpreter released and returns a :class:`SimulationResult` of numpy arrays.

Units: SI, angles in radians, disturbances in rad/s² (helpers take degrees where named).
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core
from ._core import AutopilotGains, VehicleParams
from ._io import atomic_write
from .errors import ParameterError

__all__ = ["StepCommand", "Disturbance", "Scenario", "SimulationResult", "simulate"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class StepCommand:
    """From ``time`` (s) on, hold the attitude command (roll, pitch, yaw) in radians."""

    time: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    @classmethod
    def degrees(cls, time: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> StepCommand:
        """A step given in degrees."""
        return cls(time, math.radians(roll), math.radians(pitch), math.radians(yaw))


@dataclass(frozen=True)
class Disturbance:
    """What differs between the autopilot's model and the real plant.

    ``rate``: a constant disturbance (d_p, d_q, d_r) on the rate dynamics, rad/s²
    (eqs. 22-24). ``inertia_error``: the plant's moments of inertia are
    ``(1 + inertia_error)`` times the model's (the paper's case 2 uses ±0.3).
    """

    rate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia_error: float = 0.0

    @classmethod
    def none(cls) -> Disturbance:
        """No disturbance, no model error."""
        return cls()

    @classmethod
    def constant_deg(cls, dp: float, dq: float, dr: float, inertia_error: float = 0.0) -> Disturbance:
        """A constant rate disturbance given in deg/s²."""
        return cls((math.radians(dp), math.radians(dq), math.radians(dr)), inertia_error)

    def __post_init__(self) -> None:
        if len(self.rate) != 3 or not all(math.isfinite(float(x)) for x in self.rate):
            raise ParameterError("disturbance.rate must be 3 finite numbers (rad/s²)")
        if not (math.isfinite(self.inertia_error) and self.inertia_error > -1.0):
            raise ParameterError("disturbance.inertia_error must be finite and > -1")


@dataclass(frozen=True)
class Scenario:
    """A closed-loop flight to simulate."""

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

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ParameterError("duration must be finite and positive (s)")
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ParameterError("rate_hz must be finite and positive (Hz)")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ParameterError("substeps must be an integer >= 1")
        times = [s.time for s in self.steps]
        if times != sorted(times):
            raise ParameterError("steps must be sorted by time")

    @property
    def plant(self) -> VehicleParams:
        """The real plant: the model with the inertia error applied."""
        return self.vehicle.with_inertia_scaled(1.0 + self.disturbance.inertia_error)

    def autopilot(self) -> _core.Autopilot:
        """The autopilot this scenario flies."""
        return _core.Autopilot(
            self.vehicle, self.gains, allocation=self.allocation, failed_rotors=list(self.failed_rotors)
        )

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)


_FIELDS = (
    "t", "euler", "rates", "velocity", "position", "command", "rate_command",
    "moment_command", "throttle", "unallocated", "disturbance", "estimate", "estimate_variance",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time histories of one flight, one row per control step (sampled at its start).

    ``t`` (n,) s; ``euler``, ``command`` (n, 3) rad; ``rates`` (n, 3) rad/s;
    ``velocity`` (n, 3) m/s body; ``position`` (n, 3) m NED; ``rate_command`` (n, 3);
    ``moment_command`` (n, 3) N·m; ``throttle`` (n, 8) commanded rotor throttles;
    ``unallocated`` (n, 4) wrench [ΣF_z, L, M, N] the rotors could not produce;
    ``disturbance`` (n, 3) the true disturbance on the rate dynamics as the autopilot's
    model sees it, rad/s²; ``estimate`` and ``estimate_variance`` (n, 3) the estimator's.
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

    def arrays(self) -> dict[str, FloatArray]:
        """The time histories by name."""
        return {name: getattr(self, name) for name in _FIELDS}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the arrays to a ``.npz`` file, atomically."""

        def write(f: Any) -> None:
            buf = io.BytesIO()
            payload: dict[str, Any] = {"scenario": np.array(self.scenario.name), **self.arrays()}
            np.savez(buf, **payload)
            f.write(buf.getvalue())

        return atomic_write(path, write)


def simulate(scenario: Scenario, estimator: _core.Estimator | None = None) -> SimulationResult:
    """Fly ``scenario`` in closed loop (plant, autopilot, allocation) inside Rust, with
    ``estimator`` compensating the disturbance in the inner loop (none by default)."""
    steps: Sequence[StepCommand] = scenario.steps
    times = np.array([s.time for s in steps], dtype=np.float64)
    euler = np.array([[s.roll, s.pitch, s.yaw] for s in steps], dtype=np.float64).reshape(-1, 3)
    raw = _core.simulate(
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
    )
    # One (n, k) block from the core; each field is a view of its columns.
    data = raw["data"]
    fields = {
        name: data[:, start] if width == 1 else data[:, start : start + width]
        for name, (start, width) in raw["layout"].items()
    }
    return SimulationResult(scenario=scenario, **fields)
