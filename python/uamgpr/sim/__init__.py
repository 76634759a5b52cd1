"""Flying: scenarios and their flight conditions, closed-loop simulation, results and
metrics.

* :mod:`~uamgpr.sim.conditions`: commands, model mismatch, wind, gusts, turbulence,
  aerodynamics, sensors, events;
* :mod:`~uamgpr.sim.scenario`: :class:`Scenario` and its TOML document;
* :mod:`~uamgpr.sim.vehicle`: the vehicle and gains as JSON data;
* :mod:`~uamgpr.sim.flight`: :func:`simulate` and :class:`SimulationResult`;
* :mod:`~uamgpr.sim.metrics`: tracking and estimation metrics of a flight;
* :mod:`~uamgpr.sim.scenarios`: the paper's named scenarios.
"""

from __future__ import annotations

from . import metrics, scenarios
from .conditions import (
    TURBULENCE_ALTITUDE,
    TURBULENCE_W20,
    Disturbance,
    DisturbanceChange,
    Event,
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
from .flight import DEFAULT_MAX_SAMPLES, SimulationResult, simulate
from .scenario import Scenario
from .vehicle import VEHICLE_FIELDS, gains_json, vehicle_json

__all__ = [
    "DEFAULT_MAX_SAMPLES",
    "TURBULENCE_ALTITUDE",
    "TURBULENCE_W20",
    "VEHICLE_FIELDS",
    "Disturbance",
    "DisturbanceChange",
    "Event",
    "Gust",
    "ModelMismatch",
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
    "metrics",
    "scenarios",
    "simulate",
    "vehicle_json",
]
