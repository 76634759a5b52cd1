"""Re-exports, for scripts that import ``uamgpr.gp``: the module is now
:mod:`uamgpr.learn.gp`.
The model file's format is :mod:`uamgpr.learn.model_file`."""

from __future__ import annotations

from .learn.gp import (
    DEFAULT_MAX_FILE_BYTES,
    DEFAULT_MAX_POINTS,
    FORMAT_NAME,
    FORMAT_VERSION,
    GPConvergenceWarning,
    GPScaleFloorWarning,
    GaussianProcess,
    HYPERPARAMETER_RANGE,
    MAX_ABS_VALUE,
    MAX_RESTARTS,
    OptimiserRun,
    TrainingContext,
)

__all__ = [
    "DEFAULT_MAX_FILE_BYTES",
    "DEFAULT_MAX_POINTS",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "GPConvergenceWarning",
    "GPScaleFloorWarning",
    "GaussianProcess",
    "HYPERPARAMETER_RANGE",
    "MAX_ABS_VALUE",
    "MAX_RESTARTS",
    "OptimiserRun",
    "TrainingContext",
]
