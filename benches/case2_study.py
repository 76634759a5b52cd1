"""The case-2 figures of docs/learning.md, in one run (seed 0):

1. the RMSE against the nominal response of an autopilot that knows the plant's inertia
   and the disturbance exactly (the floor of any disturbance estimate), against half the
   best observer's (the issue-9 target);
2. the observer at L = 30, 100, 300, 1000 /s (a closer estimate is not a better one
   under saturation);
3. the online estimator's learning rate limit ``max_rate`` at 0.05, 0.01 and 0.002 rad/s,
   and with learning off: whether case 2 (+30 %) diverges, and its largest estimate per
   axis against observer_fast's (seeds 0 and 6);
4. the hybrid's structure-aware models on other feature sets and sizes.

    python benches/case2_study.py
"""

from __future__ import annotations

import warnings

import numpy as np

import uamgpr
from uamgpr import _core
from uamgpr.data import DEFAULT_FEATURES, paper_dataset
from uamgpr.errors import DivergenceError, SingularityError
from uamgpr.metrics import flight_metrics
from uamgpr.reproduce import (
    ONLINE_ERROR_THRESHOLD, ONLINE_MIN_INTERVAL, ONLINE_WINDOW, OBSERVER_FAST_GAIN, case_scenario, controller_flight,
    train_models,
)  # fmt: skip

AXES = ("roll", "pitch")


def rmse(flight: uamgpr.SimulationResult, nominal: uamgpr.SimulationResult) -> list[float]:
    m = flight_metrics(flight, nominal, True)
    return [m[a]["rmse_vs_disturbance_free_deg"] for a in AXES]


def main() -> None:
    warnings.simplefilter("ignore")
    for case in ("case2_plus30", "case2_minus30"):
        sc = case_scenario(case)
        nominal = uamgpr.simulate(*controller_flight("nominal", sc))
        observers = {L: rmse(uamgpr.simulate(sc, _core.Estimator.observer(sc.vehicle, (L,) * 3)), nominal)
                     for L in (10.0, 30.0, 100.0, 300.0, 1000.0)}  # fmt: skip
        best = np.minimum(observers[10.0], observers[30.0])
        e = sc.disturbance.inertia_error
        perfect = sc.with_(vehicle=sc.vehicle.with_inertia_scaled(1.0 + e), disturbance=uamgpr.Disturbance(rate=sc.disturbance.rate))
        floor = rmse(uamgpr.simulate(perfect, _core.Estimator.oracle(sc.disturbance.rate)), nominal)
        print(f"{case}: RMSE vs disturbance-free (deg), roll / pitch")
        print(f"  perfect knowledge {floor[0]:.4f} / {floor[1]:.4f} = {floor[0] / best[0]:.2f} / "
              f"{floor[1] / best[1]:.2f} x the best observer; target 0.5 x = {0.5 * best[0]:.4f} / {0.5 * best[1]:.4f}")  # fmt: skip
        for L, r in observers.items():
            print(f"  observer L = {L:6.0f}/s: {r[0]:.4f} / {r[1]:.4f}")
        for features, n in [(("moment",), 150), (("command", "rate", "moment"), 150), (("command", "rate", "moment"), 250),
                            (("phi", "theta", "psi", "command", "rate", "moment"), 150),
                            (uamgpr.data.STRUCTURE_FEATURES, 150), (uamgpr.data.STRUCTURE_FEATURES, 250)]:  # fmt: skip
            models = train_models(paper_dataset(sc.disturbance, n_points=n, seed=0, features=features, settle=0.0))
            est = _core.Estimator.hybrid([m.to_core() for m in models], list(features), sc.vehicle, (OBSERVER_FAST_GAIN,) * 3)
            r = rmse(uamgpr.simulate(sc, est), nominal)
            print(f"  hybrid on {len(features)} features, N = {n}: {r[0] / best[0]:.2f} / {r[1] / best[1]:.2f} x the best observer")

    sc = case_scenario("case2_plus30")
    fast = uamgpr.simulate(sc, _core.Estimator.observer(sc.vehicle, (OBSERVER_FAST_GAIN,) * 3))
    fast_max = np.abs(fast.estimate).max(axis=0)
    print("case2_plus30, online: largest estimate per axis / observer_fast's (p, q, r)")
    for seed in (0, 6):
        models = [m.to_core() for m in train_models(paper_dataset(sc.disturbance, seed=seed), seed=seed)]
        for label, kwargs in [("max_rate 0.05", {"max_rate": 0.05}), ("max_rate 0.01", {"max_rate": 0.01}),
                              ("max_rate 0.002", {"max_rate": 0.002}),
                              ("learning off (max_rate 0.05)", {"max_rate": 0.05, "error_threshold": 1e9})]:  # fmt: skip
            args = {"error_threshold": ONLINE_ERROR_THRESHOLD, **kwargs}
            est = _core.Estimator.online(models, list(DEFAULT_FEATURES), sc.vehicle, (OBSERVER_FAST_GAIN,) * 3,
                                         window=ONLINE_WINDOW, min_interval=ONLINE_MIN_INTERVAL, **args)  # fmt: skip
            try:
                flight = uamgpr.simulate(sc, est)
            except (DivergenceError, SingularityError) as e:
                print(f"  seed {seed}, {label}: diverged ({e})")
                continue
            ratio = np.abs(flight.estimate).max(axis=0) / fast_max
            print(f"  seed {seed}, {label}: {ratio[0]:.1f} / {ratio[1]:.1f} / {ratio[2]:.1f}")


if __name__ == "__main__":
    main()
