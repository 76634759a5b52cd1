"""Hostile inputs for the GP and CLI entry points (issue 11): hypothesis strategies over
types, shapes and magnitudes for ``GaussianProcess(...)``, ``.fit``, ``.predict``,
``.load`` and the ``uamgpr`` command's arguments, with a fixed, derandomised example
budget. Every case must end in a :class:`uamgpr.UamgprError` (``ParameterError``,
``KernelMatrixError``, ``ModelFileError``; never a Rust ``PanicException``, a bare
``TypeError``/``ValueError``/``IndexError`` or a numpy warning turned into garbage), or in
a correct result, checked against an independent numpy computation where there is one.
Sizes are small, so every case runs in bounded time and memory."""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import uamgpr
from uamgpr.errors import ModelFileError, ParameterError, UamgprError
from uamgpr.gp import GaussianProcess

from contexts import context

BUDGET = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def outcome(call: Callable[[], Any]) -> tuple[str, Any]:
    """``("ok", value)`` or ``("error", exception)`` for a UamgprError with a one-line
    message; anything else (a PanicException is a BaseException) fails the test."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # overflow / invalid in numpy
            warnings.simplefilter("error", getattr(np, "exceptions", np).ComplexWarning)
            value = call()
        event("ok")
        return "ok", value
    except UamgprError as e:
        message = str(e)
        assert message and "\n" not in message, repr(message)
        event(type(e).__name__)
        return "error", e
    except (KeyboardInterrupt, SystemExit, MemoryError):
        raise
    except BaseException as e:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{type(e).__module__}.{type(e).__qualname__} instead of a UamgprError: {e!r}")


# ---------------------------------------------------------------- strategies

finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)
numbers = st.one_of(
    st.integers(-(2**70), 2**70),
    finite_or_not,
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e-100, 1e100, 1e300, 1.7976931348623157e308, 1e150, 1e154]),
)
hostile_scalars = st.one_of(
    st.none(),
    st.booleans(),
    numbers,
    st.complex_numbers(max_magnitude=1e10),
    st.text(max_size=4),
    st.binary(max_size=4),
    st.sampled_from([np.float64(1.0), np.int32(3), np.bool_(True), np.complex64(1j), np.float32(np.nan)]),
    st.sampled_from([object(), print, int, Ellipsis, NotImplemented]),  # objects that are not numbers
)


def hostile_values(max_leaves: int = 6) -> st.SearchStrategy[Any]:
    leaves = st.one_of(hostile_scalars, st.lists(numbers, max_size=3), st.tuples(numbers, numbers))
    return st.recursive(leaves, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=2), inner, max_size=2), max_leaves=max_leaves)


dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_, np.complex128, "U3", "S2", object])


@st.composite
def hostile_arrays(draw: st.DrawFn, max_dims: int = 3) -> Any:
    dtype = np.dtype(draw(dtypes))
    shape = draw(hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=5))
    if dtype.kind == "f":
        elements = st.floats(allow_nan=True, allow_infinity=True, width=8 * dtype.itemsize)
    elif dtype.kind == "O":
        elements = st.one_of(st.floats(-5, 5), st.none(), st.text(max_size=2))
    else:
        elements = None
    a = draw(hnp.arrays(dtype, shape, elements=elements))
    return draw(st.sampled_from([a, a.tolist() if dtype.kind != "O" else a]))


magnitudes = st.sampled_from([1e-300, 1e-10, 1.0, 1e10, 1e99, 1e101, 1e154, 1e300])


@st.composite
def training_sets(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    """Real, finite data of 1-6 points in 1-3 inputs, of every magnitude, with
    duplicated rows and constant columns."""
    n, d = draw(st.integers(1, 6)), draw(st.integers(1, 3))
    X = draw(hnp.arrays(np.float64, (n, d), elements=st.floats(-10, 10))) * draw(magnitudes)
    y = draw(hnp.arrays(np.float64, (n,), elements=st.floats(-10, 10))) * draw(magnitudes)
    if draw(st.booleans()) and n > 1:
        X[-1] = X[0]
    return X, y


CONSTRUCTOR_ARGS = (
    "kernel", "n_restarts", "signal_variance_bounds", "length_scale_bounds", "noise_variance_bounds",
    "signal_variance", "length_scale", "noise_variance", "noise_floor", "seed", "optimize", "max_points",
)  # fmt: skip


# ---------------------------------------------------------------- the reference


def reference_mean(gp: GaussianProcess, X: np.ndarray, y: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """The posterior mean at ``Q`` in plain numpy (standardisation with the core's scale
    floor √ε·max(|mean|, 1), SE kernel, K + (σ_n² + floor) I), for fixed hyperparameters."""

    def standardise(v: np.ndarray) -> tuple[float, float]:
        m = float(np.mean(v))
        s = float(np.sqrt(np.mean((v - m) ** 2)))
        return m, (s if s > math.sqrt(np.finfo(float).eps) * max(abs(m), 1.0) else 1.0)

    cols = [standardise(X[:, k]) for k in range(X.shape[1])]
    off, sc = np.array([c[0] for c in cols]), np.array([c[1] for c in cols])
    yo, ys = standardise(y)
    theta = gp.theta_
    sf2, ell, sn2 = math.exp(theta[0]), np.exp(theta[1:-1]), math.exp(theta[-1])
    A, B = (X - off) / sc / ell, (Q - off) / sc / ell
    k = lambda P, R: sf2 * np.exp(-0.5 * ((P[:, None, :] - R[None, :, :]) ** 2).sum(-1))  # noqa: E731
    Ky = k(A, A) + (sn2 + gp.noise_floor) * np.eye(len(X))
    alpha = np.linalg.solve(Ky, (y - yo) / ys)
    return yo + ys * (k(B, A) @ alpha)


# ---------------------------------------------------------------- GaussianProcess(...)


#: Values of the right kind, at the edges of their ranges, so that accepted settings are
#: drawn too.
near_valid = st.one_of(
    st.floats(1e-120, 1e120),
    st.integers(-2, 2**33),
    st.tuples(st.floats(1e-120, 1e3), st.floats(1e-3, 1e120)),
    st.lists(st.floats(1e-3, 1e3), min_size=1, max_size=3),
    st.sampled_from(["ard", "isotropic", None, True, False, 0, 1000, 1001, 2**32 - 1, (1e-100, 1e100), (1e100, 1e-100)]),
)


@BUDGET
@given(st.sampled_from(CONSTRUCTOR_ARGS), st.one_of(hostile_values(), near_valid))
def test_constructor_with_a_hostile_argument(name: str, value: Any) -> None:
    kind, result = outcome(lambda: GaussianProcess(**{name: value}))
    if kind == "error":
        assert isinstance(result, ParameterError)
        assert str(result).startswith(name), str(result)  # the message names the argument
        return
    # Accepted: then it is of the documented type and range.
    gp = result
    assert gp.kernel in ("ard", "isotropic")
    assert type(gp.n_restarts) is int and 0 <= gp.n_restarts <= 1000
    assert gp.seed is None or (type(gp.seed) is int and 0 <= gp.seed < 2**32)
    assert type(gp.optimize) is bool
    for b in (gp.signal_variance_bounds, gp.length_scale_bounds, gp.noise_variance_bounds):
        assert all(type(v) is float and 1e-100 <= v <= 1e100 for v in b) and b[0] <= b[1]
    assert all(type(v) is float and math.isfinite(v) and v > 0 for v in (gp.signal_variance, gp.noise_variance))
    assert type(gp.noise_floor) is float and 0 <= gp.noise_floor <= 1e100


# ---------------------------------------------------------------- .fit


@BUDGET
@given(hostile_arrays(), hostile_arrays())
def test_fit_with_hostile_arrays(X: Any, y: Any) -> None:
    kind, result = outcome(lambda: GaussianProcess(optimize=False).fit(X, y))
    if kind == "ok":
        Xa = np.asarray(X, dtype=float)
        assert np.isfinite(result.predict(Xa)).all()


@BUDGET
@given(training_sets(), st.sampled_from(["ard", "isotropic"]), st.booleans())
def test_fit_of_every_magnitude_is_an_error_or_correct(data: tuple[np.ndarray, np.ndarray], kernel: str, optimize: bool) -> None:
    X, y = data
    gp = GaussianProcess(kernel, optimize=optimize, n_restarts=0)  # type: ignore[arg-type]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", uamgpr.GPConvergenceWarning)
        kind, result = outcome(lambda: gp.fit(X, y))
    if kind == "error":
        # Only the documented refusal: a magnitude beyond MAX_ABS_VALUE.
        assert max(np.abs(X).max(), np.abs(y).max()) > 1e100, str(result)
        assert "beyond the supported 1e+100" in str(result)
        return
    rng = np.random.default_rng(0)
    Q = np.vstack([X, X.min(axis=0) + (X.max(axis=0) - X.min(axis=0)) * rng.uniform(size=(4, X.shape[1]))])
    mean, std = result.predict(Q, return_std=True)
    assert np.isfinite(mean).all() and np.isfinite(std).all() and (std >= 0).all()
    if result.jitter_ == 0.0:
        ref = reference_mean(result, X, y, Q)
        scale = max(float(np.abs(y).max()), float(np.abs(ref).max()), 1e-300)
        np.testing.assert_allclose(mean, ref, rtol=0, atol=1e-7 * scale)


@BUDGET
@given(st.sampled_from(CONSTRUCTOR_ARGS), st.one_of(hostile_values(max_leaves=3), near_valid, near_valid))
def test_fit_after_any_accepted_setting(name: str, value: Any) -> None:
    """Whatever the constructor accepts, a fit on small data ends in a result with finite
    predictions or in a UamgprError (e.g. a kernel matrix that cannot be factored)."""
    kwargs = {"n_restarts": 0, name: value}
    kind, gp = outcome(lambda: GaussianProcess(**kwargs))
    if kind == "error":
        return
    gp.n_restarts = min(gp.n_restarts, 1)  # bounded time: the restarts are a tested bound already
    X = np.linspace(-1, 1, 12).reshape(6, 2)
    y = np.sin(3 * X[:, 0]) + X[:, 1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", uamgpr.GPConvergenceWarning)
        kind, fitted = outcome(lambda: gp.fit(X, y))
    if kind == "ok":
        m, s = fitted.predict(X, return_std=True)
        assert np.isfinite(m).all() and np.isfinite(s).all()


# ---------------------------------------------------------------- .predict


@pytest.fixture(scope="module")
def fitted() -> GaussianProcess:
    X = np.linspace(-1, 1, 20).reshape(10, 2)
    return GaussianProcess(n_restarts=1).fit(X, np.cos(2 * X[:, 0]) - X[:, 1], context=context(2))


@BUDGET
@given(hostile_arrays(), hostile_values(max_leaves=2), hostile_values(max_leaves=2))
def test_predict_with_hostile_inputs(fitted: GaussianProcess, X: Any, return_std: Any, include_noise: Any) -> None:
    for call in (
        lambda: fitted.predict(X),
        lambda: fitted.predict(X, return_std=return_std, include_noise=include_noise),
        lambda: fitted.predict_one(X, return_std=return_std),
    ):
        kind, result = outcome(call)
        if kind == "ok":
            values = np.concatenate([np.ravel(np.asarray(r, dtype=float)) for r in (result if isinstance(result, tuple) else (result,))])
            assert np.isfinite(values).all()


# ---------------------------------------------------------------- .load


@pytest.fixture(scope="module")
def good_file(tmp_path_factory: pytest.TempPathFactory, fitted: GaussianProcess) -> bytes:
    return fitted.save(tmp_path_factory.mktemp("model") / "m.json").read_bytes()


@contextlib.contextmanager
def scratch() -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as d:
        yield Path(d)


def _paths(payload: dict[str, Any]) -> list[tuple[Any, ...]]:
    paths: list[tuple[Any, ...]] = []
    for key, value in payload.items():
        paths.append((key,))
        if isinstance(value, dict):
            paths += [(key, k) for k in value]
    return paths


@BUDGET
@given(st.data())
def test_load_of_hostile_files(fitted: GaussianProcess, good_file: bytes, data: st.DataObject) -> None:
    """Random bytes, truncations, byte flips, and payload values replaced by hostile JSON
    with the hash recomputed (a faulty writer): a ModelFileError, or, when the edit
    changed nothing that matters, the same model."""
    header, body = good_file.split(b"\n", 1)
    how = data.draw(st.sampled_from(["bytes", "truncate", "flip", "payload", "header"]))
    if how == "bytes":
        raw = data.draw(st.binary(max_size=300) | st.just(b'{"format": "uamgpr.GaussianProcess"}\n' + b"[" * 5000))
    elif how == "truncate":
        raw = good_file[: data.draw(st.integers(0, len(good_file) - 1))]
    elif how == "flip":
        i = data.draw(st.integers(0, len(good_file) - 1))
        raw = good_file[:i] + bytes([good_file[i] ^ data.draw(st.integers(1, 255))]) + good_file[i + 1 :]
    elif how == "payload":
        payload = json.loads(body)
        path = data.draw(st.sampled_from(_paths(payload)))
        target = payload
        for k in path[:-1]:
            target = target[k]
        json_values = st.recursive(
            st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False) | st.text(max_size=3),
            lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=2), inner, max_size=2),
            max_leaves=5,
        )
        target[path[-1]] = data.draw(json_values)
        new_body = json.dumps(payload).encode()
        head = json.loads(header)
        head.update(bytes=len(new_body), sha256=hashlib.sha256(new_body).hexdigest())
        raw = json.dumps(head).encode() + b"\n" + new_body
    else:
        head = json.loads(header)
        head[data.draw(st.sampled_from(["bytes", "format", "sha256", "version", "extra"]))] = data.draw(hostile_values(3).filter(_jsonable))
        raw = json.dumps(head).encode() + b"\n" + body
    with scratch() as d:
        p = d / "m.json"
        p.write_bytes(raw)
        kind, result = outcome(lambda: GaussianProcess.load(p))
    if kind == "error":
        assert isinstance(result, ModelFileError), repr(result)
        return
    Q = np.linspace(-1, 1, 8).reshape(4, 2)
    np.testing.assert_array_equal(result.predict(Q), fitted.predict(Q))


def _jsonable(value: Any) -> bool:
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError):
        return False
    return True


@BUDGET
@given(hostile_values(max_leaves=2), hostile_values(max_leaves=2))
def test_load_with_hostile_arguments(path: Any, max_bytes: Any) -> None:
    kind, result = outcome(lambda: GaussianProcess.load(path, max_bytes=max_bytes))
    assert kind == "error"


# ---------------------------------------------------------------- the CLI's arguments


@pytest.fixture(scope="module")
def trained_models(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, list[str]]:
    from uamgpr.data import paper_dataset
    from uamgpr.reproduce import train_models

    scenario = uamgpr.scenarios.get("case1")
    models = train_models(paper_dataset(scenario.disturbance, seed=0, control_rate_hz=scenario.rate_hz), seed=0)
    d = tmp_path_factory.mktemp("models")
    return models, [str(m.save(d / f"{axis}.json")) for m, axis in zip(models, ("roll", "pitch", "yaw"))]


VALUES = st.one_of(
    st.sampled_from(["0", "-1", "1", "50", "0.5", "0.001", "1e-5", "1e9", "nan", "inf", "-inf", "abc", "", " ", "2147483648",
                     "case1", "case9", "baseline", "observer", "gpr", "magic", "x.npz", "x.png", "x.pdf", "x.svg", "x.jpg",
                     "out", "sub/dir/x.npz", "file", "file/x.npz", "dir", "dir.npz", "/proc/x.npz", "/dev/null", "/dev/zero",
                     "results", "--out", "-", "é", "x\nnpz", "ROLL"]),
    st.text(max_size=4),
)  # fmt: skip
# Options (the common ones several times, --help and --version once: they end the run).
OPTIONS = st.sampled_from(
    ["--out", "--plot", "--duration", "--allocation", "--controller", "--model", "--seed", "--n-points",
     "--no-figures", "--bogus"] * 4 + ["--help", "--version", "-h"]
)  # fmt: skip


@st.composite
def argvs(draw: st.DrawFn) -> list[str]:
    command = draw(st.sampled_from(["simulate"] * 4 + ["reproduce"] * 3 + ["list", "fly"]))
    argv = [command]
    if command == "simulate":
        argv.append(draw(st.sampled_from(["case1", "case1_nominal", "rotor_failure", "case9", "--out"])))
    for _ in range(draw(st.integers(0, 5))):
        argv.append(draw(OPTIONS))
        argv += [draw(VALUES) for _ in range(draw(st.integers(0, 3)))]
    return argv


@st.composite
def nearly_valid_argvs(draw: st.DrawFn) -> list[str]:
    """A command that would run, with zero to two hostile changes."""
    argv = draw(
        st.sampled_from(
            [
                ["simulate", "case1", "--out", "x.npz", "--duration", "0.01"],
                ["simulate", "rotor_failure", "--out", "dir/x.npz", "--duration", "0.002", "--controller", "observer"],
                ["simulate", "case1", "--out", "x.npz", "--duration", "0.005", "--controller", "gpr"],
                ["simulate", "case1", "--out", "x.npz", "--duration", "0.005", "--controller", "gpr", "--model", "ROLL", "ROLL", "ROLL"],
                ["reproduce", "--out", "results", "--seed", "3"],
                ["reproduce", "--out", "dir", "--no-figures"],
                ["list"],
            ]
        )
    )
    for _ in range(draw(st.integers(0, 2))):
        i = draw(st.integers(0, len(argv)))
        argv = argv[:i] + [draw(st.one_of(OPTIONS, VALUES))] + argv[i:]
    return argv


@BUDGET
@given(st.one_of(argvs(), nearly_valid_argvs()))
def test_cli_with_hostile_arguments(monkeypatch: pytest.MonkeyPatch, trained_models: tuple[Any, list[str]], argv: list[str]) -> None:
    """In-process ``main(argv)`` in a scratch directory with a file, a directory and a
    directory named like an output. Exit 0 (the work done), or exit 2 with exactly one
    line ``uamgpr: error: ...`` and nothing written; ``--help``/``--version`` exit 0.
    Training and the paper's study are replaced by recorders (their cost is not the
    point; what reaches them must have passed every check)."""
    import uamgpr.learn.training as training_module
    import uamgpr.study.reproduce as reproduce_module
    from uamgpr.cli import main

    models, model_paths = trained_models
    argv = [model_paths[0] if a == "ROLL" else a for a in argv]
    reached: list[dict[str, Any]] = []

    def fake_reproduce(out: Any, **kwargs: Any) -> dict[str, Any]:
        reached.append({"out": out, **kwargs})
        return {}

    monkeypatch.setattr(reproduce_module, "reproduce", fake_reproduce)
    monkeypatch.setattr(training_module, "train_models", lambda *a, **k: models)
    old = os.getcwd()
    with scratch() as d:
        (d / "file").write_text("x")
        (d / "dir").mkdir()
        (d / "dir.npz").mkdir()
        before = {p.name for p in d.iterdir()}
        os.chdir(d)
        err, out = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                code = main(argv)
        except SystemExit as e:  # --help and --version
            assert e.code == 0, (argv, err.getvalue())
            return
        except BaseException as e:  # noqa: BLE001
            pytest.fail(f"{argv}: {type(e).__module__}.{type(e).__qualname__}: {e!r}")
        finally:
            os.chdir(old)
        lines = err.getvalue().splitlines()
        event(f"exit {code}")
        if code == 2:
            assert len(lines) == 1 and lines[0].startswith("uamgpr: error: "), (argv, err.getvalue())
            assert {p.name for p in d.iterdir()} == before, argv  # nothing written
        else:
            assert code == 0, (argv, code, err.getvalue())
            for r in reached:  # what reached the study passed every check
                assert type(r["seed"]) is int and 0 <= r["seed"] <= 2**31 - 1 and r["n_points"] == 50
                assert not Path(d, r["out"]).is_file()
