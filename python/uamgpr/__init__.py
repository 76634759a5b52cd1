"""uamgpr: GPR-compensated attitude autopilot for an octa-rotor air taxi.

The flight-critical mathematics lives in a ``no_std`` Rust core (``uamgpr._core``);
this package is its Python face.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from . import data, scenarios
from ._core import (
    EULER_LIMIT_DEG,
    NUM_ROTORS,
    Allocation,
    Allocator,
    Autopilot,
    AutopilotGains,
    AutopilotOutput,
    Estimator,
    VehicleParams,
)
from .errors import (
    DivergenceError,
    KernelMatrixError,
    ModelFileError,
    ParameterError,
    SingularityError,
    UamgprError,
)
from .gp import GaussianProcess, GPConvergenceWarning, TrainingContext
from .simulation import (
    DEFAULT_MAX_SAMPLES,
    Disturbance,
    DisturbanceChange,
    Gust,
    PayloadChange,
    RotorAero,
    RotorFault,
    Scenario,
    Sensors,
    SimulationResult,
    StepCommand,
    Turbulence,
    Wind,
    simulate,
)

try:
    __version__ = _version("uamgpr")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

__all__ = [
    "__version__",
    "DEFAULT_MAX_SAMPLES",
    "DivergenceError",
    "DisturbanceChange",
    "Gust",
    "PayloadChange",
    "RotorAero",
    "RotorFault",
    "Sensors",
    "Turbulence",
    "Wind",
    "EULER_LIMIT_DEG",
    "NUM_ROTORS",
    "Allocation",
    "Allocator",
    "Autopilot",
    "AutopilotGains",
    "AutopilotOutput",
    "Disturbance",
    "Estimator",
    "GPConvergenceWarning",
    "GaussianProcess",
    "KernelMatrixError",
    "ModelFileError",
    "ParameterError",
    "Scenario",
    "SimulationResult",
    "SingularityError",
    "StepCommand",
    "TrainingContext",
    "UamgprError",
    "VehicleParams",
    "data",
    "scenarios",
    "simulate",
]
