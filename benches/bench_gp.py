"""Side-by-side speed of uamgpr's GP and scikit-learn's GaussianProcessRegressor on the
same models, in one run (issue 3's targets). Not a test: ``python benches/bench_gp.py``.

Rows: one-point ``predict`` (target ≤ 3 µs, report the ratio), 10 000 points (target
≥ 3× faster, mean only and with std), fitting three axes of the paper's data set with ARD,
N = 50, 5 restarts (6 optimiser runs each: from the initial values, then 5 restarts; ours
by the core's projected L-BFGS on two threads, sklearn by scipy's L-BFGS-B), same kernel,
bounds and noise floor (target ≥ 10× faster with an equal or better log marginal
likelihood); sklearn as it comes (OpenBLAS threads) and with BLAS held to one thread. Times: ``time.perf_counter``, min and median of repeats. Also the
core model's bytes for N = 50, D = 7.
"""

from __future__ import annotations

import statistics
import time
import warnings
from collections.abc import Callable

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, WhiteKernel
from sklearn.gaussian_process.kernels import ConstantKernel as C
from threadpoolctl import threadpool_limits

from uamgpr import Disturbance
from uamgpr.data import paper_dataset
from uamgpr.gp import GaussianProcess, GPConvergenceWarning

BOUNDS = {"signal_variance_bounds": (1e-3, 1e3), "length_scale_bounds": (1e-2, 1e3), "noise_variance_bounds": (1e-8, 1.0)}
FLOOR = 1e-6


def timed(fn: Callable[[], object], repeat: int, number: int = 1) -> tuple[float, float]:
    """(min, median) seconds per call over ``repeat`` batches of ``number`` calls."""
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t) / number)
    return min(out), statistics.median(out)


def sklearn_kernel(d: int) -> object:
    return C(1.0, BOUNDS["signal_variance_bounds"]) * RBF(np.ones(d), BOUNDS["length_scale_bounds"]) + WhiteKernel(
        1e-2, BOUNDS["noise_variance_bounds"]
    )


def fmt(seconds: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:8.2f} {unit}"
    return f"{seconds / 1e-9:8.1f} ns"


def main() -> None:
    warnings.simplefilter("ignore", GPConvergenceWarning)
    warnings.simplefilter("ignore", ConvergenceWarning)
    data = paper_dataset(Disturbance.constant_deg(50, 50, 0), seed=0, gyro_noise_std=1e-3)
    rows: list[tuple[str, float, float, float, float, str]] = []

    # A model on the roll axis with fixed hyperparameters, the same in both libraries
    # (sklearn gets our normalised inputs, so the kernels are identical).
    ds = data.roll
    ours = GaussianProcess("ard", n_restarts=0, seed=0, noise_floor=FLOOR, **BOUNDS).fit(ds.X, ds.y)  # type: ignore[arg-type]
    Xn = (ds.X - ours.input_offset_) / ours.input_scale_
    theta = ours.theta_
    k = sklearn_kernel(7).clone_with_theta(theta)  # type: ignore[attr-defined]
    sk = GaussianProcessRegressor(k, alpha=FLOOR, optimizer=None, normalize_y=True).fit(Xn, ds.y)
    rng = np.random.default_rng(1)
    Q = rng.uniform(ds.X.min(axis=0), ds.X.max(axis=0), (10_000, 7))
    Qn = (Q - ours.input_offset_) / ours.input_scale_
    # Ours is timed before any sklearn call: after one, BLAS worker threads spin for a
    # while and take the second core.
    q, qn = Q[:1], Qn[:1]
    o = timed(lambda: ours.predict(q), repeat=7, number=2000)
    o1 = timed(lambda: ours.predict_one(Q[0]), repeat=7, number=2000)
    s = timed(lambda: sk.predict(qn), repeat=7, number=50)
    rows.append(("predict, 1 point", *o, *s, "ours <= 3 µs"))
    rows.append(("predict_one, 1 point (float)", *o1, *s, ""))
    for std in (False, True):
        o = timed(lambda: ours.predict(Q, return_std=std), repeat=7)
        s = timed(lambda: sk.predict(Qn, return_std=std), repeat=5)
        rows.append((f"predict, 10 000 points{' + std' if std else ''}", *o, *s, ">= 3x"))

    agree = np.max(np.abs(ours.predict(Q) - sk.predict(Qn))) / np.max(np.abs(sk.predict(Qn)))

    # Fitting: three axes, ARD, N = 50, 5 restarts, same bounds and initial values.
    def fit_ours() -> list[float]:
        return [
            GaussianProcess("ard", n_restarts=5, seed=i, noise_floor=FLOOR, **BOUNDS)  # type: ignore[arg-type]
            .fit(a.X, a.y)
            .log_marginal_likelihood_value_
            for i, a in enumerate(data)
        ]

    def fit_sklearn() -> list[float]:
        out = []
        for i, a in enumerate(data):
            xn = (a.X - a.X.mean(axis=0)) / np.where(a.X.std(axis=0) > 0, a.X.std(axis=0), 1.0)
            g = GaussianProcessRegressor(
                sklearn_kernel(7), alpha=FLOOR, n_restarts_optimizer=5, normalize_y=True, random_state=i
            ).fit(xn, a.y)
            out.append(g.log_marginal_likelihood_value_)
        return out

    def fit_sklearn_one_thread() -> list[float]:
        with threadpool_limits(limits=1, user_api="blas"):
            return fit_sklearn()

    lml_ours, lml_sk = fit_ours(), fit_sklearn()
    o = timed(fit_ours, repeat=5)
    s = timed(fit_sklearn, repeat=3)
    s1 = timed(fit_sklearn_one_thread, repeat=3)
    rows.append(("fit 3 axes, ARD, N=50, 5 restarts", *o, *s, ">= 10x"))
    rows.append(("  same, sklearn with 1 BLAS thread", *o, *s1, "(ours: no BLAS)"))

    print(f"{'case':36s} {'ours min':>11s} {'ours med':>11s} {'sklearn min':>11s} {'sklearn med':>11s} {'ratio':>7s}  target")
    for name, omin, omed, smin, smed, target in rows:
        print(f"{name:36s} {fmt(omin)} {fmt(omed)} {fmt(smin)} {fmt(smed)} {smin / omin:6.1f}x  {target}")
    print(f"\nmax relative difference of the 10 000 means, ours vs sklearn: {agree:.1e}")
    print("log marginal likelihood after fitting (roll, pitch, yaw):")
    print("  ours   : " + ", ".join(f"{v:.6f}" for v in lml_ours))
    print("  sklearn: " + ", ".join(f"{v:.6f}" for v in lml_sk))
    print("  ours - sklearn: " + ", ".join(f"{a - b:+.2e}" for a, b in zip(lml_ours, lml_sk)))
    runs = [
        GaussianProcess("ard", n_restarts=5, seed=i, noise_floor=FLOOR, **BOUNDS)  # type: ignore[arg-type]
        .fit(a.X, a.y)
        .optimiser_runs_
        for i, a in enumerate(data)
    ]
    print(
        "our optimiser's likelihood / gradient evaluations (roll, pitch, yaw): "
        + ", ".join(f"{sum(r.evaluations for r in axis)} / {sum(r.gradient_evaluations for r in axis)}" for axis in runs)
    )
    c64, c32 = ours.to_core("float64"), ours.to_core("float32")
    print(f"\ncore model GaussianProcess<_, 50, 7>: f64 {c64.size_bytes} bytes, f32 {c32.size_bytes} bytes")


if __name__ == "__main__":
    main()
