"""uamgpr: GPR-compensated attitude autopilot for an octa-rotor air taxi.

The flight-critical mathematics lives in a ``no_std`` Rust core (``uamgpr._core``);
this package is its Python face.
"""

from __future__ import annotations

from . import scenarios
from ._core import (
    EULER_LIMIT_DEG,
    NUM_ROTORS,
    Allocation,
    Allocator,
    Autopilot,
    AutopilotGains,
    AutopilotOutput,
    VehicleParams,
)
from .errors import ParameterError, SingularityError, UamgprError
from .simulation import Disturbance, Scenario, SimulationResult, StepCommand, simulate

__all__ = [
    "EULER_LIMIT_DEG",
    "NUM_ROTORS",
    "Allocation",
    "Allocator",
    "Autopilot",
    "AutopilotGains",
    "AutopilotOutput",
    "Disturbance",
    "ParameterError",
    "Scenario",
    "SimulationResult",
    "SingularityError",
    "StepCommand",
    "UamgprError",
    "VehicleParams",
    "scenarios",
    "simulate",
]
