"""Tracking and estimation metrics of a flight, as reported by ``uamgpr reproduce`` and by
Monte Carlo campaigns.

All angles in degrees, disturbances in deg/s². For each axis (roll, pitch, yaw):

* ``steady_state_error_deg``: mean absolute attitude error over the last second before
  each new step command (and before the end of the run); the worst of those windows.
  ``steady_state_error_per_step_deg`` lists every window.
* ``rmse_vs_command_deg``: RMSE of attitude against the command over the whole run.
* ``rmse_vs_disturbance_free_deg``: RMSE of attitude against the disturbance-free flight
  (the ``nominal`` controller: the same commands flown by the model's own vehicle, with no
  disturbance, model error, wind, gusts, turbulence, CG offset, payload change or fault,
  perfect sensors and no compensation).
* ``estimate_rmse_degs2`` and ``estimate_rmse_first_s_degs2`` (estimators only): RMSE of
  the disturbance estimate against the true disturbance the autopilot's model sees
  (``SimulationResult.disturbance``), over the whole run and over its first second.
* ``peak_error_deg``: the largest absolute attitude error after the first second
  following each step command (so the step itself does not count; for time-varying
  disturbances: gusts, turbulence, faults).
* ``time_above_1deg_s``: time (s) the absolute attitude error is above 1 deg, outside
  those first seconds after each step.
* ``control_effort_nm``: RMS of the moment command (N·m) over the run.
* ``throttle_rate_rms_per_s``: the actuator activity, RMS over the control steps after
  the first and the working rotors of the throttle command's rate (u_k − u_{k−1})/Δt
  (1/s; the same for every axis). A rotor the allocator knows to have failed (below) does
  not count from then on.
* ``saturation_fraction``: fraction of the control steps in which a working rotor's
  throttle command is at 0 or 1 (the same for every axis). Rotors the allocator knows to
  have failed (``failed_rotors``, and totally failed rotors of ``RotorFault`` events once
  detected) are commanded 0 by design and do not count.

After a disturbance change (:func:`change_metrics`): ``recovery_time_s`` and
``estimate_rmse_after_change_degs2``.

Metrics use the true attitude, never the measured one. There is one metrics path: the
core's reducer (``uam_core::sim::MetricsReducer``), fed the recorded histories here
(``_core.reduce_flight``) and the samples of a flight while it flies in a campaign
(``_core.simulate(reduce=...)``); ``tests/reference_metrics.py`` is an independent numpy
reference the tests compare it with.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _core
from .conditions import RotorFault
from .flight import SimulationResult
from .scenario import Scenario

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

AXES = ("roll", "pitch", "yaw")
#: Error below which an attitude counts as recovered after a disturbance change (deg).
RECOVERY_BAND_DEG = 0.1
#: Window after a disturbance change over which the estimate RMSE is taken (s).
AFTER_CHANGE_WINDOW_S = 2.0


def reduction(scenario: Scenario, nominal_euler: Any | None = None, change_time: float | None = None) -> dict[str, Any]:
    """What the core reduces of a flight of ``scenario``: the last second before each new
    step and before the end (steady-state windows); the first second after each step,
    left out of the peak error; the first second of the flight for the estimate error;
    the rotors the allocator knows to have failed (numbers 1..8) and from when; the
    nominal flight's attitude (rad, one row per sample), if any; and a disturbance change
    at ``change_time`` (s), if any."""
    ends = [s.time for s in scenario.steps[1:]] + [scenario.duration]
    known = [(r, -math.inf) for r in scenario.failed_rotors]
    known += [(e.rotor, e.time + e.detection_delay) for e in scenario.events
              if isinstance(e, RotorFault) and e.effectiveness == 0.0]  # fmt: skip
    change = None if change_time is None else (change_time, change_time + AFTER_CHANGE_WINDOW_S, RECOVERY_BAND_DEG)
    return {
        "windows": [(end - 1.0, end) for end in ends],
        "transients": [(s.time, s.time + 1.0) for s in scenario.steps],
        "first_end": 1.0,  # the first sample is at t = 0
        "known_failed": known,
        "nominal_euler": nominal_euler,
        "change": change,
    }


def reduced_metrics(scenario: Scenario, reduced: dict[str, Any], estimator: bool) -> dict[str, dict[str, float]]:
    """The metrics (without the per-step lists) from the core's reduction of a flight of
    ``scenario`` (``reduced``, as ``_core.reduce_flight`` or ``_core.simulate(reduce=...)``
    return it)."""
    n = reduced["samples"]
    dt = reduced["dt"] if n > 1 else 1.0 / scenario.rate_hz
    windows = reduced["window_mean_abs_error"]
    out: dict[str, dict[str, float]] = {}
    for i, axis in enumerate(AXES):
        m = {
            "steady_state_error_deg": float(max(w[i] for w in windows)),
            "rmse_vs_command_deg": math.sqrt(reduced["error_sq"][i] / n),
            "peak_error_deg": float(reduced["peak"][i]),
            "time_above_1deg_s": float(reduced["above"][i] * dt),
            "control_effort_nm": math.sqrt(reduced["moment_sq"][i] / n),
            "saturation_fraction": reduced["saturated"] / n,
            "throttle_rate_rms_per_s": math.sqrt(reduced["throttle_rate_sq"] / max(reduced["throttle_rate_terms"], 1)),
        }
        if reduced["nominal_sq"] is not None:
            m["rmse_vs_disturbance_free_deg"] = math.sqrt(reduced["nominal_sq"][i] / n)
        if estimator:
            m["estimate_rmse_degs2"] = math.sqrt(reduced["estimate_sq"][i] / n)
            m["estimate_rmse_first_s_degs2"] = math.sqrt(reduced["estimate_first_sq"][i] / reduced["first_samples"])
        out[axis] = m
    return out


def _reduce(result: SimulationResult, nominal: SimulationResult | None = None,
            change_time: float | None = None) -> dict[str, Any]:  # fmt: skip
    nominal_euler = None if nominal is None else np.ascontiguousarray(nominal.euler)
    return _core.reduce_flight(
        result.t, result.euler, result.command, result.moment_command, result.throttle, result.estimate,
        result.disturbance, reduction(result.scenario, nominal_euler, change_time),
    )  # fmt: skip


def flight_metrics(
    result: SimulationResult, nominal: SimulationResult | None = None, estimator: bool = False
) -> dict[str, dict[str, float | list[float]]]:
    """The metrics of ``result`` per axis (see the module docs), against ``nominal``'s
    attitude if given; the estimate metrics if ``estimator``."""
    reduced = _reduce(result, nominal)
    per_axis: dict[str, dict[str, float | list[float]]] = {}
    for i, (axis, m) in enumerate(reduced_metrics(result.scenario, reduced, estimator).items()):
        full: dict[str, float | list[float]] = dict(m)
        full["steady_state_error_per_step_deg"] = [float(w[i]) for w in reduced["window_mean_abs_error"]]
        per_axis[axis] = full
    return per_axis


def saturation_fraction(result: SimulationResult) -> float:
    """Fraction of control steps in which a working rotor's throttle command is at 0 or 1
    (see the module docs)."""
    reduced = _reduce(result)
    return float(reduced["saturated"] / reduced["samples"])


def change_metrics(
    result: SimulationResult, change_time: float, estimator: bool = False
) -> dict[str, dict[str, float | list[float] | None]]:
    """Metrics of a flight whose disturbance changes at ``change_time`` (s), per axis:
    ``recovery_time_s``, from the change until the attitude error (against the command)
    stays below :data:`RECOVERY_BAND_DEG` for the rest of the flight (0 if it never
    leaves the band; None if it is still outside at the end: it never recovered, and the
    tables say "never"), and, for an
    estimator, ``estimate_rmse_after_change_degs2`` over the
    :data:`AFTER_CHANGE_WINDOW_S` after the change."""
    reduced = _reduce(result, change_time=float(change_time))
    out: dict[str, dict[str, float | list[float] | None]] = {}
    for i, axis in enumerate(AXES):
        recovery = reduced["recovery_time"][i]
        m: dict[str, float | list[float] | None] = {"recovery_time_s": None if recovery is None else float(recovery)}
        if estimator:
            n = reduced["after_change_samples"]
            m["estimate_rmse_after_change_degs2"] = math.sqrt(reduced["estimate_after_change_sq"][i] / n) if n else math.nan
        out[axis] = m
    return out
