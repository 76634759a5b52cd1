"""Benchmark (issue 19): every controller's flight against the uncompensated one, side by
side in one run. Case 2 at +30 % inertia, 25 s at 1 kHz (25 000 control steps), each
flight the fastest of ``--repeat`` (7) rounds, the controllers interleaved within a round
so that a noisy machine slows them alike. The estimator is built once per flight, as
``uamgpr reproduce`` does (its build, the models' copy onto the flight thread, is
counted). Targets, against ``baseline`` in the same run: ``gpr`` (mean and variance)
≤ 2×, ``hybrid`` ≤ 2×, ``online`` ≤ 2.5×, a learner of the learning issue ≤ 3×: ``hybrid_indi``
(trained offline) and ``online_indi`` (learning in flight beside INDI, from the paper's models
on eq. 38's inputs as ``benches/online_indi.py`` flies it; not in the controller registry).
``--survey`` flies the scenario as the survey does (seed 0: the sensors on), where the
online learner inserts points at most of its checks and its window grows; the last two
rows fly it forgetting what it learnt after 3 s and 1 s (``max_age``, an option).

    python benches/flight_speed.py [--repeat 7] [--scenario case2_plus30] [--survey]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import uamgpr
from uamgpr import _core
from uamgpr.learn.controllers import (
    INDI_CUTOFF_HZ, ONLINE_ERROR_THRESHOLD, ONLINE_MAX_RATE, ONLINE_MIN_INTERVAL, ONLINE_WINDOW, controller_flight,
)  # fmt: skip
from uamgpr.learn.features import DEFAULT_FEATURES
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import survey_scenario

CONTROLLERS = ("baseline", "observer_fast", "indi", "truth", "gpr", "hybrid", "hybrid_indi", "online")
TARGETS = {"gpr": 2.0, "hybrid": 2.0, "hybrid_indi": 2.0, "online": 2.5, "online_indi": 3.0}
EVERY_STEP = {"prediction_interval": 1, "variance_interval": 1}
#: (row label, controller, controller_flight keywords)
ROWS = (
    *((c, c, {}) for c in CONTROLLERS),
    ("gpr, mean only, every step", "gpr", {**EVERY_STEP, "with_variance": False}),
    ("gpr, every step", "gpr", EVERY_STEP),
    ("hybrid, every step", "hybrid", EVERY_STEP),
    ("online, forgetting at 3 s", "online", {"max_age": 3.0}),
    ("online, forgetting at 1 s", "online", {"max_age": 1.0}),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--scenario", default="case2_plus30")
    ap.add_argument("--survey", action="store_true", help="as the survey flies it (seed 0, the sensors on)")
    args = ap.parse_args()
    scenario = survey_scenario(args.scenario, 0) if args.survey else uamgpr.scenarios.get(args.scenario)
    _, models, structured = case_models(scenario, seed=0)
    flights = {
        label: controller_flight(c, scenario, models, structure_models=structured, **kw)  # type: ignore[arg-type]
        for label, c, kw in ROWS
    }
    flights["online_indi"] = (scenario, _core.Estimator.online_indi(
        [m.to_core() for m in models], list(DEFAULT_FEATURES), scenario.vehicle, 1.0 / scenario.rate_hz, INDI_CUTOFF_HZ,
        window=ONLINE_WINDOW, error_threshold=ONLINE_ERROR_THRESHOLD, min_interval=ONLINE_MIN_INTERVAL,
        max_rate=ONLINE_MAX_RATE,
    ))  # fmt: skip
    best = dict.fromkeys(flights, float("inf"))
    load = os.getloadavg()[0]
    for _ in range(args.repeat):
        for c, (sc, est) in flights.items():
            t0 = time.perf_counter()
            uamgpr.simulate(sc, est)
            best[c] = min(best[c], time.perf_counter() - t0)
    steps = round(scenario.duration * scenario.rate_hz)
    print(f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores, "
          f"load average {load:.2f} before, {os.getloadavg()[0]:.2f} after")  # fmt: skip
    print(f"{args.scenario}{' as the survey flies it' if args.survey else ''}: {scenario.duration:g} s at {scenario.rate_hz:g} Hz ({steps} steps), "
          f"fastest of {args.repeat}")  # fmt: skip
    print(f"| flight | time (ms) | µs per step | against baseline | target |")
    print("|---|---|---|---|---|")
    for c in flights:
        ratio = best[c] / best["baseline"]
        target = f"≤ {TARGETS[c]:g}×" if c in TARGETS else "—"
        print(f"| {c} | {best[c] * 1e3:.1f} | {best[c] / steps * 1e6:.2f} | {ratio:.2f}× | {target} |")
    us = {c: best[c] / steps * 1e6 for c in flights}
    print("\nwhere a step's time goes (µs, differences of the rows above):")
    print(f"  plant, autopilot, allocation, metrics (baseline): {us['baseline']:.3f}")
    print(f"  Chen's observer: {us['observer_fast'] - us['baseline']:.3f}, INDI: {us['indi'] - us['baseline']:.3f}")
    print(f"  three GP means, n = 50, D = 7: {us['gpr, mean only, every step'] - us['baseline']:.3f}")
    print(f"  their three variances: {us['gpr, every step'] - us['gpr, mean only, every step']:.3f}")
    print(f"  hybrid's three means and variances, n = 150, D = 9, and its observer: "
          f"{us['hybrid, every step'] - us['baseline']:.3f}")


if __name__ == "__main__":
    main()
