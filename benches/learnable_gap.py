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
- The perfect learner in ``hybrid_indi``'s structure, in every scenario with a gap:
  ``Estimator.truth_indi``, the true lumped disturbance as the feed-forward with INDI on
  the residual, what any learnt feed-forward with INDI as its fallback achieves at best.

    python benches/learnable_gap.py [--seeds 0-9] [--perfect-learner-only]
"""

from __future__ import annotations

import argparse
import math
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
from uamgpr.study.classical import flight_figures, gap_closed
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
    print("| sensors | indi | truth | truth, delayed as the sensors | truth + INDI on the residual | "
          + " | ".join(f"hybrid_indi on {k}" for k in FEATURE_SETS) + " |")  # fmt: skip
    print("|---" * (len(FEATURE_SETS) + 5) + "|")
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
            flights["truth_indi"] = (sc, _core.Estimator.truth_indi(sc.vehicle, 1.0 / sc.rate_hz, INDI_CUTOFF_HZ))
            flights |= {k: (sc, hybrid_indi(sc, identification_scenario(sc), seed, f)) for k, f in FEATURE_SETS.items()}
            for key, (fly, est) in flights.items():
                rmse.setdefault(key, []).append(flight_figures(simulate(fly, est), nominal, True)["rmse_deg"])
        med = {k: statistics.median(v) for k, v in rmse.items()}
        indi, truth = med["indi"], med["truth"]
        cells = [f"{med[k]:.5f} ({(indi - med[k]) / (indi - truth):.2f})"
                 for k in ("delayed truth", "truth_indi", *FEATURE_SETS)]  # fmt: skip
        print(f"| {sensors} | {indi:.5f} | {truth:.5f} | " + " | ".join(cells) + " |", flush=True)


#: The survey's scenarios with a gap between INDI and truth to close (``payload_drop`` has
#: none; ``rotor_failure_midflight`` none after detection, see :func:`after_detection`).
GAP_SCENARIOS = ("case2_plus30", "case2_minus30", "gust", "turbulence", "cg_offset", "wind_steps_repeated")


def perfect_learner(seeds: Sequence[int]) -> None:
    print("\nThe perfect learner in hybrid_indi's structure: tilt RMSE (deg), medians; gap closed "
          "(INDI − it) / (INDI − truth) per seed with a gap, median (worst)")  # fmt: skip
    print("| scenario | indi | truth | truth + INDI on the residual | hybrid_indi |")
    print("|---|---|---|---|---|")
    for name in GAP_SCENARIOS:
        rmse: dict[str, list[float]] = {}
        for seed in seeds:
            sc = survey_scenario(name, seed)
            nominal = simulate(controller_flight("nominal", sc)[0])
            models = train_structure_models(sc, seed=seed)
            flights = {k: controller_flight(k, sc, structure_models=models) for k in ("indi", "truth", "hybrid_indi")}
            flights["truth_indi"] = (sc, _core.Estimator.truth_indi(sc.vehicle, 1.0 / sc.rate_hz, INDI_CUTOFF_HZ))
            for key, (fly, est) in flights.items():
                rmse.setdefault(key, []).append(flight_figures(simulate(fly, est), nominal, True)["rmse_deg"])

        def closed(key: str) -> str:
            # As the survey counts it: a seed whose gap is below NO_GAP of truth has none.
            per = [g for i, t, x in zip(rmse["indi"], rmse["truth"], rmse[key]) if not math.isnan(g := gap_closed(x, i, t))]
            return f"{statistics.median(rmse[key]):.5f} ({statistics.median(per):.2f} ({min(per):.2f}), {len(per)} seeds)"

        med = {k: statistics.median(v) for k, v in rmse.items()}
        print(f"| `{name}` | {med['indi']:.5f} | {med['truth']:.5f} | {closed('truth_indi')} | {closed('hybrid_indi')} |",
              flush=True)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-9"), help="A-B or A,B,C")
    ap.add_argument("--perfect-learner-only", action="store_true", help="only the perfect learner's table")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; seeds {args.seeds[0]}-{args.seeds[-1]}\n")
    if not args.perfect_learner_only:
        after_detection(args.seeds)
        cg_offset(args.seeds)
    perfect_learner(args.seeds)


if __name__ == "__main__":
    main()
