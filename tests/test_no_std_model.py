"""The no_std proof crate's exported model (tests/no_std_check): the checked-in model
files are version 3 with the paper's context, the checked-in Rust module, C header and
golden predictions are what ``uamgpr export`` and the core model give now (deterministic,
no training; ``python tests/no_std_check/regenerate.py`` rewrites them), and the golden
f32 means agree with a from-scratch numpy f64 prediction within a derived bound. The
crate's own ``cargo test`` (check.sh's no-std stage) then asserts that the crate predicts
the golden values bit for bit and refuses a corrupted model."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import numpy as np

import uamgpr
from uamgpr.data import DEFAULT_FEATURES
from uamgpr.export import HEADER_NAME, RUST_NAME, core_parts
from uamgpr.gp import GaussianProcess, TrainingContext

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("regenerate", ROOT / "tests" / "no_std_check" / "regenerate.py")
assert spec is not None and spec.loader is not None
regenerate = importlib.util.module_from_spec(spec)
spec.loader.exec_module(regenerate)


def test_model_files_are_version_3_of_the_paper_context() -> None:
    for axis, path in zip(("roll", "pitch", "yaw"), regenerate.MODEL_FILES):
        paper = TrainingContext(DEFAULT_FEATURES, uamgpr.VehicleParams(), uamgpr.AutopilotGains(), axis)
        gp = GaussianProcess.load(path)
        assert gp.context_ == paper and len(gp.X_train_) == 50


def test_checked_in_export_and_golden_values_are_current(tmp_path: Path) -> None:
    regenerate.regenerate(tmp_path / "model", tmp_path / "golden.rs")
    for name in (RUST_NAME, HEADER_NAME):
        assert (tmp_path / "model" / name).read_bytes() == (regenerate.MODEL_DIR / name).read_bytes(), name
    assert (tmp_path / "golden.rs").read_bytes() == regenerate.GOLDEN.read_bytes()
    assert "ModelParts<'static, f32, 7>" in (regenerate.MODEL_DIR / RUST_NAME).read_text()


def _golden(name: str) -> np.ndarray:
    m = re.search(rf"pub const {name}: [^=]+= (\[.*?\]);\n", regenerate.GOLDEN.read_text(), flags=re.S)
    assert m is not None, name
    values = [int(v, 16) for v in re.findall(r"0x[0-9a-f]{8}", m.group(1))]
    return np.array(values, dtype=np.uint32).view(np.float32)


def test_golden_means_agree_with_numpy_in_f64() -> None:
    """The f32 model's mean against eq. 50 in numpy, f64, on the f64 model: the f32
    rounding of the model data and of each operation, to first order, costs at most
    ε₃₂ (|offset| + Σ_i |w_i| e_i (4 s_i + 2 D + 10)) with s_i the scaled squared
    distance and e_i = exp(−s_i) (the query is the same f32 value in both)."""
    k = regenerate.QUERIES
    queries = _golden("GOLDEN_QUERIES").reshape(3, k, -1).astype(np.float64)
    means = _golden("GOLDEN_MEAN").reshape(3, k).astype(np.float64)
    variances = _golden("GOLDEN_VARIANCE").reshape(3, k).astype(np.float64)
    eps = float(np.finfo(np.float32).eps)
    for axis, path in enumerate(regenerate.MODEL_FILES):
        gp = GaussianProcess.load(path)
        p = core_parts(gp)
        Xn = np.array(p["inputs"])
        ell = np.array(p["length_scales"])
        d = Xn.shape[1]
        w = p["output_scale"] * p["signal_variance"] * np.array(p["alpha"])
        prior = p["signal_variance"] * p["output_scale"] ** 2
        for q, mean, var in zip(queries[axis], means[axis], variances[axis]):
            xn = (q - np.array(p["input_offset"])) / np.array(p["input_scale"])
            s = 0.5 * np.sum(((xn - Xn) / ell) ** 2, axis=1)
            e = np.exp(-s)
            want = p["output_offset"] + np.sum(w * e)
            bound = eps * (abs(p["output_offset"]) + np.sum(np.abs(w) * e * (4 * s + 2 * d + 10)))
            assert abs(mean - want) <= bound, (axis, mean, want, bound)
            assert 0.0 <= var <= prior * (1 + 1e-5)
