"""Gaussian-process regression of the disturbance (paper section 3.2, eqs. 43-51 with the
errata of the project's paper notes), scikit-learn style.

Model
    Zero-mean GP on standardised data: inputs and targets are shifted and scaled to zero
    mean and unit population standard deviation (a constant column keeps scale 1), then
    y = f(x) + ε with the squared-exponential kernel
    k(a, b) = σ_f² exp(−½ Σ_k (a_k − b_k)² / ℓ_k²) (``kernel="ard"``: one ℓ per input;
    ``kernel="isotropic"``: one ℓ, as eq. 43) and ε ~ N(0, σ_n² + noise_floor). All
    hyperparameters are in these normalised units.

Fitting
    Maximum of the log marginal likelihood (eq. 45 corrected) of the normalised targets
    over θ = [log σ_f², log ℓ…, log σ_n²] within bounds, with the analytic gradient, by
    the core's projected L-BFGS for box constraints (``uam_core::train::minimize_box``,
    in Rust, all runs in one call with the interpreter released, shared among two
    threads; the result does not depend on the threads): on the variables not
    held at a bound, an L-BFGS direction (memory 10), then a backtracking line search
    along the projected path with an Armijo condition (a rejected trial costs the
    likelihood only; the gradient reuses the accepted point's factorisation); it stops
    when the infinity norm of the projected gradient is ≤ 1e-6 or the relative decrease
    of a step is ≤ 1e-10 (scipy's ``gtol`` and ``ftol``, tighter than scipy's defaults,
    which scikit-learn uses), or after 1000 iterations. The first iteration goes to the projection of
    θ + ∇ (step 1) as scipy's L-BFGS-B does with bounded variables. There are
    ``2 n_restarts + 1`` runs; the best end point wins (the first on a tie), and every run
    is in :attr:`GaussianProcess.optimiser_runs_`:

    * run 0 starts from the initial hyperparameters (``signal_variance``,
      ``length_scale``, ``noise_variance``, clipped to the bounds), as scikit-learn's
      first run;
    * runs 1 … ``n_restarts`` start from plain log-uniform draws within the bounds, made
      as scikit-learn makes its ``n_restarts_optimizer`` draws
      (``numpy.random.RandomState(seed).uniform(low, high)``, one per restart): with
      ``seed`` equal to scikit-learn's ``random_state`` they start where scikit-learn's
      restarts start;
    * runs ``n_restarts`` + 1 … 2 ``n_restarts`` each start from the most likely (largest
      log marginal likelihood, evaluated without gradient) of 16 points drawn
      log-uniformly within the bounds by ``numpy.random.default_rng(seed)``; the first
      of them also considers a small data-driven grid: σ_f² = 1 (the variance of the
      standardised targets), one common ℓ ∈ {0.1, 0.3, 1, 3} (standardised inputs) and
      σ_n² ∈ {1e-6, 1e-4, 1e-2}.

    Why both kinds: the likelihood of the paper's nearly constant disturbance targets is
    strongly multimodal (several optima put length scales at their lower bound, which
    groups the points by training command), and which optimum a run reaches depends on
    its start. Screened starts usually land in better basins; plain draws explore the
    basins that screening passes over. On 234 fits of the paper's data (seeds 20-25 and
    30-49, three disturbance cases, three axes), screened starts alone ended below
    scikit-learn's likelihood (same restarts, by more than 1e-6) 6 times and plain draws
    alone 5 times; both together never did, there nor on 180 more fits (seeds 50-69,
    ``benches/fit_vs_sklearn.py``). That is a measurement, not a guarantee: from the same
    start this optimiser and scipy's L-BFGS-B can reach different local maxima. On 45
    held-out fits (seeds 100-104, never used for tuning, run in CI by
    ``tests/test_gp_sklearn.py``) two did end below scikit-learn's likelihood: by 5.0e-6
    (seed 102, no inertia error, roll) and by 2.91 (seed 104, +30 %, roll).
    The screening costs about 100 likelihood evaluations, in one call into the core
    shared among the same threads (about 1.5 ms at N = 50, D = 7). A
    run whose start cannot be factored (K_y singular even with jitter) is reported and
    skipped; when none can, :class:`uamgpr.errors.KernelMatrixError`.

Warnings (what is worth telling a user)
    A warning that fires on the intended use teaches users to ignore warnings, and the
    paper's disturbance is (nearly) constant, so most of its fitted hyperparameters end
    at a bound. The rule: a :class:`GPConvergenceWarning` only when the fitted model is
    worse than it should be because of a setting the user can change. That is:

    * ``signal_variance`` at its **upper** bound: the likelihood wanted a larger signal
      variance than the bounds allow, so the fit is bound-limited (its uncertainty and
      its extrapolation are wrong); widen ``signal_variance_bounds``;
    * the winning run stopped at the iteration or evaluation limit (not an optimum);
    * the posterior at the fitted θ needed diagonal jitter (K_y numerically singular:
      duplicated inputs with tiny noise), so the model is regularised beyond the noise
      floor; raise ``noise_floor`` or remove duplicates.

    Not warned about, because each is a finding about the data rather than a fault of
    the fit (they are listed in :attr:`GaussianProcess.bounds_reached_`, and
    ``uamgpr reproduce`` prints them as progress): a length scale at its upper bound
    (the target does not vary along that input: it does not matter); a length scale at
    its lower bound (neighbouring training points are uncorrelated along that input; the
    paper's data are held steps, and several optima group the points by hold); the
    signal variance at its lower bound or the noise variance at its upper bound (the
    targets are constant up to noise: the GP predicts their mean); the noise variance at
    its lower bound (noise-free targets, as from a simulation; the noise floor keeps the
    fit well-posed). A run whose line search stops at a point where no decrease can be
    resolved is not warned about either (it happens at optima of flat likelihoods).
    "At a bound" means within 1e-4 of it in log space.

Validation and limits
    Every argument is checked by type and range before any work, and a wrong one raises
    :class:`uamgpr.errors.ParameterError` naming it: numbers must be real (``bool``,
    ``complex``, ``str``, ``bytes`` and other objects are rejected, not converted);
    arrays must hold integers or floats (not complex, bool, strings or objects), of the
    documented shapes, finite. Limits against runaway settings:

    * ``n_restarts`` ≤ :data:`MAX_RESTARTS` (1000; each restart is two optimiser runs);
    * at most ``max_points`` training points (default :data:`DEFAULT_MAX_POINTS`, 5000:
      K_y is n × n doubles, 200 MB at 5000 per copy); raise it with ``max_points``;
    * inputs and targets of magnitude ≤ :data:`MAX_ABS_VALUE` (1e100): the core
      standardises with sums of squared deviations, which overflow near 1e154 (the
      scale would be infinite and the predictions garbage), and prediction variances
      are in output units squared; rescale larger data (1e100 is far beyond any
      physical quantity in SI units). Prediction inputs may be any finite number (far
      from the data the prediction is the prior);
    * hyperparameter bounds and ``noise_floor`` within [1e-100, 1e100] (normalised
      units, where 1 is the data's own scale; :data:`HYPERPARAMETER_RANGE`), so that
      K_y and the variances in output units stay finite;
    * ``seed`` is ``None`` or an integer in 0 … 2³² − 1 (numpy's ``RandomState``).

Jitter
    When K + (σ_n² + noise_floor) I is numerically singular (duplicated inputs with tiny
    noise), a diagonal jitter σ_f²·10⁻¹⁰, 10⁻⁹, … up to 10⁻² σ_f² is added; beyond that
    :class:`uamgpr.errors.KernelMatrixError` says what to change.

Prediction
    ``predict(X, return_std=True)`` returns the standard deviation of the *latent*
    function f (the disturbance itself) by default; ``include_noise=True`` adds the noise
    variance σ_n² + noise_floor (the spread of a new noisy measurement). scikit-learn's
    ``GaussianProcessRegressor`` with a ``WhiteKernel`` returns the latter.

Files
    :meth:`GaussianProcess.save` writes, atomically, format version 3: one header line of
    JSON, ``{"bytes": N, "format": "uamgpr.GaussianProcess", "sha256": …, "version": 3}``,
    then exactly N payload bytes (the payload's JSON with sorted keys and no spaces, and
    a final newline); the hash is over those N stored bytes. The payload holds the
    settings, the training data, the hyperparameters, the normalisation, the factor and α,
    and what a flight computer needs besides: ``context`` (:class:`TrainingContext`: the
    feature names, one per input, and the vehicle parameters and autopilot gains the
    training data were flown with; ``fit(X, y, context=...)`` records it) and
    ``data_sha256``, the SHA-256 of the model as the flight computer holds it, over
    little-endian numbers, not over the JSON's text: the layout of
    ``uam_core::integrity`` (and :mod:`uamgpr.export`) for this one model in float64 and
    its feature codes. Firmware recomputes it from exported data
    (``uam_core::integrity::compensator_digest``). :meth:`GaussianProcess.load`

    * opens only regular files (a directory, FIFO, device or socket is rejected at once,
      without blocking);
    * rejects a file larger than ``max_bytes`` (default :data:`DEFAULT_MAX_FILE_BYTES`,
      64 MiB) from its size, before reading;
    * reads the header (at most 4 KiB) and checks the format, version and announced
      size, then reads the payload and checks its hash *before* parsing it (a file that
      is not a model file is rejected after reading its first 4 KiB);
    * validates every setting exactly as the constructor does, every shape and number,
      refits the posterior from the stored data and hyperparameters and compares it with
      the stored factor and α, and recomputes ``data_sha256`` from the refitted model.

    Any problem is a :class:`uamgpr.errors.ModelFileError` that names the key. Files of
    versions 1 and 2 (earlier releases) record no feature names, vehicle or gains: ``load``
    refuses them with a :class:`ModelFileError` that says so and how to re-save them,
    :meth:`GaussianProcess.upgrade_file` (``uamgpr upgrade-model OLD --out NEW --features
    …``), which reads them with the same checks and writes version 3 atomically.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import numbers
import os
import reprlib
import stat
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Literal, NamedTuple, cast, overload

import numpy as np
import numpy.typing as npt

from . import _core
from ._io import atomic_write
from .errors import ModelFileError, ParameterError
from .export import FEATURE_VARIANTS, data_hash, posterior_parts
from .simulation import VEHICLE_FIELDS, gains_json, vehicle_json

__all__ = [
    "GaussianProcess",
    "GPConvergenceWarning",
    "TrainingContext",
    "OptimiserRun",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_RESTARTS",
    "DEFAULT_MAX_POINTS",
    "MAX_ABS_VALUE",
    "HYPERPARAMETER_RANGE",
    "DEFAULT_MAX_FILE_BYTES",
]

FloatArray = npt.NDArray[np.float64]
Bounds = tuple[float, float]

#: Name written in every model file.
FORMAT_NAME = "uamgpr.GaussianProcess"
#: Version of the model-file format this module writes and loads (1 and 2 are read only by
#: :meth:`GaussianProcess.upgrade_file`).
FORMAT_VERSION = 3
#: Most restarts a GaussianProcess accepts (each is two optimiser runs).
MAX_RESTARTS = 1000
#: Default largest number of training points (K_y is n × n doubles: 200 MB at 5000).
DEFAULT_MAX_POINTS = 5000
#: Largest magnitude of a training input or target (the core's standardisation squares
#: deviations from the mean, which overflows near 1e154, and prediction variances are in
#: output units squared).
MAX_ABS_VALUE = 1e100
#: Range of the hyperparameter bounds and of the noise floor (normalised units).
HYPERPARAMETER_RANGE = (1e-100, 1e100)
#: Default size limit of a model file read by :meth:`GaussianProcess.load` (bytes).
DEFAULT_MAX_FILE_BYTES = 64 * 2**20
#: Longest header line of a version-2 model file (bytes, with its newline).
_HEADER_MAX = 4096
#: Largest seed (numpy's ``RandomState`` takes 0 … 2³² − 1).
_SEED_MAX = 2**32 - 1
#: Relative tolerance between a stored factor/α and the refitted one on load.
_LOAD_RTOL = 1e-9
#: Distance (log space) to a bound below which a hyperparameter counts as at the bound.
_AT_BOUND = 1e-4
#: Log-uniform draws screened (by the log marginal likelihood alone) for each restart.
_SCREEN_DRAWS = 16
#: Optimiser tolerances: projected-gradient infinity norm and relative decrease (as
#: scipy's L-BFGS-B ``gtol`` and ``ftol``, tighter than its defaults), and iterations.
_GTOL = 1e-6
_FTOL = 1e-10
_MAX_ITERATIONS = 1000
#: Threads over which the core shares the runs (the results do not depend on it; two
#: fit three ARD axes of N = 50 about 1.5× faster than one on a two-core machine).
_THREADS = min(2, os.cpu_count() or 1)
#: Common length scales (standardised inputs) of the data-driven candidates.
_GRID_LENGTH_SCALES = (0.1, 0.3, 1.0, 3.0)
#: Noise variances (fractions of the standardised target variance) of the candidates.
_GRID_NOISE_VARIANCES = (1e-6, 1e-4, 1e-2)
_KERNELS = ("ard", "isotropic")


# ---------------------------------------------------------------------- validation
# Shared by the constructor, fit/predict and the model-file loader, so that a model file's
# settings are checked exactly as constructor arguments are. Each raises ParameterError
# with a message that starts with the argument's name.

_short = reprlib.Repr()
_short.maxstring = 40
_short.maxother = 40


def _describe(value: object) -> str:
    return f"{_short.repr(value)} ({type(value).__name__})"


def _is_real_scalar(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _real(
    name: str, value: object, *, minimum: float | None = None, strict: bool = False, maximum: float | None = None
) -> float:
    """A finite real number (int or float, not bool), ``> minimum`` when ``strict``
    else ``>= minimum``, and ``<= maximum``."""
    if not _is_real_scalar(value):
        raise ParameterError(f"{name} must be a real number, got {_describe(value)}")
    try:
        x = float(cast(float, value))
    except (OverflowError, ValueError):
        raise ParameterError(f"{name} is too large for a float, got {_describe(value)}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be finite, got {x!r}")
    if minimum is not None and (x <= minimum if strict else x < minimum):
        raise ParameterError(f"{name} must be {'>' if strict else '>='} {minimum:g}, got {x!r}")
    if maximum is not None and x > maximum:
        raise ParameterError(f"{name} must be <= {maximum:g}, got {x!r}")
    return x


def _integer(name: str, value: object, low: int, high: int) -> int:
    """An integer (Python or numpy, not bool) in ``low`` … ``high``."""
    if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} must be an integer, got {_describe(value)}")
    i = int(value)
    if not low <= i <= high:
        raise ParameterError(f"{name} must be in {low} … {high}, got {i}")
    return i


def _flag(name: str, value: object) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} must be True or False, got {_describe(value)}")
    return bool(value)


def _kernel(name: str, value: object) -> Literal["ard", "isotropic"]:
    if not isinstance(value, str) or value not in _KERNELS:
        raise ParameterError(f"{name} must be 'ard' or 'isotropic', got {_describe(value)}")
    return cast(Literal["ard", "isotropic"], value)


def _seed(name: str, value: object) -> int | None:
    return None if value is None else _integer(name, value, 0, _SEED_MAX)


def _bounds(name: str, value: object) -> Bounds:
    """A pair (low, high) of reals in :data:`HYPERPARAMETER_RANGE` with low <= high."""
    items: list[object] | None = None
    if isinstance(value, (tuple, list)):
        items = list(value)
    elif isinstance(value, np.ndarray) and value.ndim == 1:
        items = list(value)
    if items is None or len(items) != 2:
        raise ParameterError(f"{name} must be a pair (low, high) with 0 < low <= high, got {_describe(value)}")
    lo = _real(f"{name}[0]", items[0], minimum=0.0, strict=True)
    hi = _real(f"{name}[1]", items[1], minimum=0.0, strict=True)
    low, high = HYPERPARAMETER_RANGE
    for k, v in enumerate((lo, hi)):
        if not low <= v <= high:
            raise ParameterError(f"{name}[{k}] must be in [{low:g}, {high:g}] (normalised units), got {v!r}")
    if lo > hi:
        raise ParameterError(f"{name} must be (low, high) with low <= high, got ({lo!r}, {hi!r})")
    return lo, hi


def _position(shape: tuple[int, ...], flat: int) -> str:
    if len(shape) == 2:
        return f"row {flat // shape[1]}, column {flat % shape[1]}"
    if len(shape) == 1:
        return f"index {flat}"
    return "its value"


def _real_array(name: str, value: object, ndim: int, *, max_abs: float | None = None) -> FloatArray:
    """A float64 copy of ``value``: an array of ``ndim`` dimensions of integers or floats
    (not bool, complex, strings or objects), finite, and of magnitude ≤ ``max_abs``."""
    if isinstance(value, (str, bytes, bytearray, memoryview)):
        raise ParameterError(f"{name} must be an array of real numbers, got {type(value).__name__}")
    try:
        a = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as e:
        raise ParameterError(f"{name} must be an array of real numbers: {e}") from None
    if a.dtype.kind not in "iuf":
        what = {"c": "complex", "b": "bool", "O": "objects", "U": "strings", "S": "bytes"}.get(a.dtype.kind, str(a.dtype))
        raise ParameterError(f"{name} must be an array of real numbers (int or float), got {what} (dtype {a.dtype})")
    if a.ndim != ndim:
        want = "2-D (n, d)" if ndim == 2 else "1-D"
        raise ParameterError(f"{name} must be {want}, got shape {a.shape}")
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.array(a, dtype=np.float64, copy=True)
    finite = np.isfinite(out)
    if not finite.all():
        raise ParameterError(f"{name} is NaN or infinite at {_position(out.shape, int(np.argmin(finite)))}")
    if max_abs is not None and out.size:
        big = np.abs(out) > max_abs
        if big.any():
            k = int(np.argmax(big))
            raise ParameterError(
                f"{name} has a value of magnitude {abs(out.flat[k]):.3g} at {_position(out.shape, k)}, beyond "
                f"the supported {max_abs:g} (the normalisation squares deviations from the mean and would "
                "overflow); rescale the data"
            )
    return out


def _length_scale(name: str, value: object) -> float | FloatArray:
    if _is_real_scalar(value):
        return _real(name, value, minimum=0.0, strict=True)
    a = _real_array(name, value, 1)
    if a.size == 0:
        raise ParameterError(f"{name} must be a number or a non-empty 1-D array, got an empty array")
    if np.any(a <= 0):
        k = int(np.argmax(a <= 0))
        raise ParameterError(f"{name}[{k}] must be > 0, got {float(a[k])!r}")
    return a


class OptimiserRun(NamedTuple):
    """One run of the optimiser in :meth:`GaussianProcess.fit` (see the module docs)."""

    #: Starting θ (log space).
    start: FloatArray
    #: End θ.
    theta: FloatArray
    #: Log marginal likelihood at ``theta`` (−inf when K_y could not be factored at the
    #: start).
    log_marginal_likelihood: float
    #: Accepted steps.
    iterations: int
    #: Likelihood evaluations.
    evaluations: int
    #: Gradient evaluations: at the start and at accepted points (a rejected trial of the
    #: line search costs only the likelihood).
    gradient_evaluations: int
    #: Why it stopped (converged on the projected gradient or the relative decrease, or
    #: stopped at a limit or in the line search).
    termination: str


class GPConvergenceWarning(UserWarning):
    """The fitted model is worse than it should be because of a setting the user can
    change: the signal variance at its upper bound, an optimiser stopped at its limit, or
    jitter needed (see the module docs, "Warnings")."""


_FEATURE_NAMES = tuple(name for name, _ in FEATURE_VARIANTS)
#: The rate axes a model's context may name, in the order p, q, r.
_AXES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class TrainingContext:
    """What a model was trained for, recorded in its file (format version 3) and exported
    with it: ``features``, the input names, one per column of X (of
    :data:`uamgpr.data.FEATURES`, no repeats); ``vehicle`` and ``gains``, the controller's
    vehicle model and autopilot gains the training data were flown with
    (``uamgpr.data.paper_dataset`` gives them as ``dataset.roll.context``); ``axis``, the
    rate axis whose disturbance the model estimates (``"roll"``, ``"pitch"``, ``"yaw"``:
    p, q, r), or None for a model of no particular axis; export refuses a model given in
    another axis's slot."""

    features: tuple[str, ...]
    vehicle: _core.VehicleParams
    gains: _core.AutopilotGains
    axis: str | None = None

    def __post_init__(self) -> None:
        names = self.features
        if isinstance(names, str) or not isinstance(names, (tuple, list)) or not names:
            raise ParameterError(f"features must be a non-empty sequence of feature names, got {_describe(names)}")
        for k, f in enumerate(names):
            if not isinstance(f, str) or f not in _FEATURE_NAMES:
                raise ParameterError(f"features[{k}] must be one of {', '.join(_FEATURE_NAMES)}, got {_describe(f)}")
        if len(set(names)) != len(names):
            raise ParameterError(f"features must not repeat a name, got {list(names)}")
        object.__setattr__(self, "features", tuple(names))
        if not isinstance(self.vehicle, _core.VehicleParams):
            raise ParameterError(f"vehicle must be a uamgpr.VehicleParams, got {_describe(self.vehicle)}")
        if not isinstance(self.gains, _core.AutopilotGains):
            raise ParameterError(f"gains must be a uamgpr.AutopilotGains, got {_describe(self.gains)}")
        if self.axis is not None and self.axis not in _AXES:
            raise ParameterError(f"axis must be one of {', '.join(_AXES)} or None, got {_describe(self.axis)}")

    @property
    def feature_codes(self) -> list[int]:
        """The features' codes (index in ``uam_core::estimator::Feature::ALL``)."""
        return [_FEATURE_NAMES.index(f) for f in self.features]

    def to_json(self) -> dict[str, Any]:
        """The context as plain JSON data (the ``context`` of a model file)."""
        return {
            "features": list(self.features),
            "vehicle": vehicle_json(self.vehicle),
            "gains": gains_json(self.gains),
            "axis": self.axis,
        }

    @classmethod
    def from_json(cls, data: object) -> TrainingContext:
        """The context of :meth:`to_json`'s data; a bad key raises :class:`ModelFileError`
        naming it (``context.vehicle.mass``)."""
        if not isinstance(data, dict):
            raise ModelFileError(f"context must be a JSON object, got {_describe(data)}")
        _check_keys("context", data, {"features", "vehicle", "gains", "axis"})
        vehicle, gains = data["vehicle"], data["gains"]
        for key, value, fields in (("vehicle", vehicle, set(VEHICLE_FIELDS)), ("gains", gains, {"tau_outer", "tau_inner"})):
            if not isinstance(value, dict):
                raise ModelFileError(f"context.{key} must be a JSON object, got {_describe(value)}")
            _check_keys(f"context.{key}", value, fields)
        numbers: dict[str, dict[str, Any]] = {"vehicle": {}, "gains": {}}
        for part, values in (("vehicle", vehicle), ("gains", gains)):
            for k, x in values.items():
                try:
                    numbers[part][k] = _checked_number(f"context.{part}.{k}", x)
                except ParameterError as e:
                    raise ModelFileError(str(e)) from None
        try:
            v = _core.VehicleParams(**numbers["vehicle"])
        except ParameterError as e:
            raise ModelFileError(f"context.vehicle.{e}") from None
        try:
            g = _core.AutopilotGains(**numbers["gains"])
        except ParameterError as e:
            raise ModelFileError(f"context.gains.{e}") from None
        features = data["features"]
        if not isinstance(features, list):
            raise ModelFileError(f"context.features must be a list of names, got {_describe(features)}")
        try:
            return cls(tuple(features), v, g, data["axis"])
        except ParameterError as e:
            raise ModelFileError(f"context.{e}") from None


def _checked_number(name: str, value: object) -> Any:
    """A real number or a list of them, as JSON holds them (bool refused)."""
    if isinstance(value, list):
        return [_real(f"{name}[{k}]", x) for k, x in enumerate(value)]
    return _real(name, value)


@dataclass(frozen=True)
class _Fitted:
    trainer: _core.GpTrainer
    posterior: _core.GpPosterior
    theta: FloatArray
    X: FloatArray
    y: FloatArray
    runs: tuple[OptimiserRun, ...] = ()
    context: TrainingContext | None = None


class GaussianProcess:
    """Exact GP regression with a squared-exponential kernel (see the module docs).

    Parameters
    ----------
    kernel : "ard" (one length scale per input, default) or "isotropic" (eq. 43).
    n_restarts : restarts after the run from the initial values, as scikit-learn's
        ``n_restarts_optimizer``, 0 … :data:`MAX_RESTARTS`; each restart is two runs,
        from a plain log-uniform draw and from the most likely of 16 draws (module docs).
    signal_variance_bounds, length_scale_bounds, noise_variance_bounds : (low, high) for
        σ_f², every ℓ and σ_n² (normalised units), low <= high, both in [1e-100, 1e100].
    signal_variance, length_scale, noise_variance : initial values (> 0, clipped to the
        bounds); ``length_scale`` a number or one value per input.
    noise_floor : added to σ_n² on the diagonal (normalised units², 0 … 1e100, default 1e-6).
    seed : seed of the restarts' draws, ``None`` or 0 … 2³² − 1 (``RandomState(seed)``
        for the plain draws, as scikit-learn's ``random_state``; ``default_rng(seed)``
        for the screened ones).
    optimize : False keeps the initial hyperparameters (no fitting).
    max_points : largest training set :meth:`fit` accepts (default
        :data:`DEFAULT_MAX_POINTS`); K_y takes 8 n² bytes per copy.

    Every argument is validated here (module docs, "Validation and limits"); a wrong one
    raises :class:`uamgpr.errors.ParameterError` naming it.
    """

    def __init__(
        self,
        kernel: Literal["ard", "isotropic"] = "ard",
        *,
        n_restarts: int = 5,
        signal_variance_bounds: Bounds = (1e-3, 1e3),
        length_scale_bounds: Bounds = (1e-2, 1e3),
        noise_variance_bounds: Bounds = (1e-8, 1.0),
        signal_variance: float = 1.0,
        length_scale: float | npt.ArrayLike = 1.0,
        noise_variance: float = 1e-2,
        noise_floor: float = 1e-6,
        seed: int | None = 0,
        optimize: bool = True,
        max_points: int = DEFAULT_MAX_POINTS,
    ) -> None:
        self.kernel = _kernel("kernel", kernel)
        self.n_restarts = _integer("n_restarts", n_restarts, 0, MAX_RESTARTS)
        self.signal_variance_bounds = _bounds("signal_variance_bounds", signal_variance_bounds)
        self.length_scale_bounds = _bounds("length_scale_bounds", length_scale_bounds)
        self.noise_variance_bounds = _bounds("noise_variance_bounds", noise_variance_bounds)
        self.signal_variance = _real("signal_variance", signal_variance, minimum=0.0, strict=True)
        self.length_scale = _length_scale("length_scale", length_scale)
        self.noise_variance = _real("noise_variance", noise_variance, minimum=0.0, strict=True)
        self.noise_floor = _real("noise_floor", noise_floor, minimum=0.0, maximum=HYPERPARAMETER_RANGE[1])
        self.seed = _seed("seed", seed)
        self.optimize = _flag("optimize", optimize)
        self.max_points = _integer("max_points", max_points, 1, 2**31 - 1)
        self._fitted: _Fitted | None = None

    # ------------------------------------------------------------------ fitting

    def _theta_bounds(self, d: int) -> FloatArray:
        n_ell = d if self.kernel == "ard" else 1
        rows = [self.signal_variance_bounds] + [self.length_scale_bounds] * n_ell + [self.noise_variance_bounds]
        return np.log(np.array(rows, dtype=np.float64))

    def _initial_theta(self, d: int) -> FloatArray:
        n_ell = d if self.kernel == "ard" else 1
        ell = np.asarray(self.length_scale, dtype=np.float64).reshape(-1)
        if ell.size not in (1, n_ell):
            raise ParameterError(
                f"length_scale has {ell.size} values; the {self.kernel} kernel on {d} inputs needs 1"
                + (f" or {n_ell}" if n_ell != 1 else "")
            )
        ell = np.broadcast_to(ell, (n_ell,))
        values = np.concatenate([[self.signal_variance], ell, [self.noise_variance]])
        bounds = self._theta_bounds(d)
        return cast(FloatArray, np.clip(np.log(values), bounds[:, 0], bounds[:, 1]))

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike, *, context: TrainingContext | None = None) -> GaussianProcess:
        """Fit to inputs ``X`` (n, d) and targets ``y`` (n,), real and finite, of
        magnitude ≤ :data:`MAX_ABS_VALUE`, 1 ≤ n ≤ ``max_points``; returns ``self``.
        ``context`` (:class:`TrainingContext`, one feature name per column of X) is what
        the data were flown for; :meth:`save` needs it."""
        Xa = _real_array("X", X, 2, max_abs=MAX_ABS_VALUE)
        ya = _real_array("y", y, 1, max_abs=MAX_ABS_VALUE)
        n, d = Xa.shape
        if n < 1 or d < 1:
            raise ParameterError(f"X must have at least one row and one column, got shape {Xa.shape}")
        _check_context(context, d)
        if n > self.max_points:
            raise ParameterError(
                f"X has {n} rows, more than max_points = {self.max_points} (K_y would take "
                f"{8 * n * n / 2**20:.0f} MiB per copy); pass a larger max_points to allow it"
            )
        if ya.shape != (n,):
            raise ParameterError(f"y must have {n} elements (one per row of X), got {ya.size}")
        trainer = _core.GpTrainer(Xa, ya, kernel=self.kernel, noise_floor=self.noise_floor)
        theta0 = self._initial_theta(d)
        runs: tuple[OptimiserRun, ...] = ()
        if self.optimize:
            theta, runs = self._maximise(trainer, theta0)
        else:
            theta = theta0
        posterior = trainer.posterior(theta)
        self._fitted = _Fitted(trainer, posterior, theta, Xa, ya, runs, context)
        if self.optimize:
            self._warn_if_worse_than_it_should_be()
        return self

    def _grid(self, trainer: _core.GpTrainer) -> FloatArray:
        """Data-driven candidates (rows of θ, clipped to the bounds): σ_f² = 1 (the variance
        of the standardised targets), a common length scale of
        :data:`_GRID_LENGTH_SCALES` (standardised inputs) and a noise variance of
        :data:`_GRID_NOISE_VARIANCES` (fractions of the target variance)."""
        bounds = self._theta_bounds(trainer.d)
        n_ell = trainer.num_parameters - 2
        rows = [
            [0.0] + [math.log(ell)] * n_ell + [math.log(noise)]
            for ell in _GRID_LENGTH_SCALES
            for noise in _GRID_NOISE_VARIANCES
        ]
        return cast(FloatArray, np.clip(np.array(rows), bounds[:, 0], bounds[:, 1]))

    def _starts(self, trainer: _core.GpTrainer, theta0: FloatArray) -> list[FloatArray]:
        """Start 0 is ``theta0``; then one plain log-uniform draw per restart, in
        scikit-learn's order (``numpy.random.RandomState(seed).uniform`` over the bounds,
        one vector per restart); then, per restart, the most likely of
        :data:`_SCREEN_DRAWS` log-uniform draws by ``numpy.random.default_rng(seed)``
        (restart 1 also considers :meth:`_grid`). Candidates where K_y cannot be factored
        count as least likely."""
        bounds = self._theta_bounds(trainer.d)
        plain = np.random.RandomState(self.seed)
        starts = [theta0] + [plain.uniform(bounds[:, 0], bounds[:, 1]) for _ in range(self.n_restarts)]
        rng = np.random.default_rng(self.seed)
        draws = [rng.uniform(bounds[:, 0], bounds[:, 1], size=(_SCREEN_DRAWS, len(bounds))) for _ in range(self.n_restarts)]
        if draws:
            draws[0] = np.vstack([self._grid(trainer), draws[0]])
            scores = trainer.log_marginal_likelihoods(np.vstack(draws), threads=_THREADS)
            first = 0
            for candidates in draws:
                best = int(np.argmax(scores[first : first + len(candidates)]))
                starts.append(candidates[best].copy())
                first += len(candidates)
        return starts

    def _maximise(self, trainer: _core.GpTrainer, theta0: FloatArray) -> tuple[FloatArray, tuple[OptimiserRun, ...]]:
        """All starts of :meth:`_starts` optimised in one call into the core; the most
        likely end point and every run."""
        starts = np.array(self._starts(trainer, theta0))
        theta, _, runs = trainer.maximise(
            starts,
            self._theta_bounds(trainer.d),
            gtol=_GTOL,
            ftol=_FTOL,
            max_iterations=_MAX_ITERATIONS,
            threads=_THREADS,
        )
        return theta, tuple(
            OptimiserRun(start, *run) for start, run in zip(starts, runs)
        )

    def _parameter_names(self, d: int) -> list[str]:
        names = ["signal_variance"]
        names += [f"length_scale[{k}]" for k in range(d)] if self.kernel == "ard" else ["length_scale"]
        names.append("noise_variance")
        return names

    def _at_bounds(self, theta: FloatArray, d: int) -> tuple[tuple[str, str], ...]:
        bounds = self._theta_bounds(d)
        found = []
        for name, t, (lo, hi) in zip(self._parameter_names(d), theta, bounds):
            if t - lo < _AT_BOUND:
                found.append((name, "lower"))
            elif hi - t < _AT_BOUND:
                found.append((name, "upper"))
        return tuple(found)

    def _warn_if_worse_than_it_should_be(self) -> None:
        """The warnings of the module docs ("Warnings"): only where the fitted model is
        worse than it should be because of a setting the user can change."""
        st = self._state()
        d = st.X.shape[1]
        problems = []
        if ("signal_variance", "upper") in self._at_bounds(st.theta, d):
            problems.append(
                f"signal_variance = {math.exp(st.theta[0]):.3g} is at its upper bound: the fit is limited "
                "by signal_variance_bounds (widen them)"
            )
        if st.runs:
            best = max(st.runs, key=lambda r: r.log_marginal_likelihood)
            if best.termination.startswith("stopped: maximum"):
                problems.append(f"the optimiser did not converge ({best.termination})")
        if st.posterior.jitter > 0:
            problems.append(
                f"K_y needed a diagonal jitter of {st.posterior.jitter:.3g} at the fitted hyperparameters "
                "(numerically singular: duplicated inputs with tiny noise); raise noise_floor or remove duplicates"
            )
        for message in problems:
            warnings.warn(message, GPConvergenceWarning, stacklevel=3)

    # ------------------------------------------------------------------ fitted state

    def _state(self) -> _Fitted:
        if self._fitted is None:
            raise ParameterError("this GaussianProcess is not fitted: call fit(X, y) or load(path) first")
        return self._fitted

    @property
    def X_train_(self) -> FloatArray:
        """Training inputs (n, d), raw units (a copy)."""
        return self._state().X.copy()

    @property
    def y_train_(self) -> FloatArray:
        """Training targets (n,), raw units (a copy)."""
        return self._state().y.copy()

    @property
    def theta_(self) -> FloatArray:
        """Fitted θ = [log σ_f², log ℓ…, log σ_n²] (a copy)."""
        return self._state().theta.copy()

    @property
    def optimiser_runs_(self) -> tuple[OptimiserRun, ...]:
        """The optimiser's runs of the last :meth:`fit` in order (run 0 from the initial
        values, then the restarts); empty without optimisation or after :meth:`load`."""
        return self._state().runs

    @property
    def bounds_reached_(self) -> tuple[tuple[str, str], ...]:
        """Fitted hyperparameters at (within 1e-4 in log space of) a bound, as
        ``(name, "lower" | "upper")``; a finding about the data, not a warning, except
        where the module docs ("Warnings") say."""
        st = self._state()
        return self._at_bounds(st.theta, st.X.shape[1])

    @property
    def signal_variance_(self) -> float:
        """Fitted σ_f² (normalised units)."""
        return float(math.exp(self._state().theta[0]))

    @property
    def length_scales_(self) -> FloatArray:
        """Fitted length scales, one per input (normalised input units)."""
        return self._state().posterior.length_scales

    @property
    def noise_variance_(self) -> float:
        """Fitted σ_n² (normalised units), without the noise floor."""
        return float(math.exp(self._state().theta[-1]))

    @property
    def jitter_(self) -> float:
        """Diagonal jitter that was needed (0 when none)."""
        return self._state().posterior.jitter

    @property
    def log_marginal_likelihood_value_(self) -> float:
        """Log marginal likelihood of the normalised targets at the fitted θ."""
        return self._state().posterior.log_marginal_likelihood

    @property
    def input_offset_(self) -> FloatArray:
        """Per-input mean used for normalisation."""
        return self._state().posterior.input_offset

    @property
    def input_scale_(self) -> FloatArray:
        """Per-input scale used for normalisation."""
        return self._state().posterior.input_scale

    @property
    def output_offset_(self) -> float:
        """Target mean (the prior mean in raw units)."""
        return self._state().posterior.output_offset

    @property
    def output_scale_(self) -> float:
        """Target scale used for normalisation."""
        return self._state().posterior.output_scale

    @property
    def context_(self) -> TrainingContext | None:
        """What the model was trained for (``fit(..., context=...)`` or its file), or None."""
        return self._state().context

    @property
    def data_sha256_(self) -> str:
        """SHA-256 (hex) of the model as a flight computer holds it, in float64, and its
        feature codes (module docs, "Files"); needs the context."""
        st = self._state()
        if st.context is None:
            raise ParameterError("this model has no training context: fit(X, y, context=...) records it")
        return data_hash([posterior_parts(st.posterior)], st.context.feature_codes)

    @property
    def n_features_in_(self) -> int:
        """Input dimension d."""
        return self._state().posterior.d

    def log_marginal_likelihood(
        self, theta: npt.ArrayLike | None = None, eval_gradient: bool = False
    ) -> float | tuple[float, FloatArray]:
        """Log marginal likelihood of the normalised training targets at ``theta``
        (default: the fitted θ), and its gradient with respect to θ if asked."""
        st = self._state()
        eval_gradient = _flag("eval_gradient", eval_gradient)
        t = st.theta if theta is None else _real_array("theta", theta, 1)
        if t.shape != st.theta.shape:
            raise ParameterError(f"theta must have {st.theta.size} elements, got {t.size}")
        if eval_gradient:
            return st.trainer.log_marginal_likelihood_and_gradient(t)
        return st.trainer.log_marginal_likelihood(t)

    # ------------------------------------------------------------------ prediction

    @overload
    def predict(self, X: npt.ArrayLike, return_std: Literal[False] = ..., include_noise: bool = ...) -> FloatArray: ...
    @overload
    def predict(
        self, X: npt.ArrayLike, return_std: Literal[True], include_noise: bool = ...
    ) -> tuple[FloatArray, FloatArray]: ...
    def predict(
        self, X: npt.ArrayLike, return_std: bool = False, include_noise: bool = False
    ) -> FloatArray | tuple[FloatArray, FloatArray]:
        """Posterior mean at the rows of ``X`` (m, d), raw units; with ``return_std`` also
        the standard deviation of the latent function (``include_noise``: of a new noisy
        measurement). ``X`` must hold real, finite numbers (any magnitude: far from the
        data the prediction is the prior); anything else raises :class:`ParameterError`."""
        fitted = self._fitted
        if fitted is None:
            self._state()
            raise AssertionError  # unreachable
        if return_std is not False and return_std is not True:
            return_std = _flag("return_std", return_std)
        if include_noise is not False and include_noise is not True:
            include_noise = _flag("include_noise", include_noise)
        # Fast path (the core checks shape and finiteness): a float64 array of 2 dimensions.
        if not (type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2):
            X = _real_array("X", X, 2)
        return fitted.posterior.predict(X, return_std, include_noise)  # type: ignore[no-any-return]

    def predict_one(self, x: npt.ArrayLike, return_std: bool = False, include_noise: bool = False) -> Any:
        """Mean (float), or (mean, std), at one point ``x`` of length d (real, finite)."""
        st = self._state()
        return_std = _flag("return_std", return_std)
        include_noise = _flag("include_noise", include_noise)
        if not (type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1):
            x = _real_array("x", x, 1)
        return st.posterior.predict_one(x, return_std, include_noise)

    # ------------------------------------------------------------------ core model

    def to_core(self, dtype: Literal["float64", "float32"] = "float64") -> _core.CoreGaussianProcess:
        """The flight computer's model ``uam_core::gp::GaussianProcess<T, 256, 18>``
        (T = f64 or f32; any n ≤ 256 points of d ≤ 18 inputs, predicting in O(n·d)),
        validated by the core. Larger models raise :class:`ParameterError`."""
        st = self._state()
        if not isinstance(dtype, str) or dtype not in ("float64", "float32"):
            raise ParameterError(f"dtype must be 'float64' or 'float32', got {_describe(dtype)}")
        return st.posterior.to_core(dtype)

    # ------------------------------------------------------------------ files

    def _payload(self) -> dict[str, Any]:
        """The model's data (version-2 keys) and its ``context`` (None when it has none)."""
        st = self._state()
        p = st.posterior
        return {
            "kernel": self.kernel,
            "noise_floor": self.noise_floor,
            "theta": st.theta.tolist(),
            "X": st.X.tolist(),
            "y": st.y.tolist(),
            "input_offset": p.input_offset.tolist(),
            "input_scale": p.input_scale.tolist(),
            "output_offset": p.output_offset,
            "output_scale": p.output_scale,
            "jitter": p.jitter,
            "cholesky_factor": np.asarray(p.cholesky_factor).tolist(),
            "alpha": p.alpha.tolist(),
            "log_marginal_likelihood": p.log_marginal_likelihood,
            "settings": {
                "n_restarts": self.n_restarts,
                "signal_variance_bounds": list(self.signal_variance_bounds),
                "length_scale_bounds": list(self.length_scale_bounds),
                "noise_variance_bounds": list(self.noise_variance_bounds),
                "seed": self.seed,
            },
            "context": None if st.context is None else st.context.to_json(),
        }

    @staticmethod
    def _canonical(payload: dict[str, Any]) -> bytes:
        return json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the fitted model to ``path`` (format version 3, see the module docs),
        atomically, with the user's umask (:mod:`uamgpr._io`). The model needs its
        training context (``fit(X, y, context=...)``)."""
        payload = self._payload()
        if payload["context"] is None:
            raise ParameterError(
                "this model has no training context (feature names, vehicle, gains), which its file must "
                "record: fit(X, y, context=TrainingContext(features, vehicle, gains)), e.g. "
                "context=uamgpr.data.paper_dataset(...).roll.context"
            )
        payload["data_sha256"] = self.data_sha256_
        body = self._canonical(payload) + b"\n"
        header = {
            "bytes": len(body),
            "format": FORMAT_NAME,
            "sha256": hashlib.sha256(body).hexdigest(),
            "version": FORMAT_VERSION,
        }
        data = json.dumps(header, sort_keys=True).encode() + b"\n" + body

        def write(f: IO[bytes]) -> None:
            f.write(data)

        return atomic_write(_path("path", path), write)

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, max_bytes: int = DEFAULT_MAX_FILE_BYTES) -> GaussianProcess:
        """Read a model written by :meth:`save` (format version 3). Only a regular file of
        at most ``max_bytes`` bytes (default :data:`DEFAULT_MAX_FILE_BYTES`) is read;
        every problem is a :class:`ModelFileError` (module docs, "Files"); a file of
        version 1 or 2 is refused with the way to re-save it (:meth:`upgrade_file`)."""
        name = os.fspath(_path("path", path))
        version, payload = _read_model_file(name, max_bytes)
        if version != FORMAT_VERSION:
            raise ModelFileError(
                f"{name}: model file version {version} records no feature names, vehicle parameters or autopilot "
                f"gains, which version {FORMAT_VERSION} does (and firmware needs); re-save it once with "
                f"`uamgpr upgrade-model {name} --out NEW.json --features NAME... [--scenario S] [--axis roll|pitch|yaw]` "
                "(or GaussianProcess.upgrade_file(path, new_path, context=TrainingContext(features, vehicle, gains)))"
            )
        try:
            return cls._from_payload(payload, stored_context=True)
        except (ModelFileError, ParameterError) as e:
            raise ModelFileError(f"{name}: {e}") from None

    @classmethod
    def upgrade_file(
        cls, path: str | os.PathLike[str], new_path: str | os.PathLike[str], *, context: TrainingContext,
        max_bytes: int = DEFAULT_MAX_FILE_BYTES,
    ) -> GaussianProcess:  # fmt: skip
        """Re-save a model file of format version 1 or 2 (earlier releases) as version 3
        at ``new_path`` (atomically; it may be ``path`` itself), recording ``context``
        (:class:`TrainingContext`: the feature names, one per input, and the vehicle and
        gains the training data were flown with). The old file is checked as
        :meth:`load` checks a file. Returns the model."""
        name = os.fspath(_path("path", path))
        if not isinstance(context, TrainingContext):
            raise ParameterError(f"context must be a TrainingContext, got {_describe(context)}")
        version, payload = _read_model_file(name, max_bytes)
        if version == FORMAT_VERSION:
            raise ModelFileError(f"{name}: is already a version-{FORMAT_VERSION} model file (load it)")
        try:
            gp = cls._from_payload(payload, stored_context=False)
        except (ModelFileError, ParameterError) as e:
            raise ModelFileError(f"{name}: {e}") from None
        st = gp._state()
        try:
            _check_context(context, st.X.shape[1])
        except ParameterError as e:
            raise ParameterError(f"{name}: {e}") from None
        gp._fitted = dataclasses.replace(st, context=context)
        gp.save(new_path)
        return gp

    @classmethod
    def _from_payload(cls, p: object, *, stored_context: bool | None = None) -> GaussianProcess:
        """The model of a checked payload; every key validated as the constructor's
        arguments are (ParameterError naming ``key`` or ``settings.key``).
        ``stored_context``: True for a version-3 file (``context`` and ``data_sha256``
        required, the hash checked), False for an older one (neither), None for a pickle
        (``context``, possibly null)."""
        if not isinstance(p, dict):
            raise ModelFileError("the payload is not a JSON object")
        keys = {
            "kernel", "noise_floor", "theta", "X", "y", "input_offset", "input_scale", "output_offset",
            "output_scale", "jitter", "cholesky_factor", "alpha", "log_marginal_likelihood", "settings",
        }  # fmt: skip
        if stored_context is not False:
            keys.add("context")
        if stored_context:
            keys.add("data_sha256")
        _check_keys("the payload", p, keys)
        context = None
        if stored_context or p.get("context") is not None:
            context = TrainingContext.from_json(p["context"])
        s = p["settings"]
        if not isinstance(s, dict):
            raise ModelFileError(f"settings must be a JSON object, got {_describe(s)}")
        setting_keys = {"n_restarts", "signal_variance_bounds", "length_scale_bounds", "noise_variance_bounds", "seed"}
        _check_keys("settings", s, setting_keys)
        gp = cls(
            kernel=_kernel("kernel", p["kernel"]),
            n_restarts=_integer("settings.n_restarts", s["n_restarts"], 0, MAX_RESTARTS),
            signal_variance_bounds=_bounds("settings.signal_variance_bounds", s["signal_variance_bounds"]),
            length_scale_bounds=_bounds("settings.length_scale_bounds", s["length_scale_bounds"]),
            noise_variance_bounds=_bounds("settings.noise_variance_bounds", s["noise_variance_bounds"]),
            noise_floor=_real("noise_floor", p["noise_floor"], minimum=0.0, maximum=HYPERPARAMETER_RANGE[1]),
            seed=_seed("settings.seed", s["seed"]),
        )
        X = _real_array("X", p["X"], 2, max_abs=MAX_ABS_VALUE)
        y = _real_array("y", p["y"], 1, max_abs=MAX_ABS_VALUE)
        theta = _real_array("theta", p["theta"], 1)
        L = _real_array("cholesky_factor", p["cholesky_factor"], 2)
        alpha = _real_array("alpha", p["alpha"], 1)
        n, d = X.shape
        if n < 1 or d < 1:
            raise ModelFileError(f"X must have at least one row and one column, got shape {X.shape}")
        gp.max_points = max(gp.max_points, n)
        if y.shape != (n,) or L.shape != (n, n) or alpha.shape != (n,):
            raise ModelFileError(f"inconsistent shapes: X {X.shape}, y {y.shape}, factor {L.shape}, alpha {alpha.shape}")
        bounds = gp._theta_bounds(d)
        if theta.shape != (len(bounds),):
            raise ModelFileError(f"theta must have {len(bounds)} elements for the {gp.kernel} kernel on {d} inputs, got {theta.size}")
        outside = (theta < bounds[:, 0] - 1e-12) | (theta > bounds[:, 1] + 1e-12)
        if outside.any():
            k = int(np.argmax(outside))
            raise ModelFileError(f"theta[{k}] = {float(theta[k])!r} is outside the stored bounds ({gp._parameter_names(d)[k]})")
        if np.any(np.triu(L, 1) != 0.0) or np.any(np.diag(L) <= 0.0):
            raise ModelFileError("cholesky_factor is not lower-triangular with a positive diagonal")
        stored = {
            key: _real(key, p[key]) for key in ("output_offset", "output_scale", "jitter", "log_marginal_likelihood")
        }
        input_offset = _real_array("input_offset", p["input_offset"], 1)
        input_scale = _real_array("input_scale", p["input_scale"], 1)
        try:
            trainer = _core.GpTrainer(X, y, kernel=gp.kernel, noise_floor=gp.noise_floor)
            posterior = trainer.posterior(theta)
        except ParameterError as e:
            raise ModelFileError(f"the stored model is invalid: {e}") from None
        posterior.check_stored(L, alpha, _LOAD_RTOL)
        for key, values in (("input_offset", input_offset), ("input_scale", input_scale)):
            ours = getattr(posterior, key)
            if values.shape != ours.shape or not np.allclose(values, ours, rtol=_LOAD_RTOL, atol=0.0):
                raise ModelFileError(f"{key} is inconsistent with the stored training data")
        for key, value in stored.items():
            refitted = float(getattr(posterior, key))
            if not abs(value - refitted) <= _LOAD_RTOL * max(abs(refitted), 1e-300):
                raise ModelFileError(
                    f"{key} is inconsistent with the stored training data (stored {value!r}, refitted {refitted!r})"
                )
        if context is not None:
            try:
                _check_context(context, d)
            except ParameterError as e:
                raise ModelFileError(f"context.{e}") from None
        gp._fitted = _Fitted(trainer, posterior, theta, X, y, (), context)
        if stored_context:
            stored_hash = p["data_sha256"]
            if stored_hash != gp.data_sha256_:
                raise ModelFileError(
                    f"data_sha256 {_describe(stored_hash)} does not match the model's data "
                    f"({gp.data_sha256_}): edited, or written by a different uamgpr"
                )
        return gp

    def __repr__(self) -> str:
        state = "fitted" if self._fitted is not None else "not fitted"
        return f"GaussianProcess(kernel={self.kernel!r}, n_restarts={self.n_restarts}, {state})"

    # ------------------------------------------------------------------ pickling, equality

    def __getstate__(self) -> dict[str, Any]:
        """The settings and, when fitted, the model-file payload (the optimiser's run
        history is not kept)."""
        state = {k: v for k, v in self.__dict__.items() if k != "_fitted"}
        state["_payload"] = self._payload() if self._fitted is not None else None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        payload = state.pop("_payload", None)
        self.__dict__.update(state)
        self._fitted = None if payload is None else GaussianProcess._from_payload(payload)._fitted

    def __eq__(self, other: object) -> bool:
        """Equal settings and, when fitted, equal training data, hyperparameters and posterior."""
        if not isinstance(other, GaussianProcess):
            return NotImplemented
        return _canonical_state(self) == _canonical_state(other)

    __hash__ = None  # type: ignore[assignment]


def _check_context(context: object, d: int) -> None:
    """``context`` is None or a :class:`TrainingContext` with one feature per input."""
    if context is None:
        return
    if not isinstance(context, TrainingContext):
        raise ParameterError(f"context must be a TrainingContext, got {_describe(context)}")
    if len(context.features) != d:
        raise ParameterError(
            f"features names {len(context.features)} inputs ({', '.join(context.features)}) but X has {d} columns"
        )


def _read_model_file(name: str, max_bytes: object) -> tuple[int, Any]:
    """The format version and the payload of model file ``name`` (header, size and hash
    checked as the module docs say)."""
    limit = _integer("max_bytes", max_bytes, 1, 2**62)
    head, rest = _open_model_file(name, limit)
    try:
        return _payload_of(head, rest, limit)
    except ModelFileError as e:
        raise ModelFileError(f"{name}: {e}") from None


def _canonical_state(gp: GaussianProcess) -> str:
    return json.dumps(gp.__getstate__(), sort_keys=True, default=lambda v: np.asarray(v).tolist())


# ---------------------------------------------------------------------- model files


def _path(name: str, value: object) -> str | os.PathLike[str]:
    if isinstance(value, str) or (isinstance(value, os.PathLike) and isinstance(os.fspath(value), str)):
        if not os.fspath(value):
            raise ParameterError(f"{name} must not be empty")
        return value
    raise ParameterError(f"{name} must be a str or os.PathLike path, got {_describe(value)}")


def _check_keys(where: str, d: dict[Any, Any], expected: set[str]) -> None:
    missing = sorted(expected - set(d))
    if missing:
        raise ModelFileError(f"{where} has no {', '.join(missing)}")
    extra = sorted(map(str, set(d) - expected))
    if extra:
        raise ModelFileError(f"{where} has unexpected keys: {', '.join(extra)}")


_FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _open_model_file(name: str, limit: int) -> tuple[bytes, bytes]:
    """The first bytes (at most :data:`_HEADER_MAX`) of the regular file ``name`` and the
    rest (at most ``limit`` bytes in all). Opened without blocking (a FIFO), checked to be
    a regular file and not larger than ``limit`` from its size before anything is read."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(name, flags)
    except OSError as e:
        raise ModelFileError(f"{name}: cannot read the model file: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = next((k for test, k in _FILE_KINDS if test(st.st_mode)), "not a regular file")
            raise ModelFileError(f"{name}: is {kind}, not a regular file; a model file is written by GaussianProcess.save")
        if st.st_size > limit:
            raise ModelFileError(
                f"{name}: the file has {st.st_size} bytes, more than the limit of {limit} "
                "(pass a larger max_bytes to GaussianProcess.load if the file is a model you trust)"
            )
        with os.fdopen(os.dup(fd), "rb") as f:
            head = f.read(min(_HEADER_MAX, limit))
            rest = b""
            if len(head) == min(_HEADER_MAX, limit) and _looks_like_model(head):
                rest = f.read(limit - len(head) + 1)
    except OSError as e:
        raise ModelFileError(f"{name}: cannot read the model file: {e.strerror or e}") from None
    finally:
        os.close(fd)
    if len(head) + len(rest) > limit:
        raise ModelFileError(f"{name}: the file grew beyond the limit of {limit} bytes while it was read")
    return head, rest


def _looks_like_model(head: bytes) -> bool:
    """Whether the first bytes can start a model file (JSON object): garbage is rejected
    after reading its first :data:`_HEADER_MAX` bytes only."""
    return head.lstrip(b" \t\r\n").startswith(b"{")


def _reject_constant(constant: str) -> float:
    raise ModelFileError(f"the model file contains {constant}, which is not a valid number")


def _parse_json(data: bytes, what: str) -> Any:
    try:
        return json.loads(data.decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        if isinstance(e, ModelFileError):
            raise
        raise ModelFileError(f"not a complete uamgpr model file ({what}; truncated or edited?): {e}") from None


def _payload_of(head: bytes, rest: bytes, limit: int) -> tuple[int, Any]:
    """The version and payload of a model file whose first bytes are ``head`` and the
    others ``rest``: version 3 or 2 (header line, then its announced bytes, hash checked
    before parsing) or version 1 (one JSON document, parsed, then its hash checked)."""
    if not _looks_like_model(head):
        raise ModelFileError(f"not a {FORMAT_NAME} file (it does not start with a JSON header)")
    newline = head.find(b"\n")
    header: Any = None
    if newline >= 0:
        try:
            header = json.loads(head[:newline].decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            header = None
    if isinstance(header, dict) and "payload" not in header and "version" in header:
        return _payload_v2(header, head[newline + 1 :] + rest, limit)
    doc = _parse_json(head + rest, "JSON document")
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise ModelFileError(f"not a {FORMAT_NAME} file")
    version = doc.get("version")
    if type(version) is not int or version != 1:
        raise ModelFileError(
            f"model file version {version!r} is not supported (this uamgpr reads versions 1, 2 and 3)"
        )
    payload = doc.get("payload")
    if not isinstance(payload, dict):
        raise ModelFileError("the model file has no payload")
    try:
        canonical = GaussianProcess._canonical(payload)
    except (TypeError, ValueError) as e:
        raise ModelFileError(f"invalid model contents: {e}") from None
    if hashlib.sha256(canonical).hexdigest() != doc.get("sha256"):
        raise ModelFileError("checksum mismatch: the model file was edited or corrupted")
    return 1, payload


def _payload_v2(header: dict[str, Any], body: bytes, limit: int) -> tuple[int, Any]:
    if header.get("format") != FORMAT_NAME:
        raise ModelFileError(f"not a {FORMAT_NAME} file")
    version = header.get("version")
    if type(version) is not int or version not in (2, 3):
        raise ModelFileError(f"model file version {version!r} is not supported (this uamgpr reads versions 1, 2 and 3)")
    _check_keys("the header", header, {"bytes", "format", "sha256", "version"})
    size, digest = header["bytes"], header["sha256"]
    if not isinstance(size, int) or isinstance(size, bool) or not 0 < size <= limit:
        raise ModelFileError(f"the header's bytes must be an integer in 1 … {limit}, got {_describe(size)}")
    if not isinstance(digest, str) or len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
        raise ModelFileError(f"the header's sha256 must be 64 lower-case hex digits, got {_describe(digest)}")
    if len(body) != size:
        raise ModelFileError(
            f"the header announces {size} payload bytes but the file has {len(body)} after it "
            f"({'truncated' if len(body) < size else 'appended to'}?)"
        )
    if hashlib.sha256(body).hexdigest() != digest:
        raise ModelFileError("checksum mismatch: the model file was edited or corrupted")
    return version, _parse_json(body, "payload")
