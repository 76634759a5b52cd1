"""The SHA-256 of a compensator as a flight computer holds it (``uam_core::compensator::integrity``'s
byte layout, computed by the core), and the parts of a core model as plain data: below both the model file
(:mod:`uamgpr.learn.gp` records a model's ``data_sha256``) and the firmware export
(:mod:`uamgpr.firmware.export` writes it into the C header and the Rust module).

The layout (:func:`data_hash`): for each axis p, q, r in turn, n, dim and kernel
(0 isotropic, 1 ARD) as little-endian uint32, then the inputs (n × dim, row-major), the
factor (n × n, row-major), α (n), the length scales, input offsets and input scales (dim
each) and σ_f², σ_n², jitter, output offset and output scale, all as little-endian
IEEE-754 numbers of the exported type (8-byte doubles for float64, 4-byte floats for
float32); then the feature codes (:func:`uamgpr.learn.features.feature_code`) as
little-endian uint32.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .. import _core
from ..errors import ParameterError

__all__ = ["DTYPES", "check_dtype", "core_parts", "data_hash", "posterior_parts"]

#: The exported scalar types: Python name, C type, Rust type, ``struct`` format.
DTYPES = {"float64": ("double", "f64", "d"), "float32": ("float", "f32", "f")}


def check_dtype(dtype: object) -> str:
    if not isinstance(dtype, str) or dtype not in DTYPES:
        raise ParameterError("dtype", f"must be 'float64' or 'float32', got {dtype!r}")
    return dtype


def core_parts(model: Any, dtype: str = "float64") -> dict[str, Any]:
    """The parts of a core model (``CoreGaussianProcess`` of ``dtype``, or a fitted
    :class:`uamgpr.learn.gp.GaussianProcess`, converted to ``dtype`` by the core first) as plain
    data (float32 values widened to Python floats, exactly)."""
    dtype = check_dtype(dtype)
    if not isinstance(model, _core.CoreGaussianProcess):
        model = model.to_core(dtype)
    _, (got, parts) = model.__reduce__()
    if got != dtype:
        raise ParameterError("models", f"must be {dtype} core models, got a {got} one")
    parts = dict(parts)
    parts["n"] = len(parts["alpha"])
    parts["dim"] = len(parts["input_offset"])
    return parts


def posterior_parts(posterior: _core.GpPosterior) -> dict[str, Any]:
    """The parts of a fitted posterior (any size) as :func:`core_parts` gives them for
    float64: the core model copies them as they are."""
    return {
        "kernel": posterior.kernel,
        "n": posterior.n,
        "dim": posterior.d,
        "inputs": posterior.inputs.tolist(),
        "cholesky_factor": posterior.cholesky_factor.ravel().tolist(),
        "alpha": posterior.alpha.tolist(),
        "length_scales": posterior.length_scales.tolist(),
        "input_offset": posterior.input_offset.tolist(),
        "input_scale": posterior.input_scale.tolist(),
        "signal_variance": posterior.signal_variance,
        "noise_variance": posterior.noise_variance,
        "jitter": posterior.jitter,
        "output_offset": posterior.output_offset,
        "output_scale": posterior.output_scale,
    }


def data_hash(parts: Sequence[dict[str, Any]], codes: Sequence[int], dtype: str = "float64") -> str:
    """SHA-256 (hex) of the exported data of ``dtype``, in the order of the module docs
    (``parts`` as :func:`core_parts` gives them for that dtype), computed by the core
    (``uam_core::compensator::CompensatorDigest``: the bytes firmware hashes at start-up)."""
    return _core.data_sha256(list(parts), list(codes), check_dtype(dtype))

