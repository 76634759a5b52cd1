"""The best classical controller of a scenario (issue 18): Chen's observer with its gain
swept over :data:`OBSERVER_GAINS` and INDI with its cutoff swept over :data:`INDI_CUTOFFS_HZ`,
each flown with the scenario's sensors; the best is the lowest tilt RMSE against the
disturbance-free flight among the settings whose actuator activity (the throttle rate's
RMS) stays within :data:`ACTIVITY_BUDGET` times ``observer_fast``'s in the same scenario.

The figure of merit is the tilt RMSE, roll and pitch together, √(RMSE_φ² + RMSE_θ²) in
degrees, against the disturbance-free flight. Yaw is left out: in case 2's steps the yaw
moment saturates (6-20 % of the steps) and the yaw error is then set by the rotors'
authority, not by the estimate (even the true disturbance as the estimate gives 0.28 deg
of yaw RMSE in ``turbulence``, about 10x its roll RMSE); it stays in each flight's metrics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .. import _core
from ..learn.controllers import OBSERVER_FAST_GAIN, controller_flight
from ..sim.flight import SimulationResult, simulate
from ..sim.metrics import flight_metrics
from ..sim.scenario import Scenario

__all__ = [
    "ACTIVITY_BUDGET", "INDI_CUTOFFS_HZ", "NO_GAP", "OBSERVER_GAINS", "Setting", "best", "flight_figures", "gap_closed", "peak_tilt_error",
    "sweep", "tilt_rmse",
]

#: The observer gains swept (1/s).
OBSERVER_GAINS = (10.0, 20.0, 30.0, 50.0, 100.0, 200.0, 300.0, 500.0, 1000.0)
#: The INDI cutoffs swept (Hz; below the 500 Hz Nyquist frequency of a 1 kHz loop).
INDI_CUTOFFS_HZ = (2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0, 70.0, 100.0)
#: A setting counts if its throttle-rate RMS is at most this times ``observer_fast``'s.
ACTIVITY_BUDGET = 1.25


@dataclass(frozen=True)
class Setting:
    """One classical setting flown in a scenario: ``kind`` ``"observer"`` (``value``: the
    gain, 1/s) or ``"indi"`` (``value``: the cutoff, Hz); its tilt RMSE against the
    disturbance-free flight (deg), its throttle-rate RMS (1/s), its peak roll or pitch
    error (deg) and its yaw RMSE (deg)."""

    kind: str
    value: float
    rmse_deg: float
    activity_per_s: float
    peak_deg: float = math.nan
    yaw_rmse_deg: float = math.nan


def tilt_rmse(metrics: Mapping[str, Mapping[str, Any]]) -> float:
    """√(RMSE_φ² + RMSE_θ²) against the disturbance-free flight (deg), from a flight's metrics."""
    return math.sqrt(sum(float(metrics[a]["rmse_vs_disturbance_free_deg"]) ** 2 for a in ("roll", "pitch")))


def peak_tilt_error(metrics: Mapping[str, Mapping[str, Any]]) -> float:
    """The larger of the roll and pitch peak errors (deg), from a flight's metrics."""
    return max(float(metrics[a]["peak_error_deg"]) for a in ("roll", "pitch"))


def flight_figures(flight: SimulationResult, nominal: SimulationResult, estimates: bool) -> dict[str, float]:
    """What the sweep and the survey keep of a flight against the disturbance-free one:
    ``rmse_deg`` (:func:`tilt_rmse`), ``yaw_rmse_deg``, ``peak_deg``
    (:func:`peak_tilt_error`) and ``activity_per_s`` (the throttle-rate RMS)."""
    m = flight_metrics(flight, nominal, estimates)
    return {
        "rmse_deg": tilt_rmse(m),
        "yaw_rmse_deg": float(m["yaw"]["rmse_vs_disturbance_free_deg"]),  # type: ignore[arg-type]
        "peak_deg": peak_tilt_error(m),
        "activity_per_s": float(m["roll"]["throttle_rate_rms_per_s"]),  # type: ignore[arg-type]
    }


def _setting(scenario: Scenario, nominal: SimulationResult, kind: str, value: float) -> Setting:
    v = scenario.vehicle
    est = (_core.Estimator.observer(v, (value,) * 3) if kind == "observer"
           else _core.Estimator.indi(v, 1.0 / scenario.rate_hz, value))  # fmt: skip
    f = flight_figures(simulate(scenario, est), nominal, True)
    return Setting(kind, value, f["rmse_deg"], f["activity_per_s"], f["peak_deg"], f["yaw_rmse_deg"])


def sweep(
    scenario: Scenario, gains: Sequence[float] = OBSERVER_GAINS, cutoffs: Sequence[float] = INDI_CUTOFFS_HZ
) -> tuple[list[Setting], float]:
    """Every setting of the sweep flown in ``scenario`` (as it is: give it its sensors),
    and ``observer_fast``'s throttle-rate RMS there (the budget's base)."""
    fly, _ = controller_flight("nominal", scenario)
    nominal = simulate(fly)
    settings = [_setting(scenario, nominal, "observer", g) for g in gains]
    settings += [_setting(scenario, nominal, "indi", f) for f in cutoffs]
    base = _setting(scenario, nominal, "observer", OBSERVER_FAST_GAIN).activity_per_s
    return settings, base


def best(settings: Sequence[Setting], base: float, kind: str | None = None) -> Setting | None:
    """The lowest-RMSE setting (of ``kind``, if given) within the activity budget."""
    within = [s for s in settings if s.activity_per_s <= ACTIVITY_BUDGET * base and kind in (None, s.kind)]
    return min(within, key=lambda s: s.rmse_deg, default=None)


#: A gap between the best classical controller and truth below this fraction of truth's
#: RMSE is no gap: the classical bar is at the floor, and a ratio over it would be noise.
NO_GAP = 0.01


def gap_closed(rmse: float, best_classical: float, truth: float) -> float:
    """The fraction of the gap between the best classical controller and the truth floor
    that a controller of tilt RMSE ``rmse`` closes: (best classical − it) / (best
    classical − truth); 1 at the floor, 0 at the classical bar, negative when worse than it.
    NaN when there is no gap (below :data:`NO_GAP` × truth: the classical bar is at the
    floor)."""
    gap = best_classical - truth
    return (best_classical - rmse) / gap if gap > NO_GAP * truth else math.nan
