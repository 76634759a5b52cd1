"""Training contexts for test models (what a model file of format version 3 records)."""

from __future__ import annotations

import uamgpr
from uamgpr.data import DEFAULT_FEATURES, FEATURES
from uamgpr.gp import TrainingContext


def context(d: int) -> TrainingContext:
    """The paper's vehicle and gains, and d feature names: the paper's seven for d = 7,
    else the first d of uamgpr.data.FEATURES."""
    features = DEFAULT_FEATURES if d == len(DEFAULT_FEATURES) else FEATURES[:d]
    return TrainingContext(tuple(features), uamgpr.VehicleParams(), uamgpr.AutopilotGains())
