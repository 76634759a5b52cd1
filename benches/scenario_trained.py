"""Study (issue 18): the structure-aware GP beside INDI (``hybrid_indi``) trained offline in
the scenario's own flight conditions. The survey trains the hybrids' GPs on flights with the
scenario's constant disturbance only, which is zero in the real-condition scenarios, so
there they were INDI to three digits. Here the training flight is flown in
``uamgpr.learn.training.identification_scenario``: the scenario's steady conditions (CG
offset, mean wind, rotor aerodynamics, turbulence in a realisation of its own), without its
gusts, events and sensor errors; ``paper_dataset``'s step commands over ±30 deg,
``--points`` samples from anywhere in ``--steps`` holds of 5 s. (``train_structure_models``
flies it with ``HYBRID_POINTS`` and ``IDENTIFICATION_STEPS``, the defaults here.) Flown as
the survey flies (sensors on), at ``--seeds``: tilt RMSE against the disturbance-free
flight, INDI and truth beside it, and the gap closed, (INDI − it) / (INDI − truth), median
and worst over the seeds ("—" where truth is not below INDI: no gap to close).

    python benches/scenario_trained.py [--seeds 0-9] [--points 150] [--steps 16]
"""

from __future__ import annotations

import argparse
import os
import statistics

from uamgpr.cli.study import seeds_arg
from uamgpr.learn.controllers import controller_flight
from uamgpr.learn.training import HYBRID_POINTS, IDENTIFICATION_STEPS, train_structure_models
from uamgpr.sim.flight import simulate
from uamgpr.study.classical import flight_figures
from uamgpr.study.survey import survey_scenario

SCENARIOS = ("cg_offset", "payload_drop", "rotor_failure_midflight", "wind_steps_repeated", "gust", "turbulence")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-9"), help="A-B or A,B,C")
    ap.add_argument("--points", type=int, default=HYBRID_POINTS, help="training points per axis (at most 255)")
    ap.add_argument("--steps", type=int, default=IDENTIFICATION_STEPS, help="step commands of the training flight, 5 s apart")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; seeds {args.seeds[0]}-{args.seeds[-1]}; {args.points} points, {args.steps} steps")
    print("| scenario | INDI | truth | hybrid_indi, scenario-trained | gap closed (median, worst) |")
    print("|---|---|---|---|---|")
    for name in SCENARIOS:
        rmse: dict[str, list[float]] = {"indi": [], "truth": [], "trained": []}
        gaps = []
        for seed in args.seeds:
            sc = survey_scenario(name, seed)
            nominal = simulate(controller_flight("nominal", sc)[0])
            models = train_structure_models(sc, seed=seed, n_points=args.points, n_steps=args.steps)
            flights = {"indi": controller_flight("indi", sc), "truth": controller_flight("truth", sc),
                       "trained": controller_flight("hybrid_indi", sc, structure_models=models)}  # fmt: skip
            for key, (fly, est) in flights.items():
                rmse[key].append(flight_figures(simulate(fly, est), nominal, True)["rmse_deg"])
            indi, truth, trained = (rmse[k][-1] for k in rmse)
            if indi > truth:
                gaps.append((indi - trained) / (indi - truth))
        cells = [f"{statistics.median(v):.4f}" for v in rmse.values()]
        closed = f"{statistics.median(gaps):.2f}, {min(gaps):.2f} ({len(gaps)} seeds)" if gaps else "—"
        print(f"| `{name}` | {' | '.join(cells)} | {closed} |", flush=True)


if __name__ == "__main__":
    main()
