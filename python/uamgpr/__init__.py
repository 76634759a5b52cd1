"""uamgpr: GPR-compensated attitude autopilot for an octa-rotor air taxi.

The flight-critical mathematics lives in a ``no_std`` Rust core (``uamgpr._core``);
this package is its Python face, by topic:

* :mod:`uamgpr.sim`: scenarios, flight conditions, simulation, metrics;
* :mod:`uamgpr.learn`: features, training data, GP fitting, model files, controllers;
* :mod:`uamgpr.campaign`: Monte Carlo campaigns (spec, runs, executors, store, table,
  report);
* :mod:`uamgpr.firmware`: export for a flight computer;
* :mod:`uamgpr.study`: the paper's study and its figures;
* :mod:`uamgpr.validation` (every input check) and :mod:`uamgpr.errors`;
* :mod:`uamgpr.cli`: the command line.

The modules of earlier releases (``uamgpr.simulation``, ``gp``, ``data``, ``scenarios``,
``metrics``, ``reproduce``, ``export``, ``plotting``, ``campaign_report``) re-export
their names from these.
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
from .learn.gp import GaussianProcess, GPConvergenceWarning, GPScaleFloorWarning
from .learn.model_file import TrainingContext
from .sim.conditions import (
    Disturbance,
    DisturbanceChange,
    Gust,
    ModelMismatch,
    PayloadChange,
    RotorAero,
    RotorFault,
    Sensors,
    StepCommand,
    Turbulence,
    Wind,
)
from .sim.flight import DEFAULT_MAX_SAMPLES, SimulationResult, simulate
from .sim.scenario import Scenario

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
    "GPScaleFloorWarning",
    "GaussianProcess",
    "KernelMatrixError",
    "ModelFileError",
    "ModelMismatch",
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
