"""Learning the disturbance: features, training data, GP fitting, the model file and its
digest, training the compensator's models, and the controller registry.

* :mod:`~uamgpr.learn.features`: the feature names (one list);
* :mod:`~uamgpr.learn.data`: the paper's training data;
* :mod:`~uamgpr.learn.gp`: :class:`GaussianProcess` fitting and prediction;
* :mod:`~uamgpr.learn.model_file`: the model file's format, :class:`TrainingContext`;
* :mod:`~uamgpr.learn.integrity`: the SHA-256 layout of a compensator, a model's parts;
* :mod:`~uamgpr.learn.training`: one GP per axis, the hybrid's structure-aware models;
* :mod:`~uamgpr.learn.controllers`: the controller registry and what each flies.
"""

from __future__ import annotations

from .features import DEFAULT_FEATURES, FEATURES, STRUCTURE_FEATURES
from .gp import GaussianProcess, GPConvergenceWarning, GPScaleFloorWarning, OptimiserRun
from .model_file import TrainingContext

__all__ = [
    "DEFAULT_FEATURES",
    "FEATURES",
    "STRUCTURE_FEATURES",
    "GPConvergenceWarning",
    "GPScaleFloorWarning",
    "GaussianProcess",
    "OptimiserRun",
    "TrainingContext",
]
