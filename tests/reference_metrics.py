"""An independent reference of the flight metrics, in numpy over the recorded histories
(boolean masks, pairwise sums): the package computes them in the core
(:mod:`uamgpr.sim.metrics`, through ``uam_core::sim::MetricsReducer``, the reducer
campaigns fly with), and the tests compare the two. The definitions are those of
:mod:`uamgpr.sim.metrics`'s module docs; metrics use the true attitude, never the
measured one.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from uamgpr.sim.conditions import RotorFault
from uamgpr.sim.flight import SimulationResult
from uamgpr.validation import rotor_index

__all__ = [
    "AXES", "change_metrics", "flight_metrics", "saturation_fraction", "settled_mask", "steady_state_windows",
    "throttle_rate_rms",
]

AXES = ("roll", "pitch", "yaw")
_F = npt.NDArray[np.float64]


def steady_state_windows(result: SimulationResult, window: float = 1.0) -> list[npt.NDArray[np.bool_]]:
    """Masks of the last ``window`` seconds before each new step and before the end."""
    ends = [s.time for s in result.scenario.steps[1:]] + [result.scenario.duration]
    return [(result.t >= end - window) & (result.t < end) for end in ends]


def settled_mask(result: SimulationResult, after: float = 1.0) -> npt.NDArray[np.bool_]:
    """Samples that are not within ``after`` seconds of a step command."""
    mask = np.ones(result.t.shape, dtype=bool)
    for s in result.scenario.steps:
        mask &= ~((result.t >= s.time) & (result.t < s.time + after))
    return mask


def _known_failed(result: SimulationResult) -> npt.NDArray[np.bool_]:
    """Per sample and rotor: known to the allocator to have failed (``failed_rotors``, and
    totally failed rotors of ``RotorFault`` events once detected)."""
    known_failed = np.zeros(result.throttle.shape, dtype=bool)
    for r in result.scenario.failed_rotors:
        known_failed[:, rotor_index(r)] = True
    for e in result.scenario.events:
        if isinstance(e, RotorFault) and e.effectiveness == 0.0:
            known_failed[result.t >= e.time + e.detection_delay, rotor_index(e.rotor)] = True
    return known_failed


def saturation_fraction(result: SimulationResult) -> float:
    """Fraction of control steps in which a working rotor's throttle command is at 0 or 1.
    Rotors the allocator knows to have failed are commanded 0 by design and do not count."""
    at_limit = ((result.throttle <= 0.0) | (result.throttle >= 1.0)) & ~_known_failed(result)
    return float(np.mean(np.any(at_limit, axis=1)))


def throttle_rate_rms(result: SimulationResult) -> float:
    """RMS of the throttle command's rate (1/s) over consecutive samples and the rotors
    working at both."""
    rate = np.diff(result.throttle, axis=0) / np.diff(result.t)[:, None]
    failed = _known_failed(result)
    working = ~(failed[1:] | failed[:-1])
    return float(np.sqrt(np.mean(np.square(rate[working])))) if working.any() else 0.0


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
    settled = settled_mask(result)
    dt = float(result.t[1] - result.t[0]) if len(result.t) > 1 else 1.0 / result.scenario.rate_hz
    settled_err = np.abs(err[settled]) if settled.any() else np.zeros((1, 3))
    effort = _rmse(result.moment_command)
    saturated = saturation_fraction(result)
    activity = throttle_rate_rms(result)
    for i, axis in enumerate(AXES):
        m: dict[str, float | list[float]] = {
            "steady_state_error_deg": float(max(w[i] for w in windows)),
            "steady_state_error_per_step_deg": [float(w[i]) for w in windows],
            "rmse_vs_command_deg": float(vs_command[i]),
            "peak_error_deg": float(settled_err[:, i].max()),
            "time_above_1deg_s": float(np.count_nonzero(settled_err[:, i] > 1.0) * dt),
            "control_effort_nm": float(effort[i]),
            "saturation_fraction": saturated,
            "throttle_rate_rms_per_s": activity,
        }
        if vs_nominal is not None:
            m["rmse_vs_disturbance_free_deg"] = float(vs_nominal[i])
        if estimator:
            m["estimate_rmse_degs2"] = float(_rmse(est_err[:, i]))
            m["estimate_rmse_first_s_degs2"] = float(_rmse(est_err[first, i]))
        per_axis[axis] = m
    return per_axis


#: Error below which an attitude counts as recovered after a disturbance change (deg).
RECOVERY_BAND_DEG = 0.1
#: Window after a disturbance change over which the estimate RMSE is taken (s).
AFTER_CHANGE_WINDOW_S = 2.0


def change_metrics(
    result: SimulationResult, change_time: float, estimator: bool = False
) -> dict[str, dict[str, float | list[float]]]:
    """Metrics of a flight whose disturbance changes at ``change_time`` (s), per axis:
    ``recovery_time_s``, from the change until the attitude error (against the command)
    stays below :data:`RECOVERY_BAND_DEG` for the rest of the flight (0 if it never
    leaves the band; None if it is still outside at the end), and, for an
    estimator, ``estimate_rmse_after_change_degs2`` over the
    :data:`AFTER_CHANGE_WINDOW_S` after the change."""
    err = np.abs(np.degrees(result.euler - result.command))
    after = result.t >= change_time
    window = after & (result.t < change_time + AFTER_CHANGE_WINDOW_S)
    est_err = np.degrees(result.estimate - result.disturbance)
    out: dict[str, dict[str, float | list[float]]] = {}
    for i, axis in enumerate(AXES):
        outside = np.flatnonzero(after & (err[:, i] >= RECOVERY_BAND_DEG))
        if outside.size == 0:
            recovery = 0.0
        elif outside[-1] == len(result.t) - 1:
            recovery = None
        else:
            recovery = float(result.t[outside[-1] + 1] - change_time)
        m: dict[str, float | list[float] | None] = {"recovery_time_s": recovery}
        if estimator:
            m["estimate_rmse_after_change_degs2"] = float(_rmse(est_err[window, i]))
        out[axis] = m
    return out
