"""Re-exports, for scripts that import ``uamgpr.metrics``: the module is now
:mod:`uamgpr.sim.metrics`."""

from __future__ import annotations

from .sim.metrics import (
    AFTER_CHANGE_WINDOW_S,
    RECOVERY_BAND_DEG,
    AXES,
    change_metrics,
    flight_metrics,
    saturation_fraction,
    settled_mask,
    steady_state_windows,
)

__all__ = [
    "AFTER_CHANGE_WINDOW_S",
    "RECOVERY_BAND_DEG",
    "AXES",
    "change_metrics",
    "flight_metrics",
    "saturation_fraction",
    "settled_mask",
    "steady_state_windows",
]
