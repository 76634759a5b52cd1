"""The classical bar of issue 18, measured: Chen's observer over its gain and INDI over its
filter cutoff in every named scenario, flown with the ADIS16470 gyro and attitude noise and a
one-step delay (a scenario's own sensors where it has them), against the disturbance-free
flight. Prints, per scenario, the budget (``observer_fast``'s throttle-rate RMS), every
setting and the best within ``ACTIVITY_BUDGET`` times it; then, per INDI cutoff, its RMSE
over the best cutoff's of each scenario (median and worst), the figures
``uam_core::estimation::INDI_CUTOFF_HZ`` was chosen by.

    python benches/classical_sweep.py [--seed N]
"""

from __future__ import annotations

import argparse
import statistics

import uamgpr
from uamgpr.study.classical import ACTIVITY_BUDGET, INDI_CUTOFFS_HZ, best, sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1, help="the sensors' noise seed (default 1)")
    args = parser.parse_args()
    rows = {}
    for name in uamgpr.scenarios.names():
        sc = uamgpr.scenarios.get(name)
        if sc.sensors is None:
            sc = sc.with_(sensors=uamgpr.Sensors.adis16470(seed=args.seed, delay_steps=1))
        settings, base = sweep(sc)
        rows[name] = (settings, base)
        print(f"{name}: budget {ACTIVITY_BUDGET} x {base:.0f}/s (observer_fast's throttle-rate RMS)")
        for s in settings:
            flag = "" if s.activity_per_s <= ACTIVITY_BUDGET * base else "  over budget"
            print(f"  {s.kind:8s} {s.value:7g}  tilt RMSE {s.rmse_deg:.4f} deg  "
                  f"throttle rate {s.activity_per_s:6.1f}/s{flag}")  # fmt: skip
        for kind in ("observer", "indi", None):
            b = best(settings, base, kind)
            label = kind or "best classical"
            print(f"  -> {label}: {b.kind} {b.value:g}, {b.rmse_deg:.4f} deg" if b else f"  -> {label}: none in budget")
    print("INDI cutoff: RMSE / the best cutoff's in each scenario (median, worst), scenarios over budget")
    for f in INDI_CUTOFFS_HZ:
        ratios, over = [], 0
        for settings, base in rows.values():
            s = next(x for x in settings if x.kind == "indi" and x.value == f)
            b = best(settings, base, "indi")
            assert b is not None
            ratios.append(s.rmse_deg / b.rmse_deg)
            over += s.activity_per_s > ACTIVITY_BUDGET * base
        print(f"  {f:5g} Hz: {statistics.median(ratios):.3f}x, {max(ratios):.3f}x, {over}")


if __name__ == "__main__":
    main()
