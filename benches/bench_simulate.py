"""Benchmark: a 10 s closed-loop flight at 1 kHz with RK4 (the paper's case 1), flown by
``uamgpr.simulate`` against the plain-numpy implementation of the same loop
(tests/reference_numpy.py), side by side in one run. Target: ours ≤ 5 ms.
The same flight in real conditions (rotor aerodynamics, a 10 m/s mean wind, moderate
Dryden turbulence, an ADIS16470 gyro and attitude noise), interleaved with the plain
flight in the same loop. Target (issue 8): ≤ 1.5× the plain flight.
Then the same flight with the GPR estimator in the loop (3 GPs, N = 50, D = 7), mean
only and with the variance. Target: ≤ 15 ms.
Then (issue 9) the `hybrid` flight (GP on the structure-aware features, N = 150, plus the
observer on the residual) and the `online` flight (hybrid learning in flight, a 200-point
window), both as `uamgpr reproduce` flies them, interleaved with the plain flight.
Targets: `online` ≤ 60 ms, `hybrid` ≤ 20 ms.

    python benches/bench_simulate.py
"""

from __future__ import annotations

import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference_numpy import simulate_numpy  # noqa: E402

import uamgpr  # noqa: E402


def timed(fn, repeat: int) -> list[float]:  # type: ignore[no-untyped-def]
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def main() -> None:
    scenario = uamgpr.scenarios.get("case1")
    ours = uamgpr.simulate(scenario)  # warm-up
    ours_t = timed(lambda: uamgpr.simulate(scenario), 30)
    command = np.array([s for s in (scenario.steps[0].roll, scenario.steps[0].pitch, scenario.steps[0].yaw)])
    d = np.array(scenario.disturbance.rate)
    numpy_t = timed(lambda: simulate_numpy(command, d, scenario.duration), 2)
    angles, _ = simulate_numpy(command, d, scenario.duration)
    agree = np.abs(ours.euler - angles).max()
    print(f"machine: {platform.machine()} {platform.processor() or ''}, python {platform.python_version()}")
    print("10 s case-1 flight at 1 kHz, RK4 (10 000 control steps)")
    print(f"  uamgpr.simulate : min {min(ours_t) * 1e3:8.2f} ms   median {statistics.median(ours_t) * 1e3:8.2f} ms")
    print(f"  plain numpy     : min {min(numpy_t) * 1e3:8.2f} ms   median {statistics.median(numpy_t) * 1e3:8.2f} ms")
    print(f"  speed-up (min/min): {min(numpy_t) / min(ours_t):.0f}x   max |Δeuler| {agree:.1e} rad")

    windy = scenario.with_(
        aero=uamgpr.RotorAero(),
        wind=uamgpr.Wind.from_direction(10.0, 0.0),
        turbulence=uamgpr.Turbulence("moderate", altitude=30.0, airspeed=10.0, direction_deg=180.0),
        sensors=uamgpr.Sensors.adis16470(),
    )
    uamgpr.simulate(windy)
    plain_t, windy_t = [], []
    for _ in range(30):  # interleaved, so that both see the same machine load
        plain_t += timed(lambda: uamgpr.simulate(scenario), 1)
        windy_t += timed(lambda: uamgpr.simulate(windy), 1)
    print("the same flight with aerodynamics, wind, Dryden turbulence and sensor noise (interleaved)")
    print(f"  plain case 1    : min {min(plain_t) * 1e3:8.2f} ms   median {statistics.median(plain_t) * 1e3:8.2f} ms")
    print(f"  real conditions : min {min(windy_t) * 1e3:8.2f} ms   median {statistics.median(windy_t) * 1e3:8.2f} ms")
    print(f"  ratio (min/min) : {min(windy_t) / min(plain_t):.2f}   (median/median {statistics.median(windy_t) / statistics.median(plain_t):.2f})")

    import warnings

    from uamgpr.reproduce import gpr_estimator, train_models

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        models = train_models(uamgpr.data.paper_dataset(scenario.disturbance, seed=0))
    features = uamgpr.data.DEFAULT_FEATURES
    print("the same flight with GPR compensation (3 GPs, N = 50, D = 7)")
    for with_variance in (False, True):
        est = gpr_estimator(models, features, with_variance=with_variance)
        uamgpr.simulate(scenario, est)
        t = timed(lambda: uamgpr.simulate(scenario, est), 20)  # noqa: B023
        label = "mean + variance" if with_variance else "mean only      "
        print(f"  GPR {label}: min {min(t) * 1e3:8.2f} ms   median {statistics.median(t) * 1e3:8.2f} ms")

    from uamgpr.reproduce import controller_flight, train_structure_models

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        structured = train_structure_models(scenario)
    flights = {"plain": (scenario, None)}
    for name in ("hybrid", "online"):
        flights[name] = controller_flight(name, scenario, models, structure_models=structured)
    times: dict[str, list[float]] = {name: [] for name in flights}
    for _ in range(20):  # interleaved, so that all see the same machine load
        for name, (fly, est) in flights.items():
            times[name] += timed(lambda: uamgpr.simulate(fly, est), 1)  # noqa: B023
    print("hybrid and online as reproduce flies them, interleaved with the plain flight")
    for name, t in times.items():
        ratio = min(t) / min(times["plain"])
        print(f"  {name:<7}: min {min(t) * 1e3:8.2f} ms   median {statistics.median(t) * 1e3:8.2f} ms   {ratio:5.2f}x plain")


if __name__ == "__main__":
    main()
