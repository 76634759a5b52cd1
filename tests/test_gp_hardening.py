"""uamgpr.gp hardened (issue 11): arguments validated by type and range with bounds,
normalisation overflow refused, the warnings policy, and model files (version 3 with the
hash checked before parsing, the training context and the data hash; versions 1 and 2
refused with the way to upgrade them, and upgraded; only regular files, a size limit,
settings validated as constructor arguments)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import uamgpr
import uamgpr.learn.fitting as fitting_module
import uamgpr.learn.gp as gp_module
from uamgpr.errors import ModelFileError, ParameterError
from uamgpr.gp import GaussianProcess, GPConvergenceWarning, TrainingContext

from contexts import context

DATA = Path(__file__).parent / "data"


def make_data(seed: int, n: int = 20, d: int = 2) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, d)) * np.linspace(0.5, 3, d)
    y = 0.8 * np.sin(2 * X[:, 0] + X[:, -1]) + 0.3 * X[:, -1] + 0.02 * rng.standard_normal(n)
    return X, y


def no_warnings_fit(gp: GaussianProcess, X: np.ndarray, y: np.ndarray) -> GaussianProcess:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return gp.fit(X, y, context=context(X.shape[1]))


@pytest.fixture(scope="module")
def small() -> GaussianProcess:
    X, y = make_data(1)
    return no_warnings_fit(GaussianProcess(n_restarts=1), X, y)


# ---------------------------------------------------------------- constructor arguments


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_restarts": 10**7}, r"^n_restarts must be in 0 … 1000, got 10000000"),
        ({"n_restarts": -1}, r"^n_restarts must be in 0 … 1000"),
        ({"n_restarts": True}, r"^n_restarts must be an integer, got True \(bool\)"),
        ({"n_restarts": 2.0}, r"^n_restarts must be an integer, got 2.0 \(float\)"),
        ({"n_restarts": "5"}, r"^n_restarts must be an integer"),
        ({"seed": -1}, r"^seed must be in 0 … 4294967295"),
        ({"seed": 2**32}, r"^seed must be in 0 … 4294967295"),
        ({"seed": "abc"}, r"^seed must be an integer, got 'abc' \(str\)"),
        ({"seed": 1.5}, r"^seed must be an integer"),
        ({"signal_variance": 1 + 2j}, r"^signal_variance must be a real number, got \(1\+2j\) \(complex\)"),
        ({"signal_variance": True}, r"^signal_variance must be a real number, got True \(bool\)"),
        ({"signal_variance": 0.0}, r"^signal_variance must be > 0"),
        ({"noise_variance": math.nan}, r"^noise_variance must be finite"),
        ({"noise_floor": b"1"}, r"^noise_floor must be a real number, got b'1' \(bytes\)"),
        ({"noise_floor": -1e-9}, r"^noise_floor must be >= 0"),
        ({"noise_floor": 1e101}, r"^noise_floor must be <= 1e\+100"),
        ({"signal_variance_bounds": (1e-3, 1e300)}, r"^signal_variance_bounds\[1\] must be in \[1e-100, 1e\+100\]"),
        ({"noise_variance_bounds": (1e-300, 1.0)}, r"^noise_variance_bounds\[0\] must be in \[1e-100, 1e\+100\]"),
        ({"noise_floor": Fraction(10**400)}, r"^noise_floor is too large for a float"),
        ({"signal_variance_bounds": (1.0,)}, r"^signal_variance_bounds must be a pair \(low, high\)"),
        ({"signal_variance_bounds": "ab"}, r"^signal_variance_bounds must be a pair"),
        ({"length_scale_bounds": (0.0, 1.0)}, r"^length_scale_bounds\[0\] must be > 0"),
        ({"length_scale_bounds": (2.0, 1.0)}, r"^length_scale_bounds must be \(low, high\) with low <= high"),
        ({"length_scale_bounds": (1.0, math.inf)}, r"^length_scale_bounds\[1\] must be finite"),
        ({"noise_variance_bounds": (1e-8, 1j)}, r"^noise_variance_bounds\[1\] must be a real number"),
        ({"length_scale": [1.0, 0.0]}, r"^length_scale\[1\] must be > 0"),
        ({"length_scale": [1.0, 1j]}, r"^length_scale must be an array of real numbers .*complex"),
        ({"length_scale": []}, r"^length_scale must be a number or a non-empty 1-D array"),
        ({"optimize": "no"}, r"^optimize must be True or False, got 'no' \(str\)"),
        ({"kernel": "rbf"}, r"^kernel must be 'ard' or 'isotropic', got 'rbf'"),
        ({"kernel": np.array([1])}, r"^kernel must be 'ard' or 'isotropic'"),
        ({"max_points": 0}, r"^max_points must be in 1 … "),
    ],
)
def test_constructor_rejects_with_the_argument_name(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        GaussianProcess(**kwargs)  # type: ignore[arg-type]


def test_constructor_accepts_numpy_and_python_numbers() -> None:
    gp = GaussianProcess(n_restarts=np.int64(3), seed=np.uint32(7), signal_variance=np.float32(2.0), noise_floor=0)
    assert (gp.n_restarts, gp.seed, gp.signal_variance, gp.noise_floor) == (3, 7, 2.0, 0.0)
    assert type(gp.n_restarts) is int and type(gp.signal_variance) is float
    assert GaussianProcess(seed=None, optimize=np.bool_(False)).optimize is False


def test_length_scale_of_the_wrong_length_is_an_error_at_fit() -> None:
    X, y = make_data(2, d=3)
    with pytest.raises(ParameterError, match=r"^length_scale has 2 values; the ard kernel on 3 inputs needs 1 or 3"):
        GaussianProcess(length_scale=[1.0, 2.0], optimize=False).fit(X, y)


# ---------------------------------------------------------------- fit and predict inputs


@pytest.mark.parametrize(
    ("X", "y", "message"),
    [
        (np.ones((5, 2), dtype=complex), np.ones(5), r"^X must be an array of real numbers \(int or float\), got complex"),
        (b"abcdef", np.ones(5), r"^X must be an array of real numbers, got bytes"),
        (np.ones((5, 2), dtype=bool), np.ones(5), r"^X must be an array of real numbers .*got bool"),
        ([[1.0, "a"]], [1.0], r"^X must be an array of real numbers .*strings"),
        ([[1.0, None]], [1.0], r"^X must be an array of real numbers .*objects"),
        ([[1.0, 2.0], [3.0]], [1.0, 2.0], r"^X must be an array of real numbers"),
        ([[2**70, 1.0]], [1.0], r"^X must be an array of real numbers .*objects"),
        (np.ones(5), np.ones(5), r"^X must be 2-D \(n, d\), got shape \(5,\)"),
        (np.zeros((0, 3)), np.zeros(0), r"^X must have at least one row and one column"),
        (np.zeros((3, 0)), np.zeros(3), r"^X must have at least one row and one column"),
        (np.ones((5, 2)), np.ones(4), r"^y must have 5 elements \(one per row of X\), got 4"),
        (np.ones((5, 2)), np.ones((5, 1)), r"^y must be 1-D"),
        (np.ones((5, 2)), np.array([1, 2, 3, 4, 5j]), r"^y must be an array of real numbers .*complex"),
        (np.full((5, 2), np.inf), np.ones(5), r"^X is NaN or infinite at row 0, column 0"),
        (np.ones((5, 2)), [1, 2, np.nan, 4, 5], r"^y is NaN or infinite at index 2"),
    ],
)
def test_fit_rejects_bad_inputs(X: object, y: object, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        GaussianProcess(optimize=False).fit(X, y)  # type: ignore[arg-type]


def test_training_set_size_is_bounded_and_raisable() -> None:
    X, y = make_data(3, n=30)
    with pytest.raises(ParameterError, match=r"^X has 30 rows, more than max_points = 29 .*MiB.*larger max_points"):
        GaussianProcess(optimize=False, max_points=29).fit(X, y)
    GaussianProcess(optimize=False, max_points=30).fit(X, y)
    assert gp_module.DEFAULT_MAX_POINTS == 5000


def test_normalisation_overflow_is_refused_not_garbage() -> None:
    """The issue's cases: fit(X·1e154) gave input_scale_ = inf and constant predictions,
    fit(y·1e300) predicted NaN. Both are now a clear error naming the array."""
    X, y = make_data(4)
    with pytest.raises(ParameterError, match=r"^X has a value of magnitude .* beyond the supported 1e\+100"):
        GaussianProcess(n_restarts=0).fit(X * 1e154, y)
    with pytest.raises(ParameterError, match=r"^y has a value of magnitude .* beyond the supported 1e\+100.*rescale"):
        GaussianProcess(n_restarts=0).fit(X, y * 1e300)


def test_large_but_supported_magnitudes_scale_exactly() -> None:
    """Up to the bound the fit is what it is on unscaled data (standardisation makes the
    GP invariant to units): predictions scale with y, and the input scale is numpy's
    population standard deviation."""
    X, y = make_data(5)
    a = no_warnings_fit(GaussianProcess(n_restarts=2), X, y)
    b = no_warnings_fit(GaussianProcess(n_restarts=2), X * 1e99, y * 1e99)
    np.testing.assert_allclose(b.input_scale_, np.std(X * 1e99, axis=0), rtol=1e-12)
    np.testing.assert_allclose(b.theta_, a.theta_, rtol=0, atol=1e-8)
    Q = np.random.default_rng(6).uniform(-1, 1, (40, 2)) * [0.5, 3.0]
    ma, sa = a.predict(Q, return_std=True)
    mb, sb = b.predict(Q * 1e99, return_std=True)
    assert np.all(np.isfinite(mb)) and np.all(np.isfinite(sb))
    np.testing.assert_allclose(mb / 1e99, ma, rtol=1e-9, atol=1e-9 * np.abs(ma).max())
    np.testing.assert_allclose(sb / 1e99, sa, rtol=1e-9)


def test_prediction_far_from_the_data_is_the_prior(small: GaussianProcess) -> None:
    prior_sd = small.output_scale_ * math.sqrt(small.signal_variance_)
    for q in (1e10, 1e200, -1.7e308):
        m, s = small.predict(np.full((3, 2), q), return_std=True)
        np.testing.assert_allclose(m, small.output_offset_, rtol=1e-12)
        np.testing.assert_allclose(s, prior_sd, rtol=1e-9)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda g: g.predict(np.ones((2, 2), dtype=complex)), r"^X must be an array of real numbers .*complex"),
        (lambda g: g.predict([[1.0, "x"]]), r"^X must be an array of real numbers"),
        (lambda g: g.predict(np.ones((2, 2)), return_std="yes"), r"^return_std must be True or False"),
        (lambda g: g.predict(np.ones((2, 2)), include_noise=1), r"^include_noise must be True or False"),
        (lambda g: g.predict(np.ones(2)), r"^X must be 2-D"),
        (lambda g: g.predict_one([1.0, 1j]), r"^x must be an array of real numbers .*complex"),
        (lambda g: g.predict_one(b"ab"), r"^x must be an array of real numbers, got bytes"),
        (lambda g: g.log_marginal_likelihood([1.0, 2.0]), r"^theta must have 4 elements, got 2"),
        (lambda g: g.log_marginal_likelihood(None, eval_gradient="no"), r"^eval_gradient must be True or False"),
        (lambda g: g.to_core(7), r"^dtype must be 'float64' or 'float32'"),
    ],
)
def test_predict_and_friends_reject_bad_inputs(small: GaussianProcess, call: object, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        call(small)  # type: ignore[operator]


def test_integer_and_list_queries_match_float_ones(small: GaussianProcess) -> None:
    Q = np.array([[0, 1], [1, -2]])
    np.testing.assert_array_equal(small.predict(Q), small.predict(Q.astype(float)))
    np.testing.assert_array_equal(small.predict(Q.tolist()), small.predict(Q.astype(float)))
    assert small.predict_one([0, 1]) == small.predict(Q[:1].astype(float))[0]


# ---------------------------------------------------------------- warnings policy


def test_the_papers_fit_warns_about_nothing() -> None:
    """The tour's fit (docs/tour.md) of the paper's data: length scales at their upper bound and
    the noise at its lower bound are findings (bounds_reached_), not warnings."""
    data = uamgpr.data.paper_dataset(uamgpr.Disturbance.constant_deg(50, 50, 0), seed=0)
    for ds in data:
        gp = no_warnings_fit(GaussianProcess(kernel="ard", n_restarts=5, seed=0), ds.X, ds.y)
        reached = dict(gp.bounds_reached_)
        assert reached.get("length_scale[0]") == "upper", gp.bounds_reached_  # u does not matter


@pytest.mark.parametrize(
    ("kwargs", "reported"),
    [
        ({"length_scale_bounds": (1e-2, 1e-1)}, ("length_scale[0]", "upper")),
        ({"length_scale_bounds": (5.0, 10.0)}, ("length_scale[1]", "lower")),
        ({"noise_variance_bounds": (1e-2, 1.0)}, ("noise_variance", "lower")),
    ],
)
def test_findings_at_bounds_are_reported_not_warned(kwargs: dict[str, object], reported: tuple[str, str]) -> None:
    X, y = make_data(5)
    gp = no_warnings_fit(GaussianProcess(n_restarts=0, **kwargs), X, y)  # type: ignore[arg-type]
    assert reported in gp.bounds_reached_


def test_bad_fits_still_warn(monkeypatch: pytest.MonkeyPatch) -> None:
    X, y = make_data(5)
    # The signal variance held below what the data need.
    with pytest.warns(GPConvergenceWarning, match=r"signal_variance = 0.01 is at its upper bound: the fit is limited"):
        GaussianProcess(n_restarts=0, signal_variance_bounds=(1e-3, 1e-2)).fit(X, y)
    # Duplicated inputs with (almost) no noise: K_y needs jitter.
    X2, y2 = np.repeat(X[:10], 2, axis=0), np.repeat(y[:10], 2)
    with pytest.warns(GPConvergenceWarning, match=r"K_y needed a diagonal jitter of .* raise noise_floor"):
        GaussianProcess(
            "isotropic", n_restarts=0, noise_floor=0.0, noise_variance=1e-18, noise_variance_bounds=(1e-20, 1e-18)
        ).fit(X2, y2)
    # An optimiser stopped at its iteration limit.
    monkeypatch.setattr(fitting_module, "_MAX_ITERATIONS", 1)
    with pytest.warns(GPConvergenceWarning, match=r"did not converge \(stopped: maximum number of iterations\)"):
        GaussianProcess(n_restarts=0).fit(X, y)


# ---------------------------------------------------------------- model files


def split_v2(raw: bytes) -> tuple[dict, bytes]:  # type: ignore[type-arg]
    line, newline, body = raw.partition(b"\n")
    assert newline
    return json.loads(line), body


def write_v2(path: Path, header: dict, body: bytes, rehash: bool = True) -> None:  # type: ignore[type-arg]
    if rehash:
        header = dict(header, bytes=len(body), sha256=hashlib.sha256(body).hexdigest())
    path.write_bytes(json.dumps(header).encode() + b"\n" + body)


def _data_sha256_from_scratch(gp: GaussianProcess, codes: list[int]) -> str:
    """The documented layout of ``data_sha256`` written out with numpy's bytes, from the
    model's core parts (uam_core::compensator::integrity, uamgpr.export)."""
    _, (_, p) = gp.to_core().__reduce__()
    n, d = len(p["alpha"]), len(p["input_offset"])
    h = hashlib.sha256(np.array([n, d, 1 if p["kernel"] == "ard" else 0], dtype="<u4").tobytes())
    for key in ("inputs", "cholesky_factor", "alpha", "length_scales", "input_offset", "input_scale"):
        h.update(np.asarray(p[key], dtype="<f8").tobytes())
    scalars = [p[k] for k in ("signal_variance", "noise_variance", "jitter", "output_offset", "output_scale")]
    h.update(np.asarray(scalars, dtype="<f8").tobytes())
    h.update(np.asarray(codes, dtype="<u4").tobytes())
    return h.hexdigest()


def test_version_3_layout_and_hash_over_the_stored_bytes(small: GaussianProcess, tmp_path: Path) -> None:
    raw = small.save(tmp_path / "m.json").read_bytes()
    header, body = split_v2(raw)
    assert header == {
        "bytes": len(body),
        "format": "uamgpr.GaussianProcess",
        "sha256": hashlib.sha256(body).hexdigest(),
        "version": 3,
    }
    payload = json.loads(body)
    assert payload["context"] == {
        "features": ["u", "v"],
        "vehicle": {"mass": 320.0, "inertia": [40.0, 240.0, 220.0], "arm": [2.0, 1.0], "actuator_time_constant": 0.01,
                    "thrust_max": 925.0, "coaxial_efficiency": 0.85, "torque_coefficient": 0.05, "gravity": 9.81},
        "gains": {"tau_outer": [0.5, 0.5, 0.5], "tau_inner": [0.1, 0.1, 0.1]},
        "axis": None,
    }  # fmt: skip
    assert payload["data_sha256"] == _data_sha256_from_scratch(small, [0, 1]) == small.data_sha256_
    assert GaussianProcess.load(tmp_path / "m.json").context_ == small.context_
    assert payload["settings"] == {
        "n_restarts": 1,
        "signal_variance_bounds": [1e-3, 1e3],
        "length_scale_bounds": [1e-2, 1e3],
        "noise_variance_bounds": [1e-8, 1.0],
        "seed": 0,
    }
    np.testing.assert_array_equal(payload["X"], small.X_train_)


def test_hash_is_checked_before_the_payload_is_parsed(small: GaussianProcess, tmp_path: Path) -> None:
    header, body = split_v2(small.save(tmp_path / "m.json").read_bytes())
    p = tmp_path / "x.json"
    # Not JSON at all, with the original hash: the checksum speaks, not the parser.
    garbage = b"[" * 10_000 + b"\x00\xff" * 1000
    write_v2(p, {**header, "bytes": len(garbage)}, garbage, rehash=False)
    with pytest.raises(ModelFileError, match="checksum mismatch"):
        GaussianProcess.load(p)
    # The same garbage with its own hash: now the parser, with a clear error (deep
    # nesting included, which would be a RecursionError from json).
    write_v2(p, header, b"[" * 100_000)
    with pytest.raises(ModelFileError, match="not a complete uamgpr model file"):
        GaussianProcess.load(p)
    # Appended bytes, and a truncated payload.
    p.write_bytes(json.dumps(header).encode() + b"\n" + body + b"extra")
    with pytest.raises(ModelFileError, match=r"announces \d+ payload bytes but the file has \d+ after it \(appended to\?\)"):
        GaussianProcess.load(p)
    p.write_bytes(json.dumps(header).encode() + b"\n" + body[:-10])
    with pytest.raises(ModelFileError, match=r"\(truncated\?\)"):
        GaussianProcess.load(p)
    for bad, message in [
        ({**header, "bytes": True}, "the header's bytes must be an integer"),
        ({**header, "bytes": -5}, "the header's bytes must be an integer"),
        ({**header, "sha256": "xyz"}, "sha256 must be 64 lower-case hex digits"),
        ({**header, "version": 2.0}, "version 2.0 is not supported"),
        ({**header, "extra": 1}, "the header has unexpected keys: extra"),
    ]:
        write_v2(p, bad, body, rehash=False)
        with pytest.raises(ModelFileError, match=message):
            GaussianProcess.load(p)


def test_version_1_files_are_refused_with_the_way_to_upgrade_them(tmp_path: Path) -> None:
    """tests/data/model_v1.json was written by the version-1 writer (uamgpr before
    issue 11); its predictions were stored beside it at the time. It records no feature
    names, vehicle or gains: load says so and how to re-save it; upgrade_file does, and
    the upgraded model predicts what was stored."""
    assert json.loads((DATA / "model_v1.json").read_text())["version"] == 1
    with pytest.raises(ModelFileError, match=r"model_v1\.json: model file version 1 records no feature names, "
                       r"vehicle parameters or autopilot gains.*uamgpr upgrade-model .*model_v1\.json --out NEW\.json "
                       r"--features NAME"):  # fmt: skip
        GaussianProcess.load(DATA / "model_v1.json")
    ctx = TrainingContext(("u", "phi", "command"), uamgpr.VehicleParams(), uamgpr.AutopilotGains())
    new = tmp_path / "v3.json"
    GaussianProcess.upgrade_file(DATA / "model_v1.json", new, context=ctx)
    gp = GaussianProcess.load(new)
    expected = np.load(DATA / "model_v1_expected.npz")
    m, s = gp.predict(expected["Q"], return_std=True)
    np.testing.assert_array_equal(m, expected["mean"])
    np.testing.assert_array_equal(s, expected["std"])
    assert gp.n_restarts == 2 and gp.seed == 3 and gp.context_ == ctx
    assert json.loads(new.read_bytes().partition(b"\n")[0])["version"] == 3
    # Wrong feature count, a version-3 file, a context that is not one.
    with pytest.raises(ParameterError, match=r"features names 2 inputs \(u, v\) but X has 3 columns"):
        GaussianProcess.upgrade_file(DATA / "model_v1.json", tmp_path / "x.json", context=context(2))
    with pytest.raises(ModelFileError, match="is already a version-3 model file"):
        GaussianProcess.upgrade_file(new, tmp_path / "x.json", context=ctx)
    with pytest.raises(ParameterError, match="context must be a TrainingContext"):
        GaussianProcess.upgrade_file(DATA / "model_v1.json", tmp_path / "x.json", context=("u",))  # type: ignore[arg-type]
    assert not (tmp_path / "x.json").exists()


def test_version_2_files_are_refused_and_upgraded(small: GaussianProcess, tmp_path: Path) -> None:
    """A file in the layout of format version 2 (no context, no data hash; built here from
    a version-3 file as the version-2 writer wrote it) is refused by load, upgraded by the
    command line, and then predicts as the model did."""
    from uamgpr.cli import main

    header, body = split_v2(small.save(tmp_path / "m.json").read_bytes())
    payload = json.loads(body)
    del payload["context"], payload["data_sha256"]
    old = tmp_path / "v2.json"
    write_v2(old, {**header, "version": 2}, GaussianProcess._canonical(payload) + b"\n")
    with pytest.raises(ModelFileError, match="model file version 2 records no feature names"):
        GaussianProcess.load(old)
    assert main(["upgrade-model", str(old), "--out", str(tmp_path / "new.json"), "--features", "u", "v"]) == 0
    back = GaussianProcess.load(tmp_path / "new.json")
    assert back == small
    assert main(["upgrade-model", str(old), "--out", str(tmp_path / "x.json"), "--features", "u", "nope"]) == 2
    assert main(["upgrade-model", str(old), "--out", str(tmp_path / "y.json"), "--features", "u", "v",
                 "--scenario", "case2_plus30"]) == 0  # fmt: skip
    assert GaussianProcess.load(tmp_path / "y.json").context_ == TrainingContext(
        ("u", "v"), uamgpr.scenarios.get("case2_plus30").vehicle, uamgpr.scenarios.get("case2_plus30").gains
    )
    assert main(["upgrade-model", str(old), "--out", str(tmp_path / "z.json"), "--features", "u", "v",
                 "--axis", "pitch"]) == 0  # fmt: skip
    assert GaussianProcess.load(tmp_path / "z.json").context_.axis == "pitch"
    assert main(["upgrade-model", str(old), "--out", str(tmp_path / "w.json"), "--features", "u", "v",
                 "--axis", "q"]) == 2  # fmt: skip


def test_save_needs_the_training_context(tmp_path: Path) -> None:
    X, y = make_data(2)
    gp = GaussianProcess(optimize=False).fit(X, y)
    with pytest.raises(ParameterError, match=r"this model has no training context \(feature names, vehicle, gains\)"):
        gp.save(tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()
    with pytest.raises(ParameterError, match=r"features names 3 inputs \(u, v, w\) but X has 2 columns"):
        GaussianProcess(optimize=False).fit(X, y, context=context(3))
    for bad, message in [
        (lambda: TrainingContext(("u", "x"), uamgpr.VehicleParams(), uamgpr.AutopilotGains()), r"features\[1\] must be one of u, v"),
        (lambda: TrainingContext(("u", "u"), uamgpr.VehicleParams(), uamgpr.AutopilotGains()), "must not repeat a name"),
        (lambda: TrainingContext("uv", uamgpr.VehicleParams(), uamgpr.AutopilotGains()), "non-empty sequence of feature names"),  # type: ignore[arg-type]
        (lambda: TrainingContext(("u",), None, uamgpr.AutopilotGains()), "vehicle must be a uamgpr.VehicleParams"),  # type: ignore[arg-type]
        (lambda: TrainingContext(("u",), uamgpr.VehicleParams(), {}), "gains must be a uamgpr.AutopilotGains"),  # type: ignore[arg-type]
        (lambda: TrainingContext(("u",), uamgpr.VehicleParams(), uamgpr.AutopilotGains(), "p"), "axis must be one of roll, pitch, yaw or None, got 'p'"),
    ]:
        with pytest.raises(ParameterError, match=message):
            bad()


def _v1_with(tmp_path: Path, edit) -> Path:  # type: ignore[no-untyped-def]
    """tests/data/model_v1.json edited, with its hash recomputed."""
    doc = json.loads((DATA / "model_v1.json").read_text())
    edit(doc["payload"])
    doc["sha256"] = hashlib.sha256(GaussianProcess._canonical(doc["payload"])).hexdigest()
    p = tmp_path / "v1.json"
    p.write_text(json.dumps(doc))
    return p


def _v3_with(small: GaussianProcess, tmp_path: Path, edit) -> Path:  # type: ignore[no-untyped-def]
    """A model file of ``small`` edited, with its hash recomputed (a faulty or hostile writer)."""
    header, body = split_v2(small.save(tmp_path / "good.json").read_bytes())
    payload = json.loads(body)
    edit(payload)
    p = tmp_path / "v3.json"
    write_v2(p, header, json.dumps(payload).encode())
    return p


def _set(key: str, value: object):  # type: ignore[no-untyped-def]
    def edit(payload: dict) -> None:  # type: ignore[type-arg]
        target = payload
        *parents, last = key.split(".")
        for k in parents:
            target = target[k]
        target[last] = value

    return edit


SETTINGS_CASES = [
    ("settings.n_restarts", 2.7, r"settings\.n_restarts must be an integer, got 2\.7 \(float\)"),
    ("settings.n_restarts", 10**30, r"settings\.n_restarts must be in 0 … 1000"),
    ("settings.n_restarts", True, r"settings\.n_restarts must be an integer, got True"),
    ("settings.seed", "abc", r"settings\.seed must be an integer, got 'abc' \(str\)"),
    ("settings.seed", {"a": 1}, r"settings\.seed must be an integer, got \{'a': 1\} \(dict\)"),
    ("settings.seed", -3, r"settings\.seed must be in 0 … 4294967295"),
    ("settings.length_scale_bounds", [1, "x"], r"settings\.length_scale_bounds\[1\] must be a real number"),
    ("settings.signal_variance_bounds", [1.0], r"settings\.signal_variance_bounds must be a pair"),
    ("settings.noise_variance_bounds", [0.5, 0.1], r"settings\.noise_variance_bounds must be \(low, high\) with low <= high"),
    ("settings.extra", 1, r"settings has unexpected keys: extra"),
    ("kernel", "rbf", r"kernel must be 'ard' or 'isotropic'"),
    ("noise_floor", -1.0, r"noise_floor must be >= 0"),
    ("noise_floor", "1e-6", r"noise_floor must be a real number"),
    ("output_scale", [1.0], r"output_scale must be a real number"),
    ("X", [[1, 2], ["a", 3]], r"X must be an array of real numbers"),
    ("theta", [0.0, 0.0], r"theta must have 4 elements"),
    ("theta", [50.0, 0.0, 0.0, -3.0], r"theta\[0\] = 50\.0 is outside the stored bounds \(signal_variance\)"),
    ("settings", [], r"settings must be a JSON object"),
    ("context.features", ["u", "x"], r"context\.features\[1\] must be one of u, v, w"),
    ("context.features", ["u", "v", "w"], r"context\.features names 3 inputs \(u, v, w\) but X has 2 columns"),
    ("context.vehicle.mass", -1.0, r"context\.vehicle\.mass must be strictly positive"),
    ("context.vehicle.mass", True, r"context\.vehicle\.mass must be a real number"),
    ("context.gains.tau_inner", [0.1, "x", 0.1], r"context\.gains\.tau_inner\[1\] must be a real number"),
    ("context.gains.extra", 1, r"context\.gains has unexpected keys: extra"),
    ("context", None, r"context must be a JSON object"),
    ("data_sha256", "0" * 64, r"data_sha256 '0000.*' \(str\) does not match the model's data \([0-9a-f]{64}\)"),
]


@pytest.mark.parametrize(("key", "value", "message"), SETTINGS_CASES)
def test_settings_are_validated_as_constructor_arguments(
    small: GaussianProcess, tmp_path: Path, key: str, value: object, message: str
) -> None:
    """With the hash recomputed (a faulty or hostile writer), every setting is still
    checked as the constructor checks it, naming the key; so are the context and the
    data hash."""
    p = _v3_with(small, tmp_path, _set(key, value))
    with pytest.raises(ModelFileError, match=message):
        GaussianProcess.load(p)


@pytest.mark.parametrize(("key", "value", "message"), SETTINGS_CASES[:8])
def test_settings_are_validated_as_constructor_arguments_v1(tmp_path: Path, key: str, value: object, message: str) -> None:
    """A version-1 file is checked as strictly when it is upgraded."""
    p = _v1_with(tmp_path, _set(key, value))
    ctx = TrainingContext(("u", "phi", "command"), uamgpr.VehicleParams(), uamgpr.AutopilotGains())
    with pytest.raises(ModelFileError, match=message):
        GaussianProcess.upgrade_file(p, tmp_path / "new.json", context=ctx)
    assert not (tmp_path / "new.json").exists()


def test_missing_payload_key(small: GaussianProcess, tmp_path: Path) -> None:
    p = _v3_with(small, tmp_path, lambda d: d.pop("alpha"))
    with pytest.raises(ModelFileError, match="the payload has no alpha"):
        GaussianProcess.load(p)


def test_only_regular_files_are_opened(tmp_path: Path) -> None:
    """A directory, /dev/zero and a FIFO with no writer: each a clear error at once. The
    FIFO is loaded in a child process with a timeout so that a regression (a blocking
    open) fails the test instead of hanging the suite."""
    with pytest.raises(ModelFileError, match=r"is a directory, not a regular file"):
        GaussianProcess.load(tmp_path)
    if os.path.exists("/dev/zero"):
        with pytest.raises(ModelFileError, match=r"/dev/zero: is a character device, not a regular file"):
            GaussianProcess.load("/dev/zero")
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    code = (
        "import sys\nfrom uamgpr.gp import GaussianProcess\nfrom uamgpr.errors import ModelFileError\n"
        "try:\n    GaussianProcess.load(sys.argv[1])\nexcept ModelFileError as e:\n    print(e)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "is a FIFO, not a regular file" in proc.stdout
    with pytest.raises(ParameterError, match=r"^path must be a str or os.PathLike"):
        GaussianProcess.load(b"/tmp/x.json")  # type: ignore[arg-type]


def _bytes_read() -> int:
    with open("/proc/self/io") as f:
        return int(next(line for line in f if line.startswith("rchar:")).split()[1])


@pytest.mark.skipif(not os.path.exists("/proc/self/io"), reason="needs Linux's /proc/self/io")
def test_size_limit_and_large_garbage_read_only_its_head(small: GaussianProcess, tmp_path: Path) -> None:
    """A 200 MB file (sparse: it takes no disk) is refused from its size by default, and,
    with the limit raised, after reading its first 4 KiB: the bytes this process reads
    (/proc/self/io, the kernel's count) stay far below the file's size."""
    big = tmp_path / "big.json"
    with open(big, "wb") as f:
        f.truncate(200 * 2**20)
    before = _bytes_read()
    with pytest.raises(ModelFileError, match=r"has 209715200 bytes, more than the limit of 67108864 \(pass a larger max_bytes"):
        GaussianProcess.load(big)
    with pytest.raises(ModelFileError, match="does not start with a JSON header"):
        GaussianProcess.load(big, max_bytes=2**30)
    assert _bytes_read() - before < 2**20
    # The limit is a keyword a user can lower or raise.
    good = small.save(tmp_path / "m.json")
    size = good.stat().st_size
    with pytest.raises(ModelFileError, match=f"has {size} bytes, more than the limit of {size - 1}"):
        GaussianProcess.load(good, max_bytes=size - 1)
    assert GaussianProcess.load(good, max_bytes=size).n_features_in_ == 2
    with pytest.raises(ParameterError, match="^max_bytes must be an integer"):
        GaussianProcess.load(good, max_bytes=1.5)  # type: ignore[arg-type]
