"""Monte Carlo campaign throughput (issue 10), every figure measured in this one run.

    python benches/bench_campaign.py [--runs 10000] [--gpr-runs 10000] [--hybrid-runs 1000] [--dask-runs 1000]

* a single 10 s case-1 flight from Python (``uamgpr.simulate``), the yardstick;
* N baseline case-1 flights of 10 s (the plant's inertia error dispersed), end to end:
  spec parsed, runs drawn, flown, reduced to metrics, stored in SQLite, table read
  back; local pool of 2 threads; and 1 thread, 2 threads and 2 processes on a tenth of
  the runs, interleaved, fastest of three rounds (the speed-up of 2 workers against 1);
* the same with the GPR controller (its models trained once, in the time), and with
  ``hybrid`` (its structure-aware models trained once, in the time);
* a Dask LocalCluster of 2 worker processes against the local pool at 1 000 flights;
* appending one run's record to the store.

Targets (issue 19, on a quiet machine: load average < 0.5 before the run): ≤ 20 s for
10 000 baseline flights, ≥ 1.8× on 2 workers, ≤ 40 s for 10 000 with GPR, ≤ 15 s for 1 000
``hybrid`` flights; Dask within 1.3× of the local pool, ≤ 1 ms per append.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import uamgpr
from uamgpr.campaign import Campaign, RunRecord, Store

SPEC = """\
name = "bench"
runs = {runs}
seed = 1
scenario = "case1"
controllers = ["{controller}"]
[[dispersions]]
path = "disturbance.inertia_error"
dist = "uniform"
low = -0.3
high = 0.3
"""


def single_flight_ms(repeats: int = 30) -> float:
    sc = uamgpr.scenarios.get("case1")
    uamgpr.simulate(sc)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        uamgpr.simulate(sc)
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3


def campaign_s(runs: int, controller: str = "baseline", **kw: object) -> float:
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        table = Campaign.from_toml(SPEC.format(runs=runs, controller=controller)).run(Path(d) / "c", **kw)  # type: ignore[arg-type]
        elapsed = time.perf_counter() - t
    assert len(table) == runs and set(table.column("status")) == {"ok"}
    return elapsed


def dask_s(runs: int) -> float:
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        client.submit(sum, [1]).result()  # workers up
        return campaign_s(runs, executor=client.get_executor(), workers=2)


def append_us(n: int = 5000) -> float:
    c = Campaign.from_toml(SPEC.format(runs=1, controller="baseline"))
    metrics = {axis: {m: 0.123456789 for m in ("steady_state_error_deg", "peak_error_deg", "rmse_vs_command_deg",
                                               "rmse_vs_disturbance_free_deg", "time_above_1deg_s", "control_effort_nm",
                                               "saturation_fraction")} for axis in ("roll", "pitch", "yaw")}  # fmt: skip
    with tempfile.TemporaryDirectory() as d:
        store = Store.open(Path(d) / "c", c)
        t = time.perf_counter()
        for k in range(n):
            store.append(RunRecord(k, k, "ok", "", {"disturbance.inertia_error": 0.1}, {"baseline": {"metrics": metrics}}))
        elapsed = time.perf_counter() - t
        store.close()
    return elapsed / n * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--gpr-runs", type=int, default=10_000)
    ap.add_argument("--hybrid-runs", type=int, default=1_000)
    ap.add_argument("--dask-runs", type=int, default=1_000)
    args = ap.parse_args()
    tenth = max(1, args.runs // 10)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start", flush=True)
    res: dict[str, float] = {}
    res["single_flight_ms"] = single_flight_ms()
    print(f"single 10 s case-1 flight: {res['single_flight_ms']:.2f} ms (median of 30)", flush=True)
    res["append_us"] = append_us()
    print(f"store append: {res['append_us']:.1f} µs per run", flush=True)
    # 1 and 2 workers interleaved, three rounds, fastest of each: the machine is shared.
    w1, w2, p2 = [], [], []
    for _ in range(3):
        w1.append(campaign_s(tenth, workers=1))
        w2.append(campaign_s(tenth, workers=2))
        p2.append(campaign_s(tenth, workers=2, pool="processes"))
    res["w1_s"], res["w2_s"], res["p2_s"] = min(w1), min(w2), min(p2)
    res["speedup"] = res["w1_s"] / res["w2_s"]
    print(f"{tenth} baseline flights (fastest of 3 interleaved rounds): 1 thread {res['w1_s']:.2f} s, 2 threads "
          f"{res['w2_s']:.2f} s (speed-up {res['speedup']:.2f}×), 2 processes {res['p2_s']:.2f} s "
          f"({res['w1_s'] / res['p2_s']:.2f}×)", flush=True)  # fmt: skip
    res["baseline_s"] = campaign_s(args.runs, workers=2)
    per = res["baseline_s"] / args.runs * 1e3
    print(f"{args.runs} baseline flights, 2 threads, end to end: {res['baseline_s']:.1f} s ({per:.2f} ms a run, "
          f"{per / res['single_flight_ms']:.2f}× a single flight)", flush=True)  # fmt: skip
    res["gpr_s"] = campaign_s(args.gpr_runs, "gpr", workers=2)
    print(f"{args.gpr_runs} GPR flights, 2 threads, end to end (training included): {res['gpr_s']:.1f} s", flush=True)
    res["hybrid_s"] = campaign_s(args.hybrid_runs, "hybrid", workers=2)
    print(f"{args.hybrid_runs} hybrid flights, 2 threads, end to end (both model sets trained): {res['hybrid_s']:.1f} s",
          flush=True)  # fmt: skip
    try:
        if args.dask_runs < 1:
            raise ImportError
        res["dask_s"] = dask_s(args.dask_runs)
        res["local_dask_ref_s"] = campaign_s(args.dask_runs, workers=2)
        print(f"{args.dask_runs} baseline flights: Dask LocalCluster (2 worker processes) {res['dask_s']:.2f} s, local pool "
              f"{res['local_dask_ref_s']:.2f} s: {res['dask_s'] / res['local_dask_ref_s']:.2f}×", flush=True)  # fmt: skip
    except ImportError:
        print("no Dask run (--dask-runs 0, or dask.distributed is not installed: pip install 'uamgpr[dask]')")
    res["load_end"] = os.getloadavg()[0]
    print(f"load average {res['load_end']:.2f} at the end")


if __name__ == "__main__":
    main()
