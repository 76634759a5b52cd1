"""Fitted log marginal likelihood, ours against scikit-learn's, over many fresh data sets
(issue 3: "never worse by more than 1e-6 on the same data, several seeds"). Not a test:
``python benches/fit_vs_sklearn.py [--seeds 50-69]``.

For each seed and each disturbance case of the paper (case 2 with +30 % and −30 %
inertia error, and the constant disturbance alone), ``uamgpr.data.paper_dataset`` flies
the training data; each axis is fitted by ``uamgpr.GaussianProcess("ard", n_restarts=5,
seed=axis)`` and by scikit-learn's ``GaussianProcessRegressor`` with the same kernel
(C · RBF(ARD) + White), bounds, noise floor (its ``alpha``), restarts and seed
(``random_state``), on our standardised inputs so that the bounds mean the same.
Prints every fit where ours is worse by more than 1e-6, the distribution of the
differences, and the total fitting time of each library (sklearn with one BLAS thread).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, WhiteKernel
from sklearn.gaussian_process.kernels import ConstantKernel as C
from threadpoolctl import threadpool_limits

from uamgpr import Disturbance
from uamgpr.cli.study import seeds_arg
from uamgpr.data import paper_dataset
from uamgpr.gp import GaussianProcess, GPConvergenceWarning

BOUNDS = {"signal_variance_bounds": (1e-3, 1e3), "length_scale_bounds": (1e-2, 1e3), "noise_variance_bounds": (1e-8, 1.0)}
FLOOR = 1e-6
RESTARTS = 5
CASES = {"+30%": 0.3, "-30%": -0.3, "none": 0.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=seeds_arg, default=seeds_arg("50-69"), help="A-B (inclusive) or A,B,C, e.g. 50-69")
    args = parser.parse_args()
    warnings.simplefilter("ignore", GPConvergenceWarning)
    warnings.simplefilter("ignore", ConvergenceWarning)
    diffs: list[float] = []
    worse: list[str] = []
    t_ours = t_sk = 0.0
    for case, inertia_error in CASES.items():
        disturbance = Disturbance.constant_deg(50, 50, 0, inertia_error=inertia_error)
        for seed in args.seeds:
            for axis, ds in enumerate(paper_dataset(disturbance, seed=seed)):
                sx = ds.X.std(axis=0)
                Xn = (ds.X - ds.X.mean(axis=0)) / np.where(sx > 0, sx, 1.0)
                ours = GaussianProcess("ard", n_restarts=RESTARTS, seed=axis, noise_floor=FLOOR, **BOUNDS)  # type: ignore[arg-type]
                kernel = C(1.0, BOUNDS["signal_variance_bounds"]) * RBF(
                    np.ones(ds.X.shape[1]), BOUNDS["length_scale_bounds"]
                ) + WhiteKernel(1e-2, BOUNDS["noise_variance_bounds"])
                sk = GaussianProcessRegressor(
                    kernel, alpha=FLOOR, n_restarts_optimizer=RESTARTS, normalize_y=True, random_state=axis
                )
                t = time.perf_counter()
                ours.fit(ds.X, ds.y)
                t_ours += time.perf_counter() - t
                with threadpool_limits(limits=1, user_api="blas"):
                    t = time.perf_counter()
                    sk.fit(Xn, ds.y)
                    t_sk += time.perf_counter() - t
                diff = ours.log_marginal_likelihood_value_ - sk.log_marginal_likelihood_value_
                diffs.append(diff)
                if diff < -1e-6:
                    worse.append(f"  {case}, seed {seed}, axis {axis}: ours - sklearn = {diff:+.3g}")
        print(f"{case}: {len(diffs)} fits so far", flush=True)
    d = np.array(diffs)
    print(f"\nseeds {args.seeds[0]}-{args.seeds[-1]}, {len(d)} fits: ours worse by more than 1e-6 in {len(worse)}")
    print("\n".join(worse))
    print(
        f"ours - sklearn: min {d.min():+.3g}, median {np.median(d):+.3g}, max {d.max():+.3g}; "
        f"better by more than 1e-6 in {(d > 1e-6).sum()}, within 1e-6 in {(np.abs(d) <= 1e-6).sum()}"
    )
    print(f"fitting time: ours {t_ours:.2f} s, sklearn {t_sk:.2f} s ({t_sk / t_ours:.1f}x)")


if __name__ == "__main__":
    main()
