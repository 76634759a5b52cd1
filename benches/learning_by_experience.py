"""Learning by experience (issue 18): ``wind_steps_repeated`` flies case 2's steps twice in a
steady wind, so a controller without memory flies both passes alike and a learner should
fly the second better. For each controller, at seeds 0..N-1 as the survey flies it
(sensors on, the GPs trained at the same seed), the tilt RMSE against the disturbance-free
flight over each pass and their ratio (median over the seeds).

    python benches/learning_by_experience.py [--seeds N]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from uamgpr.learn.controllers import controller_flight
from uamgpr.sim.flight import simulate
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import survey_scenario

CONTROLLERS = ("baseline", "observer_fast", "indi", "hybrid", "online", "truth")


def passes(seed: int) -> dict[str, tuple[float, float]]:
    sc = survey_scenario("wind_steps_repeated", seed)
    nominal = simulate(controller_flight("nominal", sc)[0])
    _, models, structured = case_models(sc, seed=seed)
    half = sc.duration / 2
    out = {}
    for c in CONTROLLERS:
        fly, est = controller_flight(c, sc, models, structure_models=structured)
        f = simulate(fly, est)
        e = np.degrees(f.euler[:, :2] - nominal.euler[:, :2])
        first = f.t < half
        out[c] = tuple(float(np.sqrt(np.mean(np.sum(e[m] ** 2, axis=1)))) for m in (first, ~first))
    return out  # type: ignore[return-value]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    runs = [passes(s) for s in range(args.seeds)]
    print(f"wind_steps_repeated, seeds 0-{args.seeds - 1}: tilt RMSE vs disturbance-free (deg), medians")
    for c in CONTROLLERS:
        first = statistics.median(r[c][0] for r in runs)
        second = statistics.median(r[c][1] for r in runs)
        ratio = statistics.median(r[c][1] / r[c][0] for r in runs)
        print(f"  {c:14s} first pass {first:.4f}  second pass {second:.4f}  second / first {ratio:.3f}")


if __name__ == "__main__":
    main()
