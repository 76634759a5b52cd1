"""Benchmark (issue 21): one step of the Gymnasium environment (uamgpr.gym.AttitudeEnv)
against the core's own step, side by side in one run. The target: an environment step
costs at most 2x the core step plus the Python call.

* core step: a flight of ``uamgpr.simulate`` divided by its control steps (the plant,
  sensors, autopilot and allocation of one step, in Rust, no Python per step);
* Python call: the cost of one call into the native module that returns a value
  (``VehicleParams.mass``), the floor of any per-step Python API;
* stepper: ``_core.FlightStepper.transition(action)`` called directly, the native
  transition the environment is built on (the action's checks, the step, the reward, the
  observation, ``info`` with the sample row);
* env: ``AttitudeEnv.step(action)``, what an agent calls (that transition, bound to the
  environment at reset), and the same with ``info_sample=True`` (``info`` carrying the
  step's whole sample row).

Each figure is the fastest of ``--repeat`` rounds of ``--steps`` steps, interleaved within
a round; case 1 (the paper's constant disturbance) at the rate level with an observer.

    python benches/gym_step.py [--repeat 7] [--steps 20000]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import uamgpr
from uamgpr import _core
from uamgpr.gym import AttitudeEnv
from uamgpr.sim.flight import flight_arguments


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--steps", type=int, default=20_000)
    args = ap.parse_args()
    n = args.steps
    scenario = uamgpr.scenarios.get("case1").with_(duration=n / 1000.0 + 1.0)
    estimator = uamgpr.Estimator.observer(scenario.vehicle)
    action = np.zeros(3)
    best = {k: float("inf") for k in ("core step", "Python call", "stepper", "env", "env, info_sample=True")}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        uamgpr.simulate(scenario.with_(duration=n / 1000.0), estimator)
        best["core step"] = min(best["core step"], (time.perf_counter() - t0) / n)

        plant = scenario.plant
        t0 = time.perf_counter()
        for _ in range(n):
            plant.mass  # noqa: B018 - the call is what is timed
        best["Python call"] = min(best["Python call"], (time.perf_counter() - t0) / n)

        stepper = _core.FlightStepper(**flight_arguments(scenario, estimator), level="rates", observe_estimate=True)
        step = stepper.transition
        t0 = time.perf_counter()
        for _ in range(n):
            step(action)
        best["stepper"] = min(best["stepper"], (time.perf_counter() - t0) / n)

        for name, sample in (("env", False), ("env, info_sample=True", True)):
            env = AttitudeEnv(scenario, "rates", estimator, info_sample=sample)
            env.reset(seed=0)
            env_step = env.step
            t0 = time.perf_counter()
            for _ in range(n):
                env_step(action)
            best[name] = min(best[name], (time.perf_counter() - t0) / n)

    budget = 2.0 * best["core step"] + best["Python call"]
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}")
    print(f"# fastest of {args.repeat} rounds of {n} steps, case 1 at the rate level with an observer")
    print("| per step | µs | × (2 × core step + Python call) |")
    print("|---|---:|---:|")
    for name, t in best.items():
        print(f"| {name} | {t * 1e6:.3f} | {t / budget:.2f} |")


if __name__ == "__main__":
    main()
