"""Re-exports, for scripts that import ``uamgpr.scenarios``: the module is now
:mod:`uamgpr.sim.scenarios`."""

from __future__ import annotations

from .sim.scenarios import (
    CASE1_DISTURBANCE_DEG,
    CASE2_STEPS,
    PASSENGER_CG_OFFSET,
    get,
    names,
)

__all__ = [
    "CASE1_DISTURBANCE_DEG",
    "CASE2_STEPS",
    "PASSENGER_CG_OFFSET",
    "get",
    "names",
]
