"""Benchmark (issue 20): the bindings built for the limited API (abi3) against the full
API, side by side. Each build's native module is given (``--modules A.so B.so``); every
measurement runs in a fresh interpreter per module, the modules alternating, fastest of
``--rounds`` (5). What crosses the boundary most: a 25 s case-2 flight (``gpr``, the numpy
result arrays), ``GaussianProcess.predict`` of one point and of 10 000, an autopilot step
with its estimator from Python, and one scenario's metrics.

    python benches/abi3_speed.py --modules /tmp/core_full.so /tmp/core_abi3.so
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = r'''
import json, sys, time
import numpy as np
import uamgpr
from uamgpr.learn.controllers import controller_flight
from uamgpr.study.reproduce import case_models
from uamgpr.sim.metrics import flight_metrics

def best(f, n, repeat=7):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        t.append((time.perf_counter() - t0) / n)
    return min(t)

sc = uamgpr.scenarios.get("case2_plus30")
_, models, _ = case_models(sc, seed=0, n_restarts=1)
fly, est = controller_flight("gpr", sc, models)
x1 = np.zeros((1, 7)); x = np.random.default_rng(0).normal(size=(10_000, 7))
gp = models[0]
ap = sc.autopilot()
z = np.zeros(3)
nominal = uamgpr.simulate(sc.disturbance_free())
flight = uamgpr.simulate(fly, est)
out = {
    "_module": uamgpr._core.__file__,
    "flight gpr, 25 s (ms)": best(lambda: uamgpr.simulate(fly, est), 1) * 1e3,
    "predict, 1 point (us)": best(lambda: gp.predict(x1), 200) * 1e6,
    "predict, 10 000 points with std (ms)": best(lambda: gp.predict(x, return_std=True), 3) * 1e3,
    "Autopilot.step with the gpr estimator (us)": best(lambda: ap.step(z, z, z, z, estimator=est, dt=1e-3), 500) * 1e6,
    "flight_metrics (ms)": best(lambda: flight_metrics(flight, nominal), 5) * 1e3,
}
print(json.dumps(out))
'''


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--modules", nargs=2, required=True, metavar=("FULL", "ABI3"))
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    results: list[list[dict[str, float]]] = [[], []]
    with tempfile.TemporaryDirectory() as d:
        trees = []
        for i, module in enumerate(args.modules):
            tree = Path(d) / f"t{i}"
            shutil.copytree(ROOT / "python" / "uamgpr", tree / "uamgpr", ignore=shutil.ignore_patterns("_core*.so"))
            suffix = ".abi3.so" if "abi3" in Path(module).name else ".cpython-311-x86_64-linux-gnu.so"
            shutil.copy(module, tree / "uamgpr" / f"_core{suffix}")
            trees.append(tree)
        for _ in range(args.rounds):
            for i, tree in enumerate(trees):
                env = {**os.environ, "PYTHONPATH": str(tree)}
                proc = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
                results[i].append(json.loads(proc.stdout))
    print(f"load average {os.getloadavg()[0]:.2f}; fastest of {args.rounds} fresh interpreters per build")
    print("| what | full API | abi3 | abi3 / full |")
    print("|---|---|---|---|")
    for i, module in enumerate(args.modules):
        # The build measured is the one given (the file name says which API it is for).
        assert all(("abi3" in Path(r["_module"]).name) == ("abi3" in Path(module).name) for r in results[i])
    for key in (k for k in results[0][0] if not k.startswith("_")):
        a = min(r[key] for r in results[0])
        b = min(r[key] for r in results[1])
        print(f"| {key} | {a:.3g} | {b:.3g} | {b / a:.3f} |")


if __name__ == "__main__":
    main()
