"""Does the in-flight learner ever lose the vehicle? ``online`` flown in every named scenario
(or those given) at seeds 0..N-1, as the survey flies it (sensors on, the GPs trained at the
same seed), two processes at once; prints the losses (roll or pitch beyond 60 deg, or a
flight the core stopped), the flights with a tilt RMSE above 0.5 deg, and per scenario the
median and worst tilt RMSE against the disturbance-free flight.

``--hold K:V`` flies the GP's mean predicted every K control steps and its variance every V
(held in between), as ``benches/prediction_interval.py`` measures them; by default each
controller's own (``online`` every step, the hybrids 10:100). ``--perturb`` flies a plant
whose inertia error is 1e-9 larger (``benches/prediction_interval.py``'s ``eps``, beyond any
instrument's resolution): how far the tail moves with a change that is no change.
``--max-age S`` makes ``online`` forget what it learnt once older than S seconds.

    python benches/online_safety.py [--scenarios a,b] [--seeds N] [--controller online] [--hold K:V] [--perturb] [--max-age S]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import uamgpr
from uamgpr.errors import DivergenceError, SingularityError
from uamgpr.learn.controllers import controller_flight
from uamgpr.sim.flight import simulate
from uamgpr.study.reproduce import case_models
from uamgpr.study.survey import LOSS_ATTITUDE_DEG, survey_scenario
from uamgpr.study.survey import _entry as survey_entry

from prediction_interval import flown


def job(args: tuple[str, int, str, int | None, int | None, bool, float]) -> tuple[str, int, float, str | None]:
    name, seed, controller, every, variance_every, perturb, max_age = args
    sc = survey_scenario(name, seed)
    nominal = simulate(controller_flight("nominal", sc)[0])
    _, models, structured = case_models(sc, seed=seed, structure=controller in ("hybrid", "hybrid_indi"))
    fly, est = controller_flight(controller, sc, models, structure_models=structured, prediction_interval=every,
                                 variance_interval=variance_every, max_age=max_age)  # fmt: skip
    if perturb:
        fly = flown(fly, "eps")
    try:
        e = survey_entry(simulate(fly, est), nominal, True)
        return name, seed, e["rmse_deg"], e["lost"]
    except (DivergenceError, SingularityError) as ex:
        return name, seed, math.nan, str(ex)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", help="comma-separated (default: every named scenario)")
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default 10)")
    parser.add_argument("--controller", default="online")
    parser.add_argument("--hold", help="K:V, the mean every K steps and the variance every V (default: the controller's)")
    parser.add_argument("--perturb", action="store_true", help="the plant's inertia error 1e-9 larger")
    parser.add_argument("--max-age", type=float, default=math.inf, help="online forgets a learnt point older than this (s)")
    args = parser.parse_args()
    every, _, variance_every = (args.hold or "").partition(":")
    hold = (int(every), int(variance_every or 1)) if args.hold else (None, None)
    names = args.scenarios.split(",") if args.scenarios else uamgpr.scenarios.names()
    jobs = [(n, s, args.controller, *hold, args.perturb, args.max_age) for n in names for s in range(args.seeds)]
    start = time.perf_counter()
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(job, jobs))
    lost = [r for r in results if r[3]]
    print(f"{args.controller} (hold {args.hold or 'its own'}{', perturbed' if args.perturb else ''}{f', max age {args.max_age:g} s' if args.max_age < math.inf else ''}): {len(results)} flights, {len(lost)} lost (beyond {LOSS_ATTITUDE_DEG:g} deg or stopped)")
    for name, seed, _, why in lost:
        print(f"  lost: {name} seed {seed}: {why}")
    high = [(n, s, round(r, 3)) for n, s, r, why in results if not why and r > 0.5]
    print(f"tilt RMSE above 0.5 deg: {len(high)} {high[:20]}")
    for n in names:
        v = [r for name, _, r, why in results if name == n and not why]
        if v:
            print(f"  {n:24s} tilt RMSE median {statistics.median(v):.4f}, worst {max(v):.4f} deg")
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
