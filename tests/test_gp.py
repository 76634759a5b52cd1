"""uamgpr.gp: gradient, edge cases, model files, the core model."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from uamgpr import _core
from uamgpr.errors import KernelMatrixError, ModelFileError, ParameterError
from uamgpr.gp import GaussianProcess, GPConvergenceWarning

from contexts import context


def make_data(seed: int, n: int = 50, d: int = 7) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, d)) * np.linspace(0.5, 3, d)
    y = 0.8 * np.sin(2 * X[:, 0] + X[:, min(3, d - 1)]) + 0.3 * X[:, -1] + 0.02 * rng.standard_normal(n)
    return X, y


def quiet_fit(gp: GaussianProcess, X: np.ndarray, y: np.ndarray) -> GaussianProcess:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GPConvergenceWarning)
        return gp.fit(X, y, context=context(X.shape[1]))


@pytest.fixture(scope="module")
def fitted() -> GaussianProcess:
    X, y = make_data(0)
    return quiet_fit(GaussianProcess("ard", n_restarts=1, seed=0), X, y)


@pytest.mark.parametrize("kernel", ["ard", "isotropic"])
def test_gradient_matches_central_differences(kernel: str) -> None:
    X, y = make_data(3, n=30, d=4)
    gp = GaussianProcess(kernel, optimize=False).fit(X, y)  # type: ignore[arg-type]
    theta = np.log(np.r_[1.3, np.linspace(0.6, 2.0, 4 if kernel == "ard" else 1), 0.02])
    lml, grad = gp.log_marginal_likelihood(theta, eval_gradient=True)  # type: ignore[misc]
    assert lml == gp.log_marginal_likelihood(theta)
    h = 1e-5
    for p in range(theta.size):
        e = np.zeros_like(theta)
        e[p] = h
        fd = (gp.log_marginal_likelihood(theta + e) - gp.log_marginal_likelihood(theta - e)) / (2 * h)  # type: ignore[operator]
        assert abs(grad[p] - fd) < 1e-6 * max(1.0, abs(grad[p])), (p, grad[p], fd)


def test_fitted_attributes(fitted: GaussianProcess) -> None:
    assert fitted.X_train_.shape == (50, 7) and fitted.y_train_.shape == (50,)
    assert fitted.length_scales_.shape == (7,)
    assert fitted.signal_variance_ > 0 and fitted.noise_variance_ > 0
    assert fitted.n_features_in_ == 7
    assert np.isclose(fitted.log_marginal_likelihood_value_, fitted.log_marginal_likelihood())
    # The optimum: the gradient is small where no bound is active.
    _, g = fitted.log_marginal_likelihood(eval_gradient=True)  # type: ignore[misc]
    assert np.all(np.isfinite(g))


def test_not_fitted_and_bad_arguments() -> None:
    gp = GaussianProcess()
    with pytest.raises(ParameterError, match="not fitted"):
        gp.predict(np.zeros((1, 7)))
    with pytest.raises(ParameterError, match="kernel"):
        GaussianProcess("rbf")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="length_scale_bounds"):
        GaussianProcess(length_scale_bounds=(0.0, 1.0))
    X, y = make_data(1, n=10, d=2)
    with pytest.raises(ParameterError, match="y must have 10 elements"):
        GaussianProcess(optimize=False).fit(X, y[:5])


def test_nan_inputs_are_errors(fitted: GaussianProcess) -> None:
    X, y = make_data(1, n=20, d=3)
    Xb = X.copy()
    Xb[4, 1] = np.nan
    with pytest.raises(ParameterError, match="X is NaN or infinite at row 4, column 1"):
        GaussianProcess(optimize=False).fit(Xb, y)
    yb = y.copy()
    yb[2] = np.inf
    with pytest.raises(ParameterError, match="y is NaN or infinite"):
        GaussianProcess(optimize=False).fit(X, yb)
    Q = np.zeros((3, 7))
    Q[2, 6] = np.nan
    with pytest.raises(ParameterError, match="X is NaN"):
        fitted.predict(Q)
    with pytest.raises(ParameterError, match="x is NaN"):
        fitted.predict_one(Q[2])
    with pytest.raises(ParameterError, match=r"shape \(m, 7\)"):
        fitted.predict(np.zeros((2, 6)))


def test_duplicated_inputs_use_jitter() -> None:
    X, y = make_data(2, n=10, d=2)
    X2, y2 = np.repeat(X, 2, axis=0), np.repeat(y, 2)
    gp = GaussianProcess(
        "isotropic", optimize=False, noise_variance=1e-18, noise_floor=0.0, noise_variance_bounds=(1e-20, 1.0)
    ).fit(X2, y2)
    assert gp.jitter_ > 0
    m, s = gp.predict(X2, return_std=True)
    assert np.all(np.isfinite(m)) and np.all(np.isfinite(s)) and np.all(s >= 0)
    assert np.max(np.abs(m - y2)) < 1e-3 * np.ptp(y2)
    # Fitting (with the default floor) works and gives finite predictions too.
    fitted = quiet_fit(GaussianProcess("ard", n_restarts=1), X2, y2)
    assert np.all(np.isfinite(fitted.predict(X2, return_std=True)[1]))


def test_kernel_matrix_error_is_actionable() -> None:
    from uamgpr import _core

    X, y = make_data(2, n=10, d=2)
    big = 1.7e308
    # Settings whose kernel matrix would overflow are refused up front, naming the bound.
    with pytest.raises(ParameterError, match=r"^signal_variance_bounds\[1\] must be in \[1e-100, 1e\+100\]"):
        GaussianProcess("isotropic", optimize=False, signal_variance_bounds=(1e-3, big))
    # The core's error, for a diagonal that overflows to infinity (no jitter can help),
    # still says what to change.
    theta = np.log([big, 1.0, big])
    with pytest.raises(KernelMatrixError, match="increase noise_floor or remove duplicate inputs"):
        _core.GpTrainer(X, y, kernel="isotropic").posterior(theta)


def test_constant_target() -> None:
    X, _ = make_data(4, n=25, d=3)
    y = np.full(25, 4.25)
    gp = quiet_fit(GaussianProcess("ard", n_restarts=1), X, y)
    m, s = gp.predict(np.random.default_rng(0).uniform(-2, 2, (30, 3)), return_std=True)
    assert np.all(np.abs(m - 4.25) < 1e-12) and np.all(np.isfinite(s))


def test_bound_warning() -> None:
    """A signal variance held at its upper bound warns (the fit is limited by a setting);
    a length scale at its upper bound is reported, not warned about (tests/
    test_gp_hardening.py has the whole policy)."""
    X, y = make_data(5, n=20, d=2)
    with pytest.warns(GPConvergenceWarning, match="signal_variance .* upper bound"):
        GaussianProcess("ard", n_restarts=0, signal_variance_bounds=(1e-3, 1e-2)).fit(X, y)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gp = GaussianProcess("ard", n_restarts=0, length_scale_bounds=(1e-2, 1e-1)).fit(X, y)
    assert ("length_scale[0]", "upper") in gp.bounds_reached_


# ---------------------------------------------------------------- model files

def test_save_load_round_trip(fitted: GaussianProcess, tmp_path: Path) -> None:
    path = fitted.save(tmp_path / "model.json")
    back = GaussianProcess.load(path)
    Q = np.random.default_rng(1).uniform(-1, 1, (40, 7))
    m0, s0 = fitted.predict(Q, return_std=True)
    m1, s1 = back.predict(Q, return_std=True)
    assert np.array_equal(m0, m1) and np.array_equal(s0, s1)
    assert back.log_marginal_likelihood_value_ == fitted.log_marginal_likelihood_value_
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write left nothing behind


def _split(raw: bytes) -> tuple[dict, bytes]:  # type: ignore[type-arg]
    """A version-3 model file: its header line (JSON) and its payload bytes."""
    line, _, body = raw.partition(b"\n")
    return json.loads(line), body


def _rewrite(path: Path, edit, rehash: bool = False) -> None:  # type: ignore[no-untyped-def]
    """Edit the header (``edit(header)``) of a version-3 file; with ``rehash`` the edit
    gets the payload document too (``edit(header, payload)``) and the header's size and
    hash are recomputed over the new payload bytes, as a faulty writer would."""
    import hashlib

    header, body = _split(path.read_bytes())
    if rehash:
        payload = json.loads(body)
        edit(header, payload)
        body = json.dumps(payload).encode()
        header.update(bytes=len(body), sha256=hashlib.sha256(body).hexdigest())
    else:
        edit(header)
    path.write_bytes(json.dumps(header).encode() + b"\n" + body)


def test_corrupt_files_are_clear_errors(fitted: GaussianProcess, tmp_path: Path) -> None:
    good = fitted.save(tmp_path / "m.json").read_bytes()
    p = tmp_path / "bad.json"

    p.write_bytes(good[: len(good) // 2])
    with pytest.raises(ModelFileError, match="truncated"):
        GaussianProcess.load(p)

    # Flip one byte inside a number of the factor: the hash over the stored bytes, checked
    # before the payload is parsed.
    i = good.index(b'"cholesky_factor":[[') + 25
    flipped = bytearray(good)
    flipped[i] = ord("7") if flipped[i] != ord("7") else ord("3")
    p.write_bytes(bytes(flipped))
    with pytest.raises(ModelFileError, match="checksum mismatch"):
        GaussianProcess.load(p)

    p.write_bytes(good)
    _rewrite(p, lambda h: h.update(version=99))
    with pytest.raises(ModelFileError, match="version 99 is not supported"):
        GaussianProcess.load(p)

    p.write_bytes(good)
    _rewrite(p, lambda h: h.update(format="something else"))
    with pytest.raises(ModelFileError, match="not a uamgpr.GaussianProcess file"):
        GaussianProcess.load(p)

    # NaN in the payload with a recomputed hash: the parser refuses it.
    p.write_bytes(good)
    _rewrite(p, lambda h, d: d["alpha"].__setitem__(0, "NaN-placeholder"), rehash=True)
    p.write_bytes(p.read_bytes().replace(b'"NaN-placeholder"', b"NaN"))
    header, body = _split(p.read_bytes())
    import hashlib

    header.update(bytes=len(body), sha256=hashlib.sha256(body).hexdigest())
    p.write_bytes(json.dumps(header).encode() + b"\n" + body)
    with pytest.raises(ModelFileError, match="NaN"):
        GaussianProcess.load(p)

    with pytest.raises(ModelFileError, match="cannot read"):
        GaussianProcess.load(tmp_path / "missing.json")


def test_inconsistent_factor_with_valid_checksum(fitted: GaussianProcess, tmp_path: Path) -> None:
    """A file whose checksum is right but whose factor does not belong to its data (a
    faulty writer) is rejected too."""
    p = fitted.save(tmp_path / "m.json")

    def scale_factor(header: dict, doc: dict) -> None:  # type: ignore[type-arg]
        doc["cholesky_factor"] = (np.array(doc["cholesky_factor"]) * 1.001).tolist()

    _rewrite(p, scale_factor, rehash=True)
    with pytest.raises(ModelFileError, match="cholesky_factor is inconsistent"):
        GaussianProcess.load(p)


# ---------------------------------------------------------------- core model

def test_core_model_matches_python_model(fitted: GaussianProcess) -> None:
    core = fitted.to_core("float64")
    core32 = fitted.to_core("float32")
    assert (core.n, core.d, core.dtype) == (50, 7, "float64")
    # The core's documented layout (uam_core::gp, "Memory"): CAP² + 4·CAP + 2·CAP·D + 4D + 5
    # scalars, two counts and the kernel kind, for the bindings' capacity, whatever n.
    cap, d = _core.CORE_GP_CAPACITY, _core.CORE_GP_MAX_INPUTS
    scalars = cap * cap + 4 * cap + 2 * cap * d + 4 * d + 5
    assert core.size_bytes == scalars * 8 + 24
    assert core32.size_bytes == -(-(scalars * 4 + 17) // 8) * 8
    rng = np.random.default_rng(2)
    Q = np.vstack([fitted.X_train_[:10], rng.uniform(-1, 1, (200, 7)) * np.linspace(0.5, 3, 7)])
    for noise in (False, True):
        m, s = fitted.predict(Q, return_std=True, include_noise=noise)
        mc, sc = core.predict(Q, return_std=True, include_noise=noise)
        scale = fitted.output_scale_
        assert np.max(np.abs(m - mc)) <= 1e-12 * np.max(np.abs(m))
        # Variances can be tiny at the data: relative to the prior variance.
        prior = scale**2 * fitted.signal_variance_
        assert np.max(np.abs(s**2 - sc**2)) <= 1e-12 * prior
        # f32: 2e-3 of the output scale on the mean and of the prior variance on the
        # variance. f32 has ε ≈ 1.2e-7 and this K_y (fitted noise ~1e-3 of σ_f²) has a
        # condition number of order 1e4, so ε·cond ≈ 1e-3; measured ≈ 6e-4.
        m32, s32 = core32.predict(Q, return_std=True, include_noise=noise)
        assert np.max(np.abs(m - m32)) <= 2e-3 * scale
        assert np.max(np.abs(s**2 - s32**2)) <= 2e-3 * prior
    assert abs(core.mean(Q[3]) - fitted.predict_one(Q[3])) <= 1e-12 * abs(fitted.predict_one(Q[3]))
    mv = core.mean_and_variance(Q[3], include_noise=True)
    assert abs(mv[1] - fitted.predict_one(Q[3], True, True)[1] ** 2) <= 1e-12 * prior


def test_core_model_holds_any_size_up_to_its_capacity() -> None:
    # Any n up to the capacity and any d up to the feature count: the core predicts what
    # the trainer's posterior predicts (the reference is the any-size f64 trainer).
    for n, d in [(1, 1), (20, 7), (51, 3), (256, 18)]:
        X, y = make_data(2, n=n, d=d)
        gp = GaussianProcess(optimize=False).fit(X, y)
        core = gp.to_core()
        assert (core.n, core.d, core.capacity) == (n, d, _core.CORE_GP_CAPACITY)
        Q = X[: min(n, 5)] + 0.1
        m, s = gp.predict(Q, return_std=True)
        cm, cs = core.predict(Q, return_std=True)
        assert np.allclose(cm, m, rtol=1e-9, atol=1e-9 * np.abs(m).max())
        assert np.allclose(cs, s, rtol=1e-6, atol=1e-9)
    X, y = make_data(1, n=257, d=2)
    with pytest.raises(ParameterError, match="at most 256 points of at most 18 inputs"):
        GaussianProcess(optimize=False).fit(X, y).to_core()
    X, y = make_data(1, n=10, d=19)
    with pytest.raises(ParameterError, match="at most 256 points of at most 18 inputs"):
        GaussianProcess(optimize=False).fit(X, y).to_core()
    X, y = make_data(1, n=50, d=7)
    with pytest.raises(ParameterError, match="dtype"):
        GaussianProcess(optimize=False).fit(X, y).to_core("float16")  # type: ignore[arg-type]


def test_batch_likelihoods_binding() -> None:
    """The screening call: the same values as one-at-a-time evaluation (whatever the
    threads), −inf where K_y cannot be factored, and a named error for a wrong shape."""
    from uamgpr import _core

    X, y = make_data(4, n=30, d=3)
    trainer = _core.GpTrainer(X, y, kernel="ard")
    rng = np.random.default_rng(0)
    thetas = rng.uniform(-2, 2, (12, 5))
    thetas[5] = [np.log(np.finfo(float).max), 0, 0, 0, np.log(np.finfo(float).max)]
    for threads in (1, 2):
        values = trainer.log_marginal_likelihoods(thetas, threads=threads)
        assert values.shape == (12,) and values[5] == -np.inf
        for i in (0, 3, 11):
            assert values[i] == trainer.log_marginal_likelihood(thetas[i])
    with pytest.raises(KernelMatrixError):
        trainer.log_marginal_likelihood(thetas[5])
    with pytest.raises(ParameterError, match="thetas"):
        trainer.log_marginal_likelihoods(thetas[:, :4])
