"""The classical bar of issue 18 (``uamgpr.study.classical``): the budget rule, the gap
measure, and the sweep flown for real in one scenario."""

from __future__ import annotations

import math

import uamgpr
from uamgpr.study.classical import ACTIVITY_BUDGET, Setting, best, gap_closed, sweep, tilt_rmse


def test_best_keeps_to_the_activity_budget() -> None:
    base = 100.0
    settings = [
        Setting("observer", 30.0, 0.20, 100.0),
        Setting("observer", 300.0, 0.05, 400.0),  # best RMSE, but 4x the activity
        Setting("indi", 30.0, 0.12, ACTIVITY_BUDGET * base),  # exactly at the budget: counts
        Setting("indi", 100.0, 0.08, ACTIVITY_BUDGET * base * 1.001),
    ]
    assert best(settings, base) == settings[2]
    assert best(settings, base, "observer") == settings[0]
    assert best(settings, 1.0) is None


def test_gap_closed_runs_from_the_classical_bar_to_the_floor() -> None:
    assert gap_closed(0.3, 0.3, 0.1) == 0.0
    assert gap_closed(0.1, 0.3, 0.1) == 1.0
    assert math.isclose(gap_closed(0.2, 0.3, 0.1), 0.5)
    assert gap_closed(0.4, 0.3, 0.1) < 0.0
    assert math.isnan(gap_closed(0.2, 0.1, 0.1))
    # A gap of 0.5 % of truth's RMSE is no gap (the classical bar is at the floor).
    assert math.isnan(gap_closed(0.1, 0.1005, 0.1))


def test_the_sweep_flies_both_families_with_the_scenarios_sensors() -> None:
    sc = uamgpr.scenarios.get("gust").with_(duration=4.0, sensors=uamgpr.Sensors.adis16470(seed=1, delay_steps=1))
    settings, base = sweep(sc, gains=(10.0, 30.0, 1000.0), cutoffs=(5.0, 30.0))
    assert [(s.kind, s.value) for s in settings] == [
        ("observer", 10.0), ("observer", 30.0), ("observer", 1000.0), ("indi", 5.0), ("indi", 30.0),
    ]  # fmt: skip
    # The budget's base is observer_fast (L = 30/s) itself; a higher gain passes more gyro
    # noise to the rotors.
    assert math.isclose(settings[1].activity_per_s, base)
    assert settings[2].activity_per_s > 2.0 * base
    assert all(s.rmse_deg > 0.0 and math.isfinite(s.rmse_deg) for s in settings)


def test_tilt_rmse_adds_roll_and_pitch_in_quadrature_and_leaves_yaw_out() -> None:
    m = {a: {"rmse_vs_disturbance_free_deg": v} for a, v in zip(("roll", "pitch", "yaw"), (3.0, 4.0, 12.0))}
    assert tilt_rmse(m) == 5.0
