"""Re-exports, for scripts that import ``uamgpr.simulation``: scenarios and simulation now
live in :mod:`uamgpr.sim` (:mod:`~uamgpr.sim.conditions`, :mod:`~uamgpr.sim.scenario`,
:mod:`~uamgpr.sim.flight`, :mod:`~uamgpr.sim.vehicle`)."""

from __future__ import annotations

from .sim.conditions import (
    TURBULENCE_ALTITUDE,
    TURBULENCE_W20,
    Disturbance,
    DisturbanceChange,
    Event,
    Gust,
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
from .sim.vehicle import VEHICLE_FIELDS, gains_json, vehicle_json

__all__ = [
    "DEFAULT_MAX_SAMPLES",
    "TURBULENCE_ALTITUDE",
    "TURBULENCE_W20",
    "VEHICLE_FIELDS",
    "Disturbance",
    "DisturbanceChange",
    "Event",
    "Gust",
    "PayloadChange",
    "RotorAero",
    "RotorFault",
    "Scenario",
    "Sensors",
    "SimulationResult",
    "StepCommand",
    "Turbulence",
    "Wind",
    "gains_json",
    "simulate",
    "vehicle_json",
]
