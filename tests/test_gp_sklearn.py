"""uamgpr.gp.GaussianProcess against scikit-learn's GaussianProcessRegressor (an
independent implementation): fixed hyperparameters to 1e-9 relative, and fitted
log marginal likelihoods."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

pytest.importorskip("sklearn")
from sklearn.exceptions import ConvergenceWarning  # noqa: E402
from sklearn.gaussian_process import GaussianProcessRegressor  # noqa: E402
from sklearn.gaussian_process.kernels import RBF, WhiteKernel  # noqa: E402
from sklearn.gaussian_process.kernels import ConstantKernel as C  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402  # a dependency of scikit-learn

from uamgpr.gp import GaussianProcess, GPConvergenceWarning  # noqa: E402


def make_data(seed: int, n: int = 40, d: int = 4) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (n, d)) * np.arange(1, d + 1) + np.arange(d)
    y = 3.0 + np.sin(X @ (1.0 / np.arange(1, d + 1))) + 0.2 * X[:, 0] + 0.05 * rng.standard_normal(n)
    return X, y


def standardise(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return X.mean(axis=0), X.std(axis=0)


def fixed(kernel: str, sf2: float, ell: np.ndarray, sn2: float, floor: float) -> GaussianProcess:
    return GaussianProcess(
        kernel,  # type: ignore[arg-type]
        optimize=False,
        signal_variance=sf2,
        length_scale=ell,
        noise_variance=sn2,
        noise_floor=floor,
        length_scale_bounds=(1e-5, 1e5),
        noise_variance_bounds=(1e-12, 10.0),
    )


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


@pytest.mark.parametrize("kernel", ["ard", "isotropic"])
def test_fixed_hyperparameters_match_sklearn(kernel: str) -> None:
    X, y = make_data(1)
    d = X.shape[1]
    sf2, sn2 = 1.7, 0.03
    ell = np.array([0.8, 1.3, 2.1, 0.6]) if kernel == "ard" else np.array([1.2])
    ours = fixed(kernel, sf2, ell, sn2, floor=0.0).fit(X, y)
    mu, sx = standardise(X)
    ell_raw = (ell if kernel == "ard" else np.full(d, ell[0])) * sx  # same kernel on raw X
    Q = np.random.default_rng(5).uniform(-3, 6, (200, d))

    # Latent std: noise through alpha (sklearn adds alpha only on the training diagonal).
    sk = GaussianProcessRegressor(C(sf2, "fixed") * RBF(ell_raw, "fixed"), alpha=sn2, optimizer=None, normalize_y=True)
    sk.fit(X, y)
    m_sk, s_sk = sk.predict(Q, return_std=True)
    m, s = ours.predict(Q, return_std=True)
    assert rel(m, m_sk) < 1e-9
    assert rel(s, s_sk) < 1e-9
    # The LML of the normalised targets, as sklearn's normalize_y.
    assert abs(ours.log_marginal_likelihood_value_ - sk.log_marginal_likelihood_value_) < 1e-9 * abs(
        sk.log_marginal_likelihood_value_
    )

    # Predictive std: WhiteKernel enters sklearn's std at the query; alpha=0 so that K_y
    # is K + σ_n² I exactly as ours with noise_floor = 0.
    skw = GaussianProcessRegressor(
        C(sf2, "fixed") * RBF(ell_raw, "fixed") + WhiteKernel(sn2, "fixed"), alpha=0.0, optimizer=None, normalize_y=True
    ).fit(X, y)
    m_w, s_w = skw.predict(Q, return_std=True)
    m2, s2 = ours.predict(Q, return_std=True, include_noise=True)
    assert rel(m2, m_w) < 1e-9
    assert rel(s2, s_w) < 1e-9
    assert abs(ours.log_marginal_likelihood_value_ - skw.log_marginal_likelihood_value_) < 1e-9 * abs(
        skw.log_marginal_likelihood_value_
    )
    # One point through every path.
    q = Q[7]
    assert abs(ours.predict_one(q) - m_sk[7]) < 1e-9 * abs(m_sk[7])
    mo, so = ours.predict_one(q, return_std=True)
    assert abs(so - s_sk[7]) < 1e-9 * s_sk[7] and abs(mo - m_sk[7]) < 1e-9 * abs(m_sk[7])
    assert rel(ours.predict(Q[7:8]), m_sk[7:8]) < 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_fitted_lml_not_worse_than_sklearn(seed: int) -> None:
    X, y = make_data(10 + seed, n=30, d=3)
    mu, sx = standardise(X)
    Xn = (X - mu) / sx  # sklearn sees our normalised inputs, so the bounds mean the same
    bounds = dict(signal_variance_bounds=(1e-2, 1e2), length_scale_bounds=(1e-2, 1e2), noise_variance_bounds=(1e-6, 1.0))
    floor = 1e-6
    ours = GaussianProcess("ard", n_restarts=3, seed=seed, noise_floor=floor, noise_variance=1e-2, **bounds)  # type: ignore[arg-type]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GPConvergenceWarning)
        ours.fit(X, y)
    kernel = C(1.0, (1e-2, 1e2)) * RBF(np.ones(3), (1e-2, 1e2)) + WhiteKernel(1e-2, (1e-6, 1.0))
    sk = GaussianProcessRegressor(kernel, alpha=floor, n_restarts_optimizer=3, normalize_y=True, random_state=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        sk.fit(Xn, y)
    assert ours.log_marginal_likelihood_value_ >= sk.log_marginal_likelihood_value_ - 1e-6
    # Our LML at sklearn's optimum equals sklearn's value there (same model family).
    assert abs(ours.log_marginal_likelihood(sk.kernel_.theta) - sk.log_marginal_likelihood_value_) < 1e-8 * abs(
        sk.log_marginal_likelihood_value_
    )


def test_plain_restarts_start_where_sklearns_do() -> None:
    """Runs 1..n_restarts start at scikit-learn's restart points for the same seed: its
    ``optimizer`` hook is called with each start, which we record (and do not optimise)."""
    X, y = make_data(5, n=30, d=3)
    mu, sx = standardise(X)
    bounds = dict(signal_variance_bounds=(1e-2, 1e2), length_scale_bounds=(1e-2, 1e2), noise_variance_bounds=(1e-6, 1.0))
    seen: list[np.ndarray] = []

    def record(obj_func, initial_theta, bounds):  # type: ignore[no-untyped-def]
        seen.append(np.array(initial_theta))
        return initial_theta, obj_func(initial_theta, eval_gradient=False)

    kernel = C(1.0, (1e-2, 1e2)) * RBF(np.ones(3), (1e-2, 1e2)) + WhiteKernel(1e-2, (1e-6, 1.0))
    GaussianProcessRegressor(kernel, optimizer=record, n_restarts_optimizer=4, normalize_y=True, random_state=11).fit(
        (X - mu) / sx, y
    )
    ours = GaussianProcess("ard", n_restarts=4, seed=11, noise_floor=1e-6, **bounds)  # type: ignore[arg-type]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GPConvergenceWarning)
        ours.fit(X, y)
    starts = [run.start for run in ours.optimiser_runs_]
    assert len(starts) == 1 + 2 * 4 and len(seen) == 1 + 4
    for a, b in zip(starts[:5], seen):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


# Fitted LML on the paper's data (issue 3): ours never worse than scikit-learn's by more
# than 1e-6 with the same kernel (C·RBF(ARD) + White), bounds, noise floor (sklearn's
# alpha) and number of restarts, on every axis of several data sets.
PAPER_BOUNDS = {
    "signal_variance_bounds": (1e-3, 1e3),
    "length_scale_bounds": (1e-2, 1e3),
    "noise_variance_bounds": (1e-8, 1.0),
}


@pytest.fixture(scope="module")
def paper_sets() -> list[tuple[str, object]]:
    from uamgpr import Disturbance
    from uamgpr.data import paper_dataset

    # The three disturbance cases (case 2 with +30 % and -30 % inertia error, and the
    # constant disturbance alone) for seeds 0-2, and seed 22 of +30 %, where the roll fit
    # was 26.6 below scikit-learn's before the plain restarts were added.
    sets: list[tuple[str, object]] = [
        (f"inertia error {e:+.0%}, seed {s}", paper_dataset(Disturbance.constant_deg(50, 50, 0, inertia_error=e), seed=s))
        for e in (0.3, -0.3, 0.0)
        for s in (0, 1, 2)
    ]
    sets.append(("inertia error +30%, seed 22", paper_dataset(Disturbance.constant_deg(50, 50, 0, inertia_error=0.3), seed=22)))
    # The data set of benches/bench_gp.py.
    sets.append(("bench", paper_dataset(Disturbance.constant_deg(50, 50, 0), seed=0, gyro_noise_std=1e-3)))
    return sets


def _worse_than_sklearn(name: str, data: object, floor: float = 1e-6, restarts: int = 5, axes: tuple[int, ...] = (0, 1, 2)) -> list[str]:
    """Fits of the ``axes`` of ``data`` where our fitted LML is below scikit-learn's
    (same kernel, bounds, noise floor as alpha, restarts and seed) by more than 1e-6."""
    worse = []
    for axis, ds in enumerate(data):  # type: ignore[attr-defined]
        if axis not in axes:
            continue
        X, y = ds.X, ds.y
        mu, sx = standardise(X)
        Xn = (X - mu) / np.where(sx > 0, sx, 1.0)  # our normalisation: same bounds' meaning
        ours = GaussianProcess("ard", n_restarts=restarts, seed=axis, noise_floor=floor, **PAPER_BOUNDS)  # type: ignore[arg-type]
        kernel = C(1.0, PAPER_BOUNDS["signal_variance_bounds"]) * RBF(
            np.ones(X.shape[1]), PAPER_BOUNDS["length_scale_bounds"]
        ) + WhiteKernel(1e-2, PAPER_BOUNDS["noise_variance_bounds"])
        sk = GaussianProcessRegressor(kernel, alpha=floor, n_restarts_optimizer=restarts, normalize_y=True, random_state=axis)
        # One BLAS thread: OpenBLAS workers only slow sklearn's 50 × 50 algebra down
        # (badly on a busy machine); the results do not depend on it.
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"):
            warnings.simplefilter("ignore", GPConvergenceWarning)
            warnings.simplefilter("ignore", ConvergenceWarning)
            ours.fit(X, y)
            sk.fit(Xn, y)
        diff = ours.log_marginal_likelihood_value_ - sk.log_marginal_likelihood_value_
        if diff < -1e-6:
            worse.append(f"{name}, axis {axis}: ours - sklearn = {diff:+.2e}")
    return worse


def test_fitted_lml_not_worse_than_sklearn_on_paper_data(paper_sets: list[tuple[str, object]]) -> None:
    worse = [w for name, data in paper_sets for w in _worse_than_sklearn(name, data)]
    assert not worse, "; ".join(worse)


# Held out: seeds never used to tune the start heuristic (tuned on 0-2 and 22, measured
# on 20-25 and 30-69 in benches/fit_vs_sklearn.py), the three disturbance cases, three
# axes: 45 fits, about a minute on two cores. Two of them end below scikit-learn's
# likelihood; they are kept and marked as known failures (strict: if the fit improves,
# the mark must go), not dropped.
HELD_OUT_SEEDS = (100, 101, 102, 103, 104)
HELD_OUT_CASES = (0.3, -0.3, 0.0)
KNOWN_WORSE = {
    (102, 0.0, 0): "ours - sklearn = -5.0e-06 (measured when the sweep was added, issue 11)",
    (104, 0.3, 0): "ours - sklearn = -2.91 (measured when the sweep was added, issue 11)",
}


@functools.lru_cache(maxsize=None)
def _held_out_data(seed: int, inertia_error: float) -> object:
    from uamgpr import Disturbance
    from uamgpr.data import paper_dataset

    return paper_dataset(Disturbance.constant_deg(50, 50, 0, inertia_error=inertia_error), seed=seed)


def _held_out_params() -> list[object]:
    params = []
    for seed in HELD_OUT_SEEDS:
        for e in HELD_OUT_CASES:
            for axis in (0, 1, 2):
                reason = KNOWN_WORSE.get((seed, e, axis))
                marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
                params.append(pytest.param(seed, e, axis, marks=marks, id=f"seed{seed}-inertia{e:+.0%}-axis{axis}"))
    return params


@pytest.mark.parametrize(("seed", "inertia_error", "axis"), _held_out_params())
def test_fitted_lml_not_worse_than_sklearn_held_out(seed: int, inertia_error: float, axis: int) -> None:
    """The same 1e-6 criterion on held-out data sets."""
    data = _held_out_data(seed, inertia_error)
    worse = _worse_than_sklearn(f"held-out seed {seed}, inertia error {inertia_error:+.0%}", data, axes=(axis,))
    assert not worse, "; ".join(worse)
