"""Study (issue 19): how far holding the GP's prediction over k control steps moves the
survey's figures, and what it saves. For each GP controller and each interval k, every
named scenario of the survey is flown at ``--seeds`` (sensors on, as the survey flies
them) and its tilt RMSE against the disturbance-free flight is compared with k = 1
(a prediction every step). The flight time is case 2 at +30 % (25 s at 1 kHz), fastest of
5, against the uncompensated flight in the same run.

    python benches/prediction_interval.py [--seeds 0-2] [--intervals 1,2,5,10,20]

The interval ``eps`` flies a prediction every step in a plant whose inertia error is
1e-9 larger (10⁻⁹ of the inertia: no instrument resolves it): how far an imperceptible
change moves a flight, the floor against which a held prediction's change is read for a
controller whose event-triggered learning makes single flights chaotic (``online``).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

import uamgpr
from uamgpr.cli.study import seeds_arg
from uamgpr.learn.controllers import controller_flight
from uamgpr.sim import scenarios
from uamgpr.sim.flight import simulate
from uamgpr.study.classical import flight_figures
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import survey_scenario

GP_CONTROLLERS = ("gpr", "hybrid", "hybrid_indi", "online")


#: The imperceptible change of the plant that the interval ``eps`` flies (module docs).
EPSILON = 1e-9


def hold(k: str) -> dict[str, int]:
    if k == "eps":
        return {"prediction_interval": 1, "variance_interval": 1}
    every, _, variance = k.partition(":")
    return {"prediction_interval": int(every), "variance_interval": int(variance or 1)}


def flown(sc: uamgpr.Scenario, k: str) -> uamgpr.Scenario:
    """``sc`` for interval ``k``: with the plant's inertia error EPSILON larger for ``eps``."""
    if k != "eps":
        return sc
    e = sc.disturbance.inertia_error
    grown = tuple(x + EPSILON for x in e) if isinstance(e, tuple) else e + EPSILON
    return sc.with_(disturbance=dataclasses.replace(sc.disturbance, inertia_error=grown))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-2"), help="A-B or A,B,C")
    ap.add_argument("--intervals", default="1,2,5,10,20", help="k or k:v (mean every k, variance every v steps)")
    ap.add_argument("--controllers", default=",".join(GP_CONTROLLERS))
    args = ap.parse_args()
    intervals = args.intervals.split(",")
    controllers = args.controllers.split(",")
    print(f"load average {os.getloadavg()[0]:.2f}")
    # change[c][k]: relative change of tilt RMSE per (scenario, seed)
    change: dict[str, dict[str, list[float]]] = {c: {k: [] for k in intervals} for c in controllers}
    worst_at: dict[str, dict[str, str]] = {c: {k: "" for k in intervals} for c in controllers}
    for name in scenarios.names():
        for seed in args.seeds:
            sc = survey_scenario(name, seed)
            nominal = simulate(controller_flight("nominal", sc)[0])
            _, models, structured = case_models(sc, seed=seed)
            for c in controllers:
                rmse = {}
                for k in intervals:
                    fly, est = controller_flight(c, flown(sc, k), models, structure_models=structured, **hold(k))
                    rmse[k] = flight_figures(simulate(fly, est), nominal, True)["rmse_deg"]
                for k in intervals:
                    rel = rmse[k] / rmse[intervals[0]] - 1.0
                    if not change[c][k] or abs(rel) > max(abs(x) for x in change[c][k]):
                        worst_at[c][k] = f"{name}/{seed}"
                    change[c][k].append(rel)
        print(f"  {name} done", flush=True)
    sc = uamgpr.scenarios.get("case2_plus30")
    _, models, structured = case_models(sc, seed=0)
    flights = {("baseline", "1"): controller_flight("baseline", sc)}
    for c in controllers:
        for k in intervals:
            flights[(c, k)] = controller_flight(c, flown(sc, k), models, structure_models=structured, **hold(k))
    best = dict.fromkeys(flights, float("inf"))
    for _ in range(5):
        for key, (fly, est) in flights.items():
            t0 = time.perf_counter()
            simulate(fly, est)
            best[key] = min(best[key], time.perf_counter() - t0)
    print(f"load average {os.getloadavg()[0]:.2f} after")
    print("| controller | k | median change of tilt RMSE | mean change | median of |change| | worst change (where) | "
          "case2_plus30 flight vs baseline |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for c in controllers:
        for k in intervals:
            ch = change[c][k]
            worst = max(ch, key=abs)
            print(f"| {c} | {k} | {statistics.median(ch) * 100:+.2f} % | {statistics.fmean(ch) * 100:+.2f} % | "
                  f"{statistics.median(abs(x) for x in ch) * 100:.2f} % | {worst * 100:+.2f} % ({worst_at[c][k]}) | "
                  f"{best[(c, k)] / best[('baseline', '1')]:.2f}× |")  # fmt: skip


if __name__ == "__main__":
    main()
