"""`uamgpr export` and uamgpr.export: the files, the hash, bad input."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import numpy as np
import pytest

from uamgpr import _core
from uamgpr.cli import main
from uamgpr.errors import ParameterError
from uamgpr.export import core_parts, data_hash, export_compensator
from uamgpr.gp import GaussianProcess


@pytest.fixture(scope="module")
def models() -> list[GaussianProcess]:
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 7))
    return [GaussianProcess(n_restarts=0, seed=k).fit(X, np.sin(X[:, k]) + 0.1 * k) for k in range(3)]


def test_cli_writes_both_files_from_model_files(models: list[GaussianProcess], tmp_path: Path) -> None:
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", models)]
    assert main(["export", *paths, "--out", str(tmp_path / "out")]) == 0
    header = (tmp_path / "out" / "uamgpr_model.h").read_text()
    rust = (tmp_path / "out" / "uamgpr_model.rs").read_text()
    digest = data_hash([core_parts(m) for m in models], [0, 1, 2, 3, 4, 5, 12])
    assert digest in header and digest in rust
    assert "static const UamgprConfig uamgpr_model_config" in header
    assert "pub const MODELS: [ModelParts<'static, f64, 7>; 3]" in rust


def test_values_are_exact(models: list[GaussianProcess], tmp_path: Path) -> None:
    header, rust = export_compensator(models, ["u", "v", "w", "phi", "theta", "psi", "command"], tmp_path)
    alpha = core_parts(models[0])["alpha"]
    assert ", ".join(float(v).hex() for v in alpha) in header.read_text()
    assert ", ".join(repr(float(v)) for v in alpha) in rust.read_text()
    # The parts rebuild the same core model (from_parts).
    rebuilt = _core.core_gp_from_parts("float64", core_parts(models[0]))
    x = np.linspace(-1, 1, 7)
    assert rebuilt.mean_and_variance(x) == models[0].to_core().mean_and_variance(x)


def test_bad_input(models: list[GaussianProcess], tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="unknown names"):
        export_compensator(models, ["u", "v", "w", "phi", "theta", "psi", "nope"], tmp_path)
    with pytest.raises(ParameterError, match="features names 3 inputs"):
        export_compensator(models, ["u", "v", "w"], tmp_path)
    with pytest.raises(ParameterError, match="three models"):
        export_compensator(models[:2], ["u"], tmp_path)
    paths = [str(m.save(tmp_path / f"{axis}.json")) for axis, m in zip("pqr", models)]
    assert main(["export", *paths, "--out", str(tmp_path / "o"), "--features", "u"]) == 2


def _c_array(header: str, name: str) -> tuple[str, list[str]]:
    """The C type and the initialiser values of ``static const T name[N] = {...};``."""
    m = re.search(rf"static const (\w+) {name}\[(\d+)\] = \{{([^}}]*)\}};", header)
    assert m is not None, name
    values = [v.strip() for v in m.group(3).split(",")]
    assert len(values) == int(m.group(2))
    return m.group(1), values


def test_f32_header_holds_the_f32_rounding_of_the_model(models: list[GaussianProcess], tmp_path: Path) -> None:
    features = ["u", "v", "w", "phi", "theta", "psi", "command"]
    header = export_compensator(models, features, tmp_path, dtype="float32")[0].read_text()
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
    header, rust = export_compensator(models, ["u", "v", "w", "phi", "theta", "psi", "command"], tmp_path,
                                      dtype="float32")  # fmt: skip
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
