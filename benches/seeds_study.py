"""The issue-9 targets over seeds 0-9, as docs/learning.md quotes them
(ranges over the seeds; one run of ``run_case`` per seed and case, as ``uamgpr
reproduce`` flies them):

    python benches/seeds_study.py
"""

from __future__ import annotations

import math
import warnings

from uamgpr.reproduce import run_case

SEEDS = range(10)
ALL = ("roll", "pitch", "yaw")


def span(values: list[float]) -> str:
    return f"{min(values):.2f}-{max(values):.2f}"


def main() -> None:
    warnings.simplefilter("ignore")
    m = {(s, c): run_case(c, seed=s).metrics for s in SEEDS
         for c in ("case1", "case2_plus30", "case2_minus30", "disturbance_change")}  # fmt: skip

    def best(metrics: dict, controllers: tuple[str, ...], axis: str) -> float:  # type: ignore[type-arg]
        return min(metrics[c][axis]["rmse_vs_disturbance_free_deg"] for c in controllers)

    for case in ("case2_plus30", "case2_minus30"):
        for axis in ("roll", "pitch"):
            ratios = {c: [best(m[s, case], (c,), axis) / best(m[s, case], ("observer", "observer_fast"), axis)
                          for s in SEEDS] for c in ("hybrid", "online")}  # fmt: skip
            better = [min(h, o) for h, o in zip(ratios["hybrid"], ratios["online"])]
            print(f"{case} {axis}: RMSE vs disturbance-free / best observer's: better of the two {span(better)} "
                  f"(hybrid {span(ratios['hybrid'])}, online {span(ratios['online'])})")  # fmt: skip
        steps = [x for s in SEEDS for c in ("hybrid", "online") for a in ALL
                 for x in m[s, case][c][a]["steady_state_error_per_step_deg"]]  # fmt: skip
        print(f"{case}: hybrid and online per-step steady error ≤ {max(steps):.4f} deg")
    change = [m[s, "disturbance_change"] for s in SEEDS]
    steady = max(d[c][a]["steady_state_error_deg"] for d in change for c in ("hybrid", "online") for a in ALL)
    recovery = max(math.inf if d[c][a]["recovery_time_s"] is None else d[c][a]["recovery_time_s"]
                   for d in change for c in ("hybrid", "online") for a in ALL)  # fmt: skip
    print(f"disturbance_change: hybrid and online steady error ≤ {steady:.4f} deg, recovery ≤ {recovery:.3f} s")
    key = "estimate_rmse_after_change_degs2"
    for c in ("hybrid", "online"):
        r = [d[c][a][key] / d["observer_fast"][a][key] for d in change for a in ("roll", "pitch")]
        print(f"disturbance_change: {c} estimate RMSE after the change / observer_fast's {min(r):.3f}-{max(r):.3f}")
    case1 = [m[s, "case1"] for s in SEEDS]
    steady1 = max(d[c][a]["steady_state_error_deg"] for d in case1 for c in ("gpr", "hybrid", "online") for a in ALL)
    early = all(d[c][a]["estimate_rmse_first_s_degs2"] < d["observer_fast"][a]["estimate_rmse_first_s_degs2"]
                for d in case1 for c in ("gpr", "hybrid", "online") for a in ("roll", "pitch"))  # fmt: skip
    print(f"case1: gpr, hybrid, online steady error ≤ {steady1:.2e} deg; first-second estimate below "
          f"observer_fast's at every seed: {early}")  # fmt: skip


if __name__ == "__main__":
    main()
