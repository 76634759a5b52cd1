"""Export a trained compensator (three axis GPs and their features) for a flight computer.

:func:`export_compensator` writes, into one directory,

* ``uamgpr_model.h``: the same data as ``static const`` C arrays and a ``static const
  UamgprConfig uamgpr_model_config`` for :c:func:`uamgpr_init` of the C ABI
  (``crates/uam-ffi/include/uamgpr.h``), values as C99 hexadecimal floats (exact), the
  SHA-256 as the config's 32 ``sha256`` bytes, which init recomputes;
* ``uamgpr_model.rs``: a Rust module of ``const`` data (one ``uam_core::gp::ModelParts``
  per axis, ``MODELS``, ``FEATURES``, ``VEHICLE``, ``GAINS``) that a ``#![no_std]`` crate
  includes with ``include!`` (it names ``uam_core`` and ``nalgebra``, which the crate then
  depends on); values as shortest round-trip decimals (exact).

``dtype`` is ``"float64"`` (``double`` arrays, a ``UamgprConfig``; ``f64`` Rust data) or
``"float32"`` (``float`` arrays and ``f``-suffixed hex floats, a ``UamgprConfigF32`` whose
fields have the same names and ``float`` where ``UamgprConfig`` has ``double``, for the C
ABI's f32 entry points; ``f32`` Rust data).

The values are those of the core model (``uamgpr._core.CoreGaussianProcess`` of that
dtype, after the core's ``from_parts`` validation: for float32 the float64 model rounded
to f32 by the core, ``GaussianProcess.to_core("float32")``), so a flight computer loading
them with ``from_parts`` holds the same model bit for bit. Both files carry the same
SHA-256 over the exported data (:func:`data_hash`), which firmware can recompute from the
arrays: for each axis p, q, r in turn, n, dim and kernel (0 isotropic, 1 ARD) as
little-endian uint32, then the inputs (n × dim, row-major), the factor (n × n,
row-major), α (n), the length scales, input offsets and input scales (dim each) and σ_f²,
σ_n², jitter, output offset and output scale, all as little-endian IEEE-754 numbers of
the exported type (8-byte doubles for float64, 4-byte floats for float32); then the
feature codes as little-endian uint32.
"""

from __future__ import annotations

import hashlib
import os
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._io import atomic_write
from .errors import ParameterError
from .simulation import vehicle_json

__all__ = [
    "DTYPES", "FEATURE_VARIANTS", "HEADER_NAME", "RUST_NAME", "core_parts", "data_hash", "export_compensator",
    "posterior_parts",
]  # fmt: skip

#: File names written by :func:`export_compensator`.
HEADER_NAME = "uamgpr_model.h"
RUST_NAME = "uamgpr_model.rs"

#: ``uam_core::estimator::Feature`` variants in the order of ``Feature::ALL``: a feature's
#: code in the C ABI is its index here.
FEATURE_VARIANTS: tuple[tuple[str, str], ...] = (
    ("u", "VelocityU"), ("v", "VelocityV"), ("w", "VelocityW"), ("phi", "Roll"), ("theta", "Pitch"),
    ("psi", "Yaw"), ("p", "RateP"), ("q", "RateQ"), ("r", "RateR"), ("phi_c", "RollCommand"),
    ("theta_c", "PitchCommand"), ("psi_c", "YawCommand"), ("command", "AxisCommand"), ("rate", "AxisRate"),
    ("moment_l", "MomentRoll"), ("moment_m", "MomentPitch"), ("moment_n", "MomentYaw"), ("moment", "AxisMoment"),
)  # fmt: skip
_CODES = {name: i for i, (name, _) in enumerate(FEATURE_VARIANTS)}
_AXES = ("p", "q", "r")
#: Capacity of the C ABI's models (``UAMGPR_MAX_POINTS``, ``UAMGPR_MAX_INPUTS``).
MAX_POINTS = 64
MAX_INPUTS = 8


#: The exported scalar types: Python name, C type, Rust type, ``struct`` format.
DTYPES = {"float64": ("double", "f64", "d"), "float32": ("float", "f32", "f")}


def _dtype(dtype: object) -> str:
    if not isinstance(dtype, str) or dtype not in DTYPES:
        raise ParameterError(f"dtype must be 'float64' or 'float32', got {dtype!r}")
    return dtype


def core_parts(model: Any, dtype: str = "float64") -> dict[str, Any]:
    """The parts of a core model (``CoreGaussianProcess`` of ``dtype``, or a fitted
    :class:`uamgpr.gp.GaussianProcess`, converted to ``dtype`` by the core first) as plain
    data (float32 values widened to Python floats, exactly)."""
    dtype = _dtype(dtype)
    if not isinstance(model, _core.CoreGaussianProcess):
        model = model.to_core(dtype)
    _, (got, parts) = model.__reduce__()
    if got != dtype:
        raise ParameterError(f"models must be {dtype} core models, got a {got} one")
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
    (``parts`` as :func:`core_parts` gives them for that dtype)."""
    fmt = DTYPES[_dtype(dtype)][2]
    h = hashlib.sha256()

    def doubles(values: Sequence[float]) -> None:
        h.update(struct.pack(f"<{len(values)}{fmt}", *values))

    for p in parts:
        h.update(struct.pack("<3I", p["n"], p["dim"], 1 if p["kernel"] == "ard" else 0))
        doubles([v for row in p["inputs"] for v in row])
        doubles(p["cholesky_factor"])
        doubles(p["alpha"])
        doubles(p["length_scales"])
        doubles(p["input_offset"])
        doubles(p["input_scale"])
        doubles([p[k] for k in ("signal_variance", "noise_variance", "jitter", "output_offset", "output_scale")])
    h.update(struct.pack(f"<{len(codes)}I", *codes))
    return h.hexdigest()


def _c(values: Sequence[float], dtype: str = "float64") -> str:
    """C99 hexadecimal floats (exact); ``f``-suffixed for float32 (the values are f32)."""
    suffix = "f" if dtype == "float32" else ""
    return ", ".join(float(v).hex() + suffix for v in values)


def _c1(value: float, dtype: str) -> str:
    return _c([value], dtype)


def _rs(values: Sequence[float]) -> str:
    """Shortest round-trip decimals of the doubles: exact for f64, and for f32 values
    (a decimal within half a double ulp of an f32 value rounds to it as an f32 literal)."""
    return ", ".join(repr(float(v)) for v in values)


def _rounded(values: Sequence[float], dtype: str) -> list[float]:
    """The values in ``dtype`` (float32: rounded to nearest f32, as the core's conversion)."""
    if dtype == "float32":
        return [float(v) for v in np.asarray(values, dtype=np.float64).astype(np.float32)]
    return [float(v) for v in values]


def _header(parts: list[dict[str, Any]], codes: list[int], digest: str, settings: dict[str, Any], dtype: str) -> str:
    ctype = DTYPES[dtype][0]
    suffix = "F32" if dtype == "float32" else ""

    def c(values: Sequence[float]) -> str:
        return _c(_rounded(values, dtype), dtype)

    out = [
        f"/* Generated by `uamgpr export`: do not edit. A trained compensator for uamgpr_init{suffix.lower()}()",
        "   (include uamgpr.h first). */",
        "#ifndef UAMGPR_MODEL_H",
        "#define UAMGPR_MODEL_H",
        '#include "uamgpr.h"',
        "",
        f'#define UAMGPR_MODEL_SHA256 "{digest}"',
        f"#define UAMGPR_MODEL_NUM_FEATURES {len(codes)}",
        "",
    ]
    if dtype == "float32":
        # Not in the float64 header, which stays as it was.
        out[0] = "/* Generated by `uamgpr export --dtype f32`: do not edit. A trained compensator (float) for the"
        out[1] = "   C ABI's f32 entry points (include uamgpr.h first). */"
        out.insert(-1, "#define UAMGPR_MODEL_FLOAT32 1")
    for axis, p in zip(_AXES, parts):
        ell = p["length_scales"]
        out += [
            f"static const {ctype} uamgpr_model_{axis}_inputs[{p['n'] * p['dim']}] = {{"
            f"{c([v for row in p['inputs'] for v in row])}}};",
            f"static const {ctype} uamgpr_model_{axis}_cholesky_factor[{p['n'] ** 2}] = {{{c(p['cholesky_factor'])}}};",
            f"static const {ctype} uamgpr_model_{axis}_alpha[{p['n']}] = {{{c(p['alpha'])}}};",
            f"static const {ctype} uamgpr_model_{axis}_length_scales[{p['dim']}] = {{{c(ell)}}};",
            f"static const {ctype} uamgpr_model_{axis}_input_offset[{p['dim']}] = {{{c(p['input_offset'])}}};",
            f"static const {ctype} uamgpr_model_{axis}_input_scale[{p['dim']}] = {{{c(p['input_scale'])}}};",
            "",
        ]
    features = ", ".join(str(c) for c in codes)
    vehicle = ", ".join(
        f".{k} = {{{c(v)}}}" if isinstance(v, list) else f".{k} = {c([v])}"
        for k, v in vehicle_json(settings["vehicle"]).items()
    )
    gains = settings["gains"]
    out += [
        f"static const UamgprConfig{suffix} uamgpr_model_config = {{",
        "    .abi_version = UAMGPR_ABI_VERSION,",
        f"    .num_features = {len(codes)},",
        f"    .features = {{{features}}},",
        f"    .with_variance = {1 if settings['with_variance'] else 0},",
        f"    .allocation = {settings['allocation']},",
        f"    .feature_actuator_time_constant = {c([settings['actuator_time_constant']])},",
        f"    .vehicle = {{{vehicle}}},",
        f"    .gains = {{.tau_outer = {{{c(gains.tau_outer)}}}, .tau_inner = {{{c(gains.tau_inner)}}}}},",
        "    .models = {",
    ]
    for axis, p in zip(_AXES, parts):
        a = f"uamgpr_model_{axis}_"
        out.append(
            f"        {{.n = {p['n']}, .dim = {p['dim']}, .kernel = {1 if p['kernel'] == 'ard' else 0}, "
            f".inputs = {a}inputs, .cholesky_factor = {a}cholesky_factor, .alpha = {a}alpha, "
            f".length_scales = {a}length_scales, .input_offset = {a}input_offset, .input_scale = {a}input_scale, "
            f".signal_variance = {c([p['signal_variance']])}, "
            f".noise_variance = {c([p['noise_variance']])}, .jitter = {c([p['jitter']])}, "
            f".output_offset = {c([p['output_offset']])}, .output_scale = {c([p['output_scale']])}}},"
        )
    sha = ", ".join(f"0x{digest[i:i + 2]}" for i in range(0, 64, 2))
    out += ["    },", f"    .sha256 = {{{sha}}},", "};", "", "#endif /* UAMGPR_MODEL_H */", ""]
    return "\n".join(out)


def _vec(values: Sequence[float]) -> str:
    return f"::nalgebra::Matrix::from_array_storage(::nalgebra::ArrayStorage([[{_rs(values)}]]))"


def _rust(parts: list[dict[str, Any]], codes: list[int], digest: str, settings: dict[str, Any], dtype: str) -> str:
    d = parts[0]["dim"]
    t = DTYPES[dtype][1]

    def rs(values: Sequence[float]) -> str:
        return _rs(_rounded(values, dtype))

    def one(value: float) -> str:
        return rs([value])

    def vec(values: Sequence[float]) -> str:
        return _vec(_rounded(values, dtype))

    out = [
        "// Generated by `uamgpr export`: do not edit. Include it in a `#![no_std]` crate that",
        "// depends on uam_core and nalgebra: `include!(\"uamgpr_model.rs\");`, then",
        f"// `uam_core::integrity::load_compensator::<{t}, CAP, INPUTS>(&MODELS, &FEATURES, SHA256)` at start-up.",
        "#[allow(dead_code, clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]",
        "pub mod uamgpr_model {",
        "    use uam_core::gp::{Hyperparameters, Kernel, ModelParts, Normalisation};",
        "",
        "    /// SHA-256 of the exported data (see `uamgpr.export`).",
        f'    pub const SHA256: &str = "{digest}";',
        "    /// Number of model inputs.",
        f"    pub const INPUTS: usize = {d};",
        "    /// The model inputs, one per `ModelParts` input.",
        f"    pub const FEATURES: [uam_core::estimator::Feature; {d}] = [",
    ]
    out += [f"        uam_core::estimator::Feature::{FEATURE_VARIANTS[c][1]}," for c in codes]
    out += [
        "    ];",
        "    /// With the posterior variance.",
        f"    pub const WITH_VARIANCE: bool = {'true' if settings['with_variance'] else 'false'};",
        "    /// Rotor lag of the moment features (s).",
        f"    pub const FEATURE_ACTUATOR_TIME_CONSTANT: {t} = {one(settings['actuator_time_constant'])};",
    ]
    for axis, p in zip(("P", "Q", "R"), parts):
        n = p["n"]
        rows = ", ".join(f"[{rs(row)}]" for row in p["inputs"])
        if p["kernel"] == "ard":
            kernel = f"Kernel::Ard {{ length_scales: {vec(p['length_scales'])} }}"
        else:
            kernel = f"Kernel::Isotropic {{ length_scale: {one(p['length_scales'][0])} }}"
        out += [
            f"    const {axis}_INPUTS: [[{t}; {d}]; {n}] = [{rows}];",
            f"    const {axis}_CHOLESKY_FACTOR: [{t}; {n * n}] = [{rs(p['cholesky_factor'])}];",
            f"    const {axis}_ALPHA: [{t}; {n}] = [{rs(p['alpha'])}];",
            f"    /// The {axis.lower()}-axis model.",
            f"    pub const MODEL_{axis}: ModelParts<'static, {t}, {d}> = ModelParts {{",
            f"        dim: {d},",
            f"        inputs: &{axis}_INPUTS,",
            f"        cholesky_factor: &{axis}_CHOLESKY_FACTOR,",
            f"        alpha: &{axis}_ALPHA,",
            f"        hyperparameters: Hyperparameters {{ kernel: {kernel}, "
            f"signal_variance: {one(p['signal_variance'])}, noise_variance: {one(p['noise_variance'])} }},",
            f"        normalisation: Normalisation {{ input_offset: {vec(p['input_offset'])}, "
            f"input_scale: {vec(p['input_scale'])}, output_offset: {one(p['output_offset'])}, "
            f"output_scale: {one(p['output_scale'])} }},",
            f"        jitter: {one(p['jitter'])},",
            "    };",
        ]
    fields = []
    for k, v in vehicle_json(settings["vehicle"]).items():
        if k == "inertia":
            fields.append(f"{k}: {vec(v)}")
        elif k == "arm":
            fields.append(f"{k}: [{rs(v)}]")
        else:
            fields.append(f"{k}: {one(v)}")
    gains = settings["gains"]
    out += [
        "    /// The p, q and r axis models.",
        f"    pub const MODELS: [ModelParts<'static, {t}, {d}>; 3] = [MODEL_P, MODEL_Q, MODEL_R];",
        "    /// The vehicle the models were trained for (the controller's model).",
        f"    pub const VEHICLE: uam_core::VehicleParams<{t}> = uam_core::VehicleParams {{ {', '.join(fields)} }};",
        "    /// The autopilot gains.",
        f"    pub const GAINS: uam_core::AutopilotGains<{t}> = uam_core::AutopilotGains {{ "
        f"tau_outer: {vec(gains.tau_outer)}, tau_inner: {vec(gains.tau_inner)} }};",
        "}",
        "",
    ]
    return "\n".join(out)


def _loaded(models: Sequence[Any]) -> list[tuple[str, Any]]:
    """(name, model) of three model files (paths, loaded) or fitted GaussianProcess models."""
    from .gp import GaussianProcess

    if isinstance(models, (str, bytes)) or len(models) != 3:
        raise ParameterError(f"models must be three models, for the p, q and r axes, got {len(models)}")
    out = []
    for axis, m in zip(_AXES, models):
        if isinstance(m, (str, os.PathLike)):
            out.append((f"{os.fspath(m)} ({axis})", GaussianProcess.load(m)))
        elif isinstance(m, GaussianProcess):
            out.append((f"the {axis} model", m))
        else:
            raise ParameterError(
                f"models: the {axis} model must be a model file or a fitted uamgpr.GaussianProcess, "
                f"got {type(m).__name__}"
            )
    return out


def _common_context(named: list[tuple[str, Any]]) -> Any:
    """The training context the three models share (ParameterError naming the models and
    the field where they differ)."""
    contexts = []
    for name, m in named:
        if m.context_ is None:
            raise ParameterError(
                f"{name} has no training context (feature names, vehicle, gains): fit(X, y, context=...) records it"
            )
        contexts.append((name, m.context_))
    for (name, c), slot, rate in zip(contexts, ("roll", "pitch", "yaw"), "pqr"):
        if c.axis is not None and c.axis != slot:
            raise ParameterError(
                f"{name} was trained for the {c.axis} axis, not {slot} ({rate}): give the p, q and r "
                "(roll, pitch, yaw) models in that order"
            )
    first_name, first = contexts[0]
    for name, c in contexts[1:]:
        for field in ("features", "vehicle", "gains"):
            if getattr(c, field) != getattr(first, field):
                raise ParameterError(
                    f"{name} and {first_name} were trained for different {field} "
                    f"({_describe_field(c, field)} vs {_describe_field(first, field)}): "
                    "a compensator's three models share their features, vehicle and gains"
                )
    return first


def _describe_field(context: Any, field: str) -> str:
    if field == "features":
        return ", ".join(context.features)
    data = context.to_json()[field]
    return ", ".join(f"{k}={v}" for k, v in data.items())


def export_compensator(
    models: Sequence[Any],
    out_dir: str | Path,
    *,
    dtype: str = "float64",
    allocation: str = "saturation_aware",
    with_variance: bool = True,
    actuator_time_constant: float = 0.0,
) -> tuple[Path, Path]:
    """Write :data:`HEADER_NAME` and :data:`RUST_NAME` for three models (p, q, r; model
    files of format version 3, or fitted :class:`uamgpr.gp.GaussianProcess` models with
    a training context), with ``dtype`` ``"float64"`` or ``"float32"`` data (module
    docs). The features, vehicle and gains come from the models' training context, which
    the three must share. Returns the two paths."""
    dtype = _dtype(dtype)
    if allocation not in ("pseudo_inverse", "saturation_aware"):
        raise ParameterError(f"allocation must be 'pseudo_inverse' or 'saturation_aware', got {allocation!r}")
    named = _loaded(models)
    context = _common_context(named)
    parts = [core_parts(m, dtype) for _, m in named]
    for (name, _), p in zip(named, parts):
        if p["n"] > MAX_POINTS or p["dim"] > MAX_INPUTS:
            raise ParameterError(
                f"{name} has {p['n']} points of {p['dim']} inputs; the C ABI holds at most "
                f"{MAX_POINTS} points of {MAX_INPUTS} inputs"
            )
    codes = context.feature_codes
    settings = {
        "vehicle": context.vehicle,
        "gains": context.gains,
        "allocation": 0 if allocation == "pseudo_inverse" else 1,
        "with_variance": bool(with_variance),
        "actuator_time_constant": float(actuator_time_constant),
    }
    digest = data_hash(parts, codes, dtype)
    texts = ((HEADER_NAME, _header(parts, codes, digest, settings, dtype)),
             (RUST_NAME, _rust(parts, codes, digest, settings, dtype)))  # fmt: skip
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in texts:
        data = text.encode()

        def write(f: Any, data: bytes = data) -> None:
            f.write(data)

        written.append(atomic_write(out / name, write))
    return written[0], written[1]
