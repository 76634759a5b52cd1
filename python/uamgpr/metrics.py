"""Re-exports, for scripts that import ``uamgpr.metrics``: the module is now
:mod:`uamgpr.sim.metrics`."""

from __future__ import annotations

from .sim.metrics import (
    AFTER_CHANGE_WINDOW_S,
    AXES,
    RECOVERY_BAND_DEG,
    change_metrics,
    flight_metrics,
    reduced_metrics,
    reduction,
    saturation_fraction,
)

__all__ = [
    "AFTER_CHANGE_WINDOW_S",
    "AXES",
    "RECOVERY_BAND_DEG",
    "change_metrics",
    "flight_metrics",
    "reduced_metrics",
    "reduction",
    "saturation_fraction",
]
