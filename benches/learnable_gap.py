"""Study (issue 18): what of the gap between INDI and truth a learner can close in the two
scenarios where ``hybrid_indi`` misses the 50 % target, flown as the survey flies them
(sensors on, seeds ``--seeds``, medians; tilt RMSE against the disturbance-free flight).

- ``rotor_failure_midflight`` *after detection*: the tilt RMSE over windows that start at
  the fault (3.0 s), at the allocator's notice (3.2 s) and later, with the largest lumped
  disturbance that truth hands over in each window. After the notice the autopilot's model
  is the plant, so there is nothing left to learn; ``hybrid_indi`` is also trained on an
  identification flight with the rotor failed and known (the post-detection vehicle).
- ``cg_offset``: ``hybrid_indi`` with the sensors on and off, and with its GP on four
  feature sets (eq. 38's, with the axis's rate, with the acting moment, with both):
  whether what it leaves of the gap is a function of the state it could learn; and truth
  delayed as the sensors deliver the measurements (``Estimator.truth(delay_steps=…)``: what
  measurements that old tell of the disturbance at best; an estimator that also predicts
  from the moment it commands can do better, as ``hybrid_indi`` does in case 2).

    python benches/learnable_gap.py [--seeds 0-9]
"""

from __future__ import annotations

import argparse
import os
import statistics
from collections.abc import Sequence

import numpy as np

from uamgpr import _core
from uamgpr.cli.study import seeds_arg
from uamgpr.learn.controllers import GP_PREDICTION_INTERVAL, GP_VARIANCE_INTERVAL, INDI_CUTOFF_HZ, controller_flight
from uamgpr.learn.features import DEFAULT_FEATURES, STRUCTURE_FEATURES
from uamgpr.learn.training import identification_scenario, train_structure_models
from uamgpr.sim.conditions import RotorFault
from uamgpr.sim.flight import SimulationResult, simulate
from uamgpr.sim.scenario import Scenario
from uamgpr.study.classical import flight_figures
from uamgpr.study.survey import survey_scenario

WINDOWS_S = (0.0, 3.0, 3.2, 4.0, 5.0)
FEATURE_SETS = {
    "eq. 38": DEFAULT_FEATURES,
    "+ rate": (*DEFAULT_FEATURES, "rate"),
    "+ moment": (*DEFAULT_FEATURES, "moment"),
    "+ rate, moment": STRUCTURE_FEATURES,
}


def hybrid_indi(sc: Scenario, ident: Scenario, seed: int, features: Sequence[str]) -> _core.Estimator:
    """``hybrid_indi`` as the survey builds it, its GP on ``features`` trained in ``ident``
    (``controller_flight`` flies it on STRUCTURE_FEATURES only)."""
    models = train_structure_models(sc, seed=seed, features=features, identification=ident)
    cores = [m.to_core() for m in models]
    return _core.Estimator.hybrid_indi(cores, list(features), sc.vehicle, 1.0 / sc.rate_hz, INDI_CUTOFF_HZ,
                                       prediction_interval=GP_PREDICTION_INTERVAL,
                                       variance_interval=GP_VARIANCE_INTERVAL)  # fmt: skip


def windowed_rmse(flight: SimulationResult, nominal: SimulationResult, start: float) -> float:
    """√(RMSE_φ² + RMSE_θ²) against the disturbance-free flight over t ≥ ``start`` (deg)."""
    keep = np.asarray(flight.t) >= start
    err = np.asarray(flight.euler)[keep, :2] - np.asarray(nominal.euler)[keep, :2]
    return float(np.degrees(np.sqrt(np.mean(np.sum(err**2, axis=1)))))


def after_detection(seeds: Sequence[int]) -> None:
    rows: dict[str, list[list[float]]] = {}
    largest = [0.0] * len(WINDOWS_S)
    for seed in seeds:
        sc = survey_scenario("rotor_failure_midflight", seed)
        nominal = simulate(controller_flight("nominal", sc)[0])
        (fault,) = sc.events
        assert isinstance(fault, RotorFault)
        known = identification_scenario(sc).with_(failed_rotors=(fault.rotor,))
        flights = {
            "indi (50 Hz)": controller_flight("indi", sc),
            "indi (70 Hz, the best classical)": (sc, _core.Estimator.indi(sc.vehicle, 1.0 / sc.rate_hz, 70.0)),
            "truth": controller_flight("truth", sc),
            "hybrid_indi, trained without the fault": (sc, hybrid_indi(sc, identification_scenario(sc), seed,
                                                                       STRUCTURE_FEATURES)),  # fmt: skip
            "hybrid_indi, trained with the rotor failed and known": (sc, hybrid_indi(sc, known, seed,
                                                                                     STRUCTURE_FEATURES)),  # fmt: skip
        }
        for key, (fly, est) in flights.items():
            flight = simulate(fly, est)
            rows.setdefault(key, []).append([windowed_rmse(flight, nominal, s) for s in WINDOWS_S])
            if key == "truth":
                t, d = np.asarray(flight.t), np.abs(np.asarray(flight.disturbance)).max(axis=1)
                largest = [max(m, float(d[t >= s].max())) for m, s in zip(largest, WINDOWS_S)]
    print("`rotor_failure_midflight`: tilt RMSE (deg) over t ≥ the window's start, medians")
    print("| controller | " + " | ".join(f"t ≥ {s:g} s" for s in WINDOWS_S) + " |")
    print("|---" * (len(WINDOWS_S) + 1) + "|")
    for key, per_seed in rows.items():
        cells = [f"{statistics.median(r[k] for r in per_seed):.4f}" for k in range(len(WINDOWS_S))]
        print(f"| {key} | " + " | ".join(cells) + " |")
    print("| truth's largest lumped disturbance, any seed (rad/s²) | "
          + " | ".join(f"{m:.3g}" for m in largest) + " |\n", flush=True)  # fmt: skip


def cg_offset(seeds: Sequence[int]) -> None:
    print("`cg_offset`: tilt RMSE (deg), medians; gap closed (INDI − it) / (INDI − truth) of the medians")
    print("| sensors | indi | truth | truth, delayed as the sensors | "
          + " | ".join(f"hybrid_indi on {k}" for k in FEATURE_SETS) + " |")  # fmt: skip
    print("|---" * (len(FEATURE_SETS) + 4) + "|")
    for sensors in ("on", "off"):
        rmse: dict[str, list[float]] = {}
        for seed in seeds:
            sc = survey_scenario("cg_offset", seed)
            if sensors == "off":
                sc = sc.with_(sensors=None)
            nominal = simulate(controller_flight("nominal", sc)[0])
            flights = {k: controller_flight(k, sc) for k in ("indi", "truth")}
            delay = 0 if sc.sensors is None else sc.sensors.delay_steps
            flights["delayed truth"] = (sc, _core.Estimator.truth(delay_steps=delay))
            flights |= {k: (sc, hybrid_indi(sc, identification_scenario(sc), seed, f)) for k, f in FEATURE_SETS.items()}
            for key, (fly, est) in flights.items():
                rmse.setdefault(key, []).append(flight_figures(simulate(fly, est), nominal, True)["rmse_deg"])
        med = {k: statistics.median(v) for k, v in rmse.items()}
        indi, truth = med["indi"], med["truth"]
        cells = [f"{med[k]:.5f} ({(indi - med[k]) / (indi - truth):.2f})" for k in FEATURE_SETS]
        delayed = med["delayed truth"]
        print(f"| {sensors} | {indi:.5f} | {truth:.5f} | {delayed:.5f} ({(indi - delayed) / (indi - truth):.2f}) | "
              + " | ".join(cells) + " |", flush=True)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-9"), help="A-B or A,B,C")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; seeds {args.seeds[0]}-{args.seeds[-1]}\n")
    after_detection(args.seeds)
    cg_offset(args.seeds)


if __name__ == "__main__":
    main()
