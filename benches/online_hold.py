"""Study (issue 19): why a held GP mean destabilises the online learner in case 2, and
only there. Each case-2 scenario is flown by ``online`` at ``--seeds``, with the sensors
on (as the survey flies it) and off, at each insertion threshold of ``--thresholds``
(rad/s²; 0.02 is the default) and each prediction interval of ``--intervals`` (the
variance every step): the tilt RMSE against the disturbance-free flight and the points the
learner inserted on its three axes, INDI and observer_fast beside them.

    python benches/online_hold.py [--seeds 0-4] [--thresholds 0.02,0.1,0.3] [--intervals 1,2,10]
"""

from __future__ import annotations

import argparse
import os
import statistics

from uamgpr.cli.study import seeds_arg
from uamgpr.learn.controllers import controller_flight
from uamgpr.sim.flight import simulate
from uamgpr.study.classical import flight_figures
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import survey_scenario

SCENARIOS = ("case2_plus30", "case2_minus30")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-4"), help="A-B or A,B,C")
    ap.add_argument("--thresholds", default="0.02,0.1,0.3")
    ap.add_argument("--intervals", default="1,2,10")
    args = ap.parse_args()
    thresholds = [float(t) for t in args.thresholds.split(",")]
    intervals = [int(k) for k in args.intervals.split(",")]
    print(f"load average {os.getloadavg()[0]:.2f}; seeds {args.seeds[0]}-{args.seeds[-1]}; medians over the seeds (worst)")
    print("| scenario | sensors | threshold | k | online tilt RMSE (deg) | points inserted | indi | observer_fast |")
    print("|---|---|---|---|---|---|---|---|")
    for name in SCENARIOS:
        for sensors in (True, False):
            rmse: dict[tuple[float, int], list[float]] = {(t, k): [] for t in thresholds for k in intervals}
            inserted: dict[tuple[float, int], list[int]] = {key: [] for key in rmse}
            classical: dict[str, list[float]] = {"indi": [], "observer_fast": []}
            for seed in args.seeds:
                sc = survey_scenario(name, seed)
                sc = sc if sensors else sc.with_(sensors=None)
                nominal = simulate(controller_flight("nominal", sc)[0])
                _, models, _ = case_models(sc, seed=seed, structure=False)
                for c in classical:
                    classical[c].append(flight_figures(simulate(*controller_flight(c, sc)), nominal, True)["rmse_deg"])
                for key in rmse:
                    threshold, k = key
                    fly, learner = controller_flight("online", sc, models, error_threshold=threshold,
                                                     prediction_interval=k, variance_interval=1)  # fmt: skip
                    result = simulate(fly, learner)
                    rmse[key].append(flight_figures(result, nominal, True)["rmse_deg"])
                    assert result.learning is not None  # online learns
                    inserted[key].append(sum(result.learning["inserted"]))
            ref = " | ".join(f"{statistics.median(v):.4f}" for v in classical.values())
            for (threshold, k), values in rmse.items():
                counts = inserted[(threshold, k)]
                print(f"| `{name}` | {'on' if sensors else 'off'} | {threshold:g} | {k} | "
                      f"{statistics.median(values):.4f} ({max(values):.4f}) | {statistics.median(counts):.0f} "
                      f"({max(counts)}) | {ref} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
