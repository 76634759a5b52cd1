"""Tracking and estimation metrics of a flight, as reported by ``uamgpr reproduce``.

All angles in degrees, disturbances in deg/s². For each axis (roll, pitch, yaw):

* ``steady_state_error_deg``: mean absolute attitude error over the last second before
  each new step command (and before the end of the run); the worst of those windows.
  ``steady_state_error_per_step_deg`` lists every window.
* ``rmse_vs_command_deg``: RMSE of attitude against the command over the whole run.
* ``rmse_vs_nominal_deg``: RMSE of attitude against the nominal flight (same commands,
  no disturbance, no model error, no compensation).
* ``estimate_rmse_degs2`` and ``estimate_rmse_first_s_degs2`` (estimators only): RMSE of
  the disturbance estimate against the true disturbance the autopilot's model sees
  (``SimulationResult.disturbance``), over the whole run and over its first second.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .simulation import SimulationResult

__all__ = ["AXES", "flight_metrics", "steady_state_windows"]

AXES = ("roll", "pitch", "yaw")
_F = npt.NDArray[np.float64]


def steady_state_windows(result: SimulationResult, window: float = 1.0) -> list[npt.NDArray[np.bool_]]:
    """Masks of the last ``window`` seconds before each new step and before the end."""
    ends = [s.time for s in result.scenario.steps[1:]] + [result.scenario.duration]
    return [(result.t >= end - window) & (result.t < end) for end in ends]


def _rmse(x: _F) -> _F:
    out: _F = np.sqrt(np.mean(np.square(x), axis=0))
    return out


def flight_metrics(
    result: SimulationResult, nominal: SimulationResult | None = None, estimator: bool = False
) -> dict[str, dict[str, float | list[float]]]:
    """The metrics of ``result`` per axis (see the module docs)."""
    err = np.degrees(result.euler - result.command)
    windows = [np.abs(err[m]).mean(axis=0) for m in steady_state_windows(result)]
    per_axis: dict[str, dict[str, float | list[float]]] = {}
    vs_command = _rmse(err)
    vs_nominal = _rmse(np.degrees(result.euler - nominal.euler)) if nominal is not None else None
    est_err = np.degrees(result.estimate - result.disturbance)
    first = result.t < result.t[0] + 1.0
    for i, axis in enumerate(AXES):
        m: dict[str, float | list[float]] = {
            "steady_state_error_deg": float(max(w[i] for w in windows)),
            "steady_state_error_per_step_deg": [float(w[i]) for w in windows],
            "rmse_vs_command_deg": float(vs_command[i]),
        }
        if vs_nominal is not None:
            m["rmse_vs_nominal_deg"] = float(vs_nominal[i])
        if estimator:
            m["estimate_rmse_degs2"] = float(_rmse(est_err[:, i]))
            m["estimate_rmse_first_s_degs2"] = float(_rmse(est_err[first, i]))
        per_axis[axis] = m
    return per_axis
