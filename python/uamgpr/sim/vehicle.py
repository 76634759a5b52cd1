"""The vehicle and gains as JSON data: one field list for scenario files, model-file
contexts (:class:`uamgpr.learn.model_file.TrainingContext`) and exported firmware
(:mod:`uamgpr.firmware.export`)."""

from __future__ import annotations

from typing import Any

from .._core import AutopilotGains, VehicleParams

__all__ = ["VEHICLE_FIELDS", "gains_json", "vehicle_json"]

#: The fields of a ``VehicleParams``, in the order files and exported code list them.
VEHICLE_FIELDS = ("mass", "inertia", "arm", "actuator_time_constant", "thrust_max", "coaxial_efficiency",
                  "torque_coefficient", "gravity")  # fmt: skip


def vehicle_json(v: VehicleParams) -> dict[str, Any]:
    """A vehicle's parameters as JSON data (tuples as lists), in :data:`VEHICLE_FIELDS`'
    order: a scenario file's ``[vehicle]``, a model file's ``context.vehicle``, and what
    :mod:`uamgpr.firmware.export` writes."""
    return {f: list(x) if isinstance(x := getattr(v, f), tuple) else x for f in VEHICLE_FIELDS}


def gains_json(g: AutopilotGains) -> dict[str, list[float]]:
    """Autopilot gains as JSON data (``tau_outer``, ``tau_inner`` as lists)."""
    return {"tau_outer": list(g.tau_outer), "tau_inner": list(g.tau_inner)}

