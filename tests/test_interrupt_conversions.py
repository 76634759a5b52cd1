"""Ctrl-C inside a conversion is an interrupt, not bad input (issue 22).

A SIGINT that arrives while the native module converts an argument runs Python's
handler in whatever Python code the conversion calls (an ``__iter__``, ``__len__``,
``__array__``, numpy's own). The KeyboardInterrupt it raises must come out of the call
as it is: read as the argument's fault, it became a ParameterError, and a dry run that
records invalid scenarios and goes on then never stopped (CI's flaky SIGINT test).

Every argument of the native entry points below is given an object whose every
conversion protocol raises KeyboardInterrupt; when the binding asked the object
anything, the call must raise KeyboardInterrupt."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from uamgpr import _core


class Interrupting:
    """Raises KeyboardInterrupt from every way of reading it as a number, an array or a
    sequence, and counts the times it was asked."""

    asked = 0

    def _interrupt(self, *_args: object, **_kwargs: object) -> Any:
        Interrupting.asked += 1
        raise KeyboardInterrupt

    __array__ = __iter__ = __len__ = __getitem__ = __float__ = __index__ = __int__ = _interrupt


def _params() -> _core.VehicleParams:
    return _core.VehicleParams()


def _autopilot() -> _core.Autopilot:
    return _core.Autopilot(_params())


def _estimated() -> _core.Estimator:
    estimator = _core.Estimator.observer(_params())
    estimator.estimate([0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3)
    return estimator


N = 5
FLIGHT: dict[str, Any] = {"plant": _params(), "autopilot": None, "disturbance": [0.0, 0.0, 0.0], "command_times": [0.0],
          "command_euler": [[0.0, 0.0, 0.0]], "duration": 0.01, "dt": 0.005}  # fmt: skip
REDUCE: dict[str, Any] = {"windows": [(0.0, 0.01)], "transients": [(0.0, 0.01)], "first_end": 0.01, "known_failed": [(1, 0.0)],
          "nominal_euler": None, "change": None}  # fmt: skip
SERIES: dict[str, Any] = {"t": np.linspace(0.0, 0.02, N), **{k: np.zeros((N, 3)) for k in
          ("euler", "command", "moment_command", "estimate", "disturbance")}, "throttle": np.zeros((N, 8))}  # fmt: skip

#: name → (call, valid keyword arguments); each argument in turn is made Interrupting.
CALLS: dict[str, tuple[Callable[..., Any], dict[str, Any]]] = {
    "VehicleParams": (_core.VehicleParams, {"mass": 320.0, "inertia": [300.0, 300.0, 500.0], "arm": [2.0, 0.5],
                                            "actuator_time_constant": 0.05, "thrust_max": 1500.0,
                                            "coaxial_efficiency": 0.9, "torque_coefficient": 0.02,
                                            "gravity": 9.81}),
    "VehicleParams.with_inertia_scaled": (lambda **k: _params().with_inertia_scaled(**k), {"factor": 1.1}),
    "AutopilotGains": (_core.AutopilotGains, {"tau_outer": [0.5, 0.5, 0.5], "tau_inner": [0.1, 0.1, 0.1]}),
    "WindConfig": (_core.WindConfig, {"north": 1.0, "east": 0.0, "down": 0.0}),
    "GustConfig": (_core.GustConfig, {"onset": 1.0, "amplitude": [1.0, 0.0, 0.0], "length": [10.0, 10.0, 10.0],
                                      "speed": 10.0, "shape": "full"}),
    "TurbulenceConfig": (_core.TurbulenceConfig, {"wind_speed_20ft": 5.0, "altitude": 100.0, "airspeed": 10.0,
                                                  "min_airspeed": 1.0, "direction": 0.0, "seed": 1}),
    "RotorAeroConfig": (_core.RotorAeroConfig, {"rotor_drag": 0.1, "flapping": 0.01, "reference_thrust": 400.0,
                                                "rotor_height": 0.3, "drag_area": [1.0, 1.0, 2.0],
                                                "centre_of_pressure": [0.0, 0.0, -0.1], "air_density": 1.2}),
    "SensorConfig": (_core.SensorConfig, {"gyro_noise_density": 1e-4, "gyro_bias_random_walk": 1e-5,
                                          "gyro_bias": [0.0, 0.0, 0.0], "attitude_noise": 1e-3,
                                          "attitude_bias": [0.0, 0.0, 0.0], "delay_steps": 1, "seed": 1}),
    "RotorFaultEvent": (_core.RotorFaultEvent, {"time": 1.0, "rotor": 2, "health": 0.0, "detection_delay": 0.1}),
    "PayloadEvent": (_core.PayloadEvent, {"time": 1.0, "mass": 10.0, "position": [0.0, 0.0, 0.0]}),
    "DisturbanceEvent": (_core.DisturbanceEvent, {"time": 1.0, "rate": [0.1, 0.0, 0.0]}),
    "Allocator": (_core.Allocator, {"params": _params(), "failed_rotors": [1]}),
    "Allocator.with_health": (lambda **k: _core.Allocator(_params()).with_health(**k), {"health": [1.0] * 8}),
    "Allocator.allocate": (lambda **k: _core.Allocator(_params()).allocate(**k),
                           {"thrust": 3000.0, "moment": [0.0, 0.0, 0.0]}),
    "Allocator.allocate_many": (lambda **k: _core.Allocator(_params()).allocate_many(**k),
                                {"wrenches": [[3000.0, 0.0, 0.0, 0.0]]}),
    "Autopilot": (_core.Autopilot, {"params": _params(), "failed_rotors": [1]}),
    "Autopilot.with_rotor_health": (lambda **k: _autopilot().with_rotor_health(**k), {"health": [1.0] * 8}),
    "Autopilot.step": (lambda **k: _autopilot().step(**k), {"euler": [0.0] * 3, "rates": [0.0] * 3,
                                                            "velocity": [0.0] * 3, "command": [0.0] * 3,
                                                            "disturbance_estimate": [0.0] * 3, "dt": 0.01,
                                                            "time": 0.0}),
    "Estimator.oracle": (_core.Estimator.oracle, {"disturbance": [0.1, 0.2, 0.3]}),
    "Estimator.observer": (_core.Estimator.observer, {"model": _params(), "gain": [10.0, 10.0, 10.0]}),
    "Estimator.indi": (_core.Estimator.indi, {"model": _params(), "dt": 0.01, "cutoff_hz": 20.0}),
    "Estimator.estimate": (lambda **k: _core.Estimator.observer(_params()).estimate(**k),
                           {"euler": [0.0] * 3, "rates": [0.0] * 3, "velocity": [0.0] * 3, "command": [0.0] * 3,
                            "time": 0.0}),
    "Estimator.update": (lambda **k: _estimated().update(**k),
                         {"allocated_moment": [0.0] * 3, "dt": 0.01}),
    "simulate": (lambda **k: _core.simulate(**{**k, "autopilot": _autopilot()}),
                 {**FLIGHT, "plant_failed_rotors": [1], "cg_offset": [0.0] * 3, "substeps": 2, "max_samples": 10,
                  "gusts": [], "events": [], "reduce": REDUCE}),
    "simulate.reduce": (lambda **k: _core.simulate(**{**FLIGHT, "autopilot": _autopilot(), "reduce": k}), REDUCE),
    "FlightStepper": (lambda **k: _core.FlightStepper(**{**k, "autopilot": _autopilot()}),
                      {**FLIGHT, "level": "moments", "action_low": [-1.0] * 3, "action_high": [1.0] * 3}),
    "reduce_flight": (_core.reduce_flight, {**SERIES, "reduce": REDUCE}),
    "reduce_flight.reduce": (lambda **k: _core.reduce_flight(**SERIES, reduce=k), REDUCE),
    "GpTrainer": (_core.GpTrainer, {"x": np.linspace(0.0, 1.0, 10)[:, None], "y": np.linspace(0.0, 1.0, 10),
                                    "noise_floor": 1e-6}),
    "data_sha256": (_core.data_sha256, {"parts": [], "codes": [0]}),
}  # fmt: skip

CASES = [(name, argument) for name, (_, valid) in CALLS.items() for argument in valid]


@pytest.mark.parametrize("name", sorted(CALLS))
def test_the_valid_calls_are_valid(name: str) -> None:
    call, valid = CALLS[name]
    call(**valid)  # the baseline each interrupting argument departs from


@pytest.mark.parametrize(("name", "argument"), CASES, ids=[f"{n}-{a}" for n, a in CASES])
def test_an_interrupt_in_a_conversion_is_not_an_input_error(name: str, argument: str) -> None:
    call, valid = CALLS[name]
    Interrupting.asked = 0
    try:
        call(**{**valid, argument: Interrupting()})
    except KeyboardInterrupt:
        return
    except Exception as e:  # noqa: BLE001 - refused without asking the object: no interrupt to lose
        assert Interrupting.asked == 0, f"{name}({argument}=…) turned Ctrl-C into {type(e).__name__}: {e}"
        return
    assert Interrupting.asked == 0, f"{name}({argument}=…) swallowed Ctrl-C and went on"
