"""`uamgpr export` and uamgpr.export: the files, the hash, bad input."""

from __future__ import annotations

import dataclasses
import hashlib
import re
from pathlib import Path

import numpy as np
import pytest

import uamgpr
from uamgpr import _core
from uamgpr.cli import main
from uamgpr.errors import ParameterError
from uamgpr.export import core_parts, data_hash, export_compensator, posterior_parts
from uamgpr.gp import GaussianProcess

from contexts import context

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def models() -> list[GaussianProcess]:
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 7))
    return [GaussianProcess(n_restarts=0, seed=k).fit(X, np.sin(X[:, k]) + 0.1 * k, context=context(7)) for k in range(3)]


def test_cli_writes_both_files_from_model_files(models: list[GaussianProcess], tmp_path: Path) -> None:
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", models)]
    assert main(["export", *paths, "--out", str(tmp_path / "out")]) == 0
    header = (tmp_path / "out" / "uamgpr_model.h").read_text()
    rust = (tmp_path / "out" / "uamgpr_model.rs").read_text()
    digest = data_hash([core_parts(m) for m in models], [0, 1, 2, 3, 4, 5, 12])
    assert digest in header and digest in rust
    assert "static const UamgprConfig uamgpr_model_config" in header
    assert "pub const MODELS: [ModelParts<'static, f64, 7>; 3]" in rust
    # The files' features, vehicle and gains: the paper's.
    assert "uam_core::estimation::Feature::AxisCommand," in rust
    assert f".mass = {float(320).hex()}" in header


def test_values_are_exact(models: list[GaussianProcess], tmp_path: Path) -> None:
    header, rust = export_compensator(models, tmp_path)
    alpha = core_parts(models[0])["alpha"]
    assert ", ".join(float(v).hex() for v in alpha) in header.read_text()
    assert ", ".join(repr(float(v)) for v in alpha) in rust.read_text()
    # The parts rebuild the same core model (from_parts).
    rebuilt = _core.core_gp_from_parts("float64", core_parts(models[0]))
    x = np.linspace(-1, 1, 7)
    assert rebuilt.mean_and_variance(x) == models[0].to_core().mean_and_variance(x)


def test_a_model_files_data_hash_is_its_one_model_export_hash(models: list[GaussianProcess], tmp_path: Path) -> None:
    """The file's data_sha256 is the export layout over its one model (f64), and the
    posterior's parts (any size) are the core model's, bit for bit."""
    for m in models:
        st = m._state()
        wide, core = posterior_parts(st.posterior), core_parts(m)
        for key in core:
            assert np.asarray(wide[key]).tobytes() == np.asarray(core[key]).tobytes() or wide[key] == core[key], key
        assert m.data_sha256_ == data_hash([core], [0, 1, 2, 3, 4, 5, 12])


def test_bad_input(models: list[GaussianProcess], tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="three models"):
        export_compensator(models[:2], tmp_path)
    with pytest.raises(ParameterError, match="dtype must be 'float64' or 'float32'"):
        export_compensator(models, tmp_path, dtype="float16")
    X = models[0].X_train_
    bare = GaussianProcess(optimize=False).fit(X, X[:, 0])
    with pytest.raises(ParameterError, match=r"the q model has no training context"):
        export_compensator([models[0], bare, models[2]], tmp_path)
    with pytest.raises(ParameterError, match="must be a model file or a fitted uamgpr.GaussianProcess"):
        export_compensator([models[0], models[1], models[2].to_core()], tmp_path)
    assert not (tmp_path / "uamgpr_model.h").exists()


@pytest.mark.parametrize(
    ("field", "other", "message"),
    [
        ("features", ("u", "v", "w", "phi", "theta", "psi", "rate"), r"different features \(u, v, w, phi, theta, psi, rate vs "),
        ("vehicle", uamgpr.VehicleParams(mass=330.0), r"different vehicle \(mass=330.0, .* vs mass=320.0, "),
        ("gains", uamgpr.AutopilotGains(tau_inner=[0.2, 0.1, 0.1]), r"different gains \(tau_outer=\[0.5, 0.5, 0.5\], tau_inner=\[0.2, "),
    ],
)
def test_files_that_disagree_are_refused_naming_them(
    models: list[GaussianProcess], tmp_path: Path, field: str, other: object, message: str
) -> None:
    base = context(7)
    changed = dataclasses.replace(base, **{field: other})
    X, y = models[2].X_train_, models[2].y_train_
    odd = GaussianProcess(n_restarts=0, seed=2).fit(X, y, context=changed)
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", [models[0], models[1], odd])]
    with pytest.raises(ParameterError, match=rf"{re.escape(paths[2])} \(r\) and {re.escape(paths[0])} \(p\) were trained for {message}"):
        export_compensator(paths, tmp_path / "out")
    assert main(["export", *paths, "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_models_given_in_the_wrong_order_are_refused(tmp_path: Path) -> None:
    """A model records the axis it was trained for (paper_dataset's datasets do), so
    swapped files cannot give the roll-rate model to the pitch axis unnoticed."""
    paths = [str(ROOT / "tests" / "data" / f"compensator_{axis}.json") for axis in "qpr"]
    with pytest.raises(ParameterError, match=r"compensator_q.json \(p\) was trained for the pitch axis, not roll \(p\): give the p, q and r"):
        export_compensator(paths, tmp_path / "out")
    assert main(["export", *paths, "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()
    in_order = [str(ROOT / "tests" / "data" / f"compensator_{axis}.json") for axis in "pqr"]
    assert [GaussianProcess.load(p).context_.axis for p in in_order] == ["roll", "pitch", "yaw"]
    export_compensator(in_order, tmp_path / "ok")


def test_the_features_option_is_gone(models: list[GaussianProcess], tmp_path: Path) -> None:
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", models)]
    assert main(["export", *paths, "--out", str(tmp_path / "o"), "--features", "u"]) == 2
    assert not (tmp_path / "o").exists()


def _c_array(header: str, name: str) -> tuple[str, list[str]]:
    """The C type and the initialiser values of ``static const T name[N] = {...};``."""
    m = re.search(rf"static const (\w+) {name}\[(\d+)\] = \{{([^}}]*)\}};", header)
    assert m is not None, name
    values = [v.strip() for v in m.group(3).split(",")]
    assert len(values) == int(m.group(2))
    return m.group(1), values


def test_f32_header_holds_the_f32_rounding_of_the_model(models: list[GaussianProcess], tmp_path: Path) -> None:
    header = export_compensator(models, tmp_path, dtype="float32")[0].read_text()
    assert "static const UamgprConfigF32 uamgpr_model_config" in header
    assert "double" not in header
    for axis, m in zip("pqr", models):
        wide = core_parts(m, "float64")
        for key in ("alpha", "cholesky_factor", "input_offset", "input_scale", "length_scales"):
            ctype, values = _c_array(header, f"uamgpr_model_{axis}_{key}")
            assert ctype == "float" and all(v.endswith("f") for v in values)
            got = np.array([float.fromhex(v[:-1]) for v in values])
            # numpy's round-to-nearest f32 of the f64 model: exact hex floats of it.
            want = np.asarray(wide[key], dtype=np.float64).ravel().astype(np.float32).astype(np.float64)
            assert got.tobytes() == want.tobytes(), (axis, key)
        _, inputs = _c_array(header, f"uamgpr_model_{axis}_inputs")
        want = np.asarray(wide["inputs"]).ravel().astype(np.float32)
        assert np.array([float.fromhex(v[:-1]) for v in inputs], dtype=np.float32).tobytes() == want.tobytes()


def test_f32_hash_is_over_f32_little_endian_bytes(models: list[GaussianProcess], tmp_path: Path) -> None:
    codes = [0, 1, 2, 3, 4, 5, 12]
    header, rust = export_compensator(models, tmp_path, dtype="float32")
    # From scratch, with numpy's byte conversion: the layout of the module docs.
    h = hashlib.sha256()
    for m in models:
        p = core_parts(m, "float64")
        n, d = len(p["alpha"]), len(p["input_offset"])
        h.update(np.array([n, d, 1], dtype="<u4").tobytes())
        for key in ("inputs", "cholesky_factor", "alpha", "length_scales", "input_offset", "input_scale"):
            h.update(np.asarray(p[key], dtype=np.float64).ravel().astype("<f4").tobytes())
        scalars = [p[k] for k in ("signal_variance", "noise_variance", "jitter", "output_offset", "output_scale")]
        h.update(np.asarray(scalars).astype("<f4").tobytes())
    h.update(np.array(codes, dtype="<u4").tobytes())
    assert f'#define UAMGPR_MODEL_SHA256 "{h.hexdigest()}"' in header.read_text()
    assert f'pub const SHA256: &str = "{h.hexdigest()}";' in rust.read_text()
    assert data_hash([core_parts(m, "float32") for m in models], codes, "float32") == h.hexdigest()
    assert h.hexdigest() != data_hash([core_parts(m) for m in models], codes)


def test_cli_dtype_f32(models: list[GaussianProcess], tmp_path: Path) -> None:
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", models)]
    assert main(["export", *paths, "--out", str(tmp_path / "out"), "--dtype", "f32"]) == 0
    header = (tmp_path / "out" / "uamgpr_model.h").read_text()
    assert "static const float uamgpr_model_p_alpha" in header
    assert "pub const MODELS: [ModelParts<'static, f32, 7>; 3]" in (tmp_path / "out" / "uamgpr_model.rs").read_text()
    assert main(["export", *paths, "--out", str(tmp_path / "o2"), "--dtype", "f16"]) == 2


def test_an_old_model_file_is_refused_with_the_way_to_upgrade_it(
    models: list[GaussianProcess], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = Path(__file__).parent / "data" / "model_v1.json"
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pq", models)] + [str(data)]
    assert main(["export", *paths, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "model_v1.json: model file version 1 records no feature names" in err and "uamgpr upgrade-model" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_the_cores_hash_is_the_documented_layout(models: list[GaussianProcess], dtype: str) -> None:
    """The package hashes through the core (``_core.data_sha256``); an independent
    ``hashlib``/``struct`` implementation of the documented layout agrees, on these models
    and on the checked-in compensator files, for any feature codes."""
    from reference_hash import reference_data_hash

    checked_in = [GaussianProcess.load(ROOT / "tests" / "data" / f"compensator_{a}.json") for a in "pqr"]
    for group in (models, checked_in):
        parts = [core_parts(m, dtype) for m in group]
        for codes in ([0, 1, 2, 3, 4, 5, 12], [17, 3, 9, 0, 1, 2, 4]):
            assert data_hash(parts, codes, dtype) == reference_data_hash(parts, codes, dtype)
    # The files record the float64 hash of their own data.
    for m in checked_in:
        assert m.data_sha256_ == reference_data_hash([core_parts(m)], [0, 1, 2, 3, 4, 5, 12])
