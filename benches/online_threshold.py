"""Study (issues 18 and 19): what the online learner's insertion threshold buys and costs
where the sensors are on. ``online`` is flown in every named scenario as the survey flies
it (sensors on, the GPs trained at the same seed) at seeds ``--seeds`` with each setting of
``--settings``: an error threshold (rad/s²; 0.02 is the default), and after ``@`` the age
(s) at which it forgets a point it learnt (none: never, the default), INDI beside it: the tilt RMSE
against the disturbance-free flight (median and worst), the points inserted on the three
axes, and the flight's time (median; two processes at once, so both cores are busy).

With the ADIS16470's gyro noise (0.008 deg/s/√Hz: 4.4e-3 rad/s per sample at 1 kHz) the
observer's estimate, the learner's target, carries about L σ = 30 × 4.4e-3 = 0.13 rad/s² of
noise, far above the default threshold: the learner inserts a point at most of its checks
and its window fills (200 points), which is where the time of a sensor-on flight goes.

    python benches/online_threshold.py [--seeds 0-9] [--settings 0.02,0.1,0.26,0.4,0.4@2]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import uamgpr
from uamgpr.cli.study import seeds_arg
from uamgpr.learn.controllers import controller_flight
from uamgpr.sim.flight import simulate
from uamgpr.study.classical import flight_figures
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import survey_scenario

#: Per flight: INDI's tilt RMSE, and per setting (tilt RMSE, points inserted, seconds).
Flown = dict[str, float | tuple[float, int, float]]


def setting(text: str) -> tuple[float, float]:
    """``"0.4"`` or ``"0.4@2"``: the error threshold and the age to forget at (inf: never)."""
    threshold, _, age = text.partition("@")
    return float(threshold), float(age) if age else math.inf


def job(args: tuple[str, int, tuple[str, ...]]) -> tuple[str, Flown]:
    name, seed, settings = args
    sc = survey_scenario(name, seed)
    nominal = simulate(controller_flight("nominal", sc)[0])
    _, models, _ = case_models(sc, seed=seed, structure=False)
    out: Flown = {"indi": flight_figures(simulate(*controller_flight("indi", sc)), nominal, True)["rmse_deg"]}
    for key in settings:
        threshold, max_age = setting(key)
        fly, learner = controller_flight("online", sc, models, error_threshold=threshold, max_age=max_age)
        start = time.perf_counter()
        flight = simulate(fly, learner)
        seconds = time.perf_counter() - start
        assert flight.learning is not None  # online learns
        out[key] = (flight_figures(flight, nominal, True)["rmse_deg"], sum(flight.learning["inserted"]), seconds)
    return name, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("0-9"), help="A-B or A,B,C")
    ap.add_argument("--settings", default="0.02,0.1,0.26,0.4", help="comma-separated threshold[@max_age]")
    args = ap.parse_args()
    keys = args.settings.split(",")
    for key in keys:
        setting(key)  # a malformed setting fails here, before any flight
    names = uamgpr.scenarios.names()
    print(f"load average {os.getloadavg()[0]:.2f}; seeds {args.seeds[0]}-{args.seeds[-1]}; sensors on")
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(job, [(n, s, tuple(keys)) for n in names for s in args.seeds]))
    print("| scenario | indi | " + " | ".join(f"{k}: tilt RMSE (worst), points, ms" for k in keys) + " |")
    print("|---" * (len(keys) + 2) + "|")
    against_indi: dict[str, list[float]] = {k: [] for k in keys}
    for n in names:
        flights = [out for name, out in results if name == n]
        indi = [float(f["indi"]) for f in flights]  # type: ignore[arg-type]
        cells = []
        for k in keys:
            rows = [f[k] for f in flights]
            rmse = [r[0] for r in rows]  # type: ignore[index]
            against_indi[k] += [r / i for r, i in zip(rmse, indi)]
            points = statistics.median(r[1] for r in rows)  # type: ignore[index]
            ms = 1e3 * statistics.median(r[2] for r in rows)  # type: ignore[index]
            cells.append(f"{statistics.median(rmse):.4f} ({max(rmse):.4f}), {points:.0f}, {ms:.0f}")
        print(f"| `{n}` | {statistics.median(indi):.4f} | " + " | ".join(cells) + " |", flush=True)
    print("| all flights: online / indi, median (worst) | 1 | "
          + " | ".join(f"{statistics.median(v):.3f} ({max(v):.2f})" for v in against_indi.values()) + " |")  # fmt: skip


if __name__ == "__main__":
    main()
