"""`uamgpr export` and uamgpr.export: the files, the hash, bad input."""

from __future__ import annotations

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
