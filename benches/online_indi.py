"""Study (issue 18, item 4): the in-flight learner with INDI as its fallback
(``_core.Estimator.online_indi``: the online learner's GP, window and triggers, INDI on the
residual), started from models trained on the scenario's constant disturbance, which in
the real-condition scenarios is zero: the undisturbed vehicle. Every named scenario with a
disturbance, at ``--seeds`` (sensors on, as the survey flies them); tilt RMSE against the
disturbance-free flight, as a ratio to INDI's in the same flight conditions, median and
worst over the seeds, with the online learner on Chen's observer beside it. A learner that
earns its place is below 1.

``--structure`` gives ``online_indi`` the hybrid's structure-aware inputs instead (eq. 38's,
the axis's rate and the acting moment: what inertia errors, CG offsets and faults depend
on), started from the structure-aware models trained on the scenario's constant
disturbance (zero in the real-condition scenarios: the undisturbed vehicle).

    python benches/online_indi.py [--seeds 0-9] [--structure]
"""

from __future__ import annotations

import argparse
import os
import statistics

from uamgpr import _core
from uamgpr.cli.study import seeds_arg
from uamgpr.errors import DivergenceError, SingularityError
from uamgpr.learn.controllers import (
    INDI_CUTOFF_HZ, ONLINE_ERROR_THRESHOLD, ONLINE_MAX_RATE, ONLINE_MIN_INTERVAL, ONLINE_WINDOW, controller_flight,
)  # fmt: skip
from uamgpr.learn.features import DEFAULT_FEATURES, STRUCTURE_FEATURES
from uamgpr.sim.flight import simulate
from uamgpr.study.classical import flight_figures
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import survey_scenario

SCENARIOS = ("case1", "case2_plus30", "case2_minus30", "gust", "turbulence", "cg_offset", "payload_drop",
             "rotor_failure_midflight", "sensor_noise", "wind_steps_repeated")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-9"), help="A-B or A,B,C")
    ap.add_argument("--structure", action="store_true", help="online_indi on the structure-aware inputs")
    args = ap.parse_args()
    features = STRUCTURE_FEATURES if args.structure else DEFAULT_FEATURES
    print(f"load average {os.getloadavg()[0]:.2f}; seeds {args.seeds[0]}-{args.seeds[-1]}; online_indi on {', '.join(features)}")
    print("| scenario | INDI tilt RMSE (deg, median) | online / INDI (median, worst) | online_indi / INDI (median, worst) |")
    print("|---|---|---|---|")
    for name in SCENARIOS:
        ratios: dict[str, list[float]] = {"online": [], "online_indi": []}
        indi = []
        for seed in args.seeds:
            sc = survey_scenario(name, seed)
            nominal = simulate(controller_flight("nominal", sc)[0])
            _, models, structured = case_models(sc, seed=seed, structure=args.structure)
            base = flight_figures(simulate(*controller_flight("indi", sc)), nominal, True)["rmse_deg"]
            indi.append(base)
            fly, est = controller_flight("online", sc, models)
            ratios["online"].append(flight_figures(simulate(fly, est), nominal, True)["rmse_deg"] / base)
            learner = _core.Estimator.online_indi(
                [m.to_core() for m in (structured or models)], list(features), sc.vehicle, 1.0 / sc.rate_hz, INDI_CUTOFF_HZ,
                window=ONLINE_WINDOW, error_threshold=ONLINE_ERROR_THRESHOLD, min_interval=ONLINE_MIN_INTERVAL,
                max_rate=ONLINE_MAX_RATE,
            )  # fmt: skip
            try:
                ratios["online_indi"].append(flight_figures(simulate(sc, learner), nominal, True)["rmse_deg"] / base)
            except (DivergenceError, SingularityError):
                ratios["online_indi"].append(float("inf"))
        cells = [f"{statistics.median(r):.2f}, {max(r):.2f}" for r in ratios.values()]
        print(f"| `{name}` | {statistics.median(indi):.4f} | {cells[0]} | {cells[1]} |", flush=True)


if __name__ == "__main__":
    main()
