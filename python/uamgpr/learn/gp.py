"""Gaussian-process regression of the disturbance (paper section 3.2, eqs. 43-51 with the
errata of the project's paper notes), scikit-learn style.

This module is long because :class:`GaussianProcess` is one scikit-learn-style class whose
settings, fitted state, prediction, pickling and file methods share private state; what
could leave it has: the optimiser's starts and runs (:mod:`uamgpr.learn.fitting`), the
file format and training context (:mod:`uamgpr.learn.model_file`), the digest
(:mod:`uamgpr.learn.integrity`) and every argument check (:mod:`uamgpr.validation`).

Model
    Zero-mean GP on standardised data: inputs and targets are shifted and scaled to zero
    mean and unit population standard deviation (a constant column keeps scale 1), then
    y = f(x) + ε with the squared-exponential kernel
    k(a, b) = σ_f² exp(−½ Σ_k (a_k − b_k)² / ℓ_k²) (``kernel="ard"``: one ℓ per input;
    ``kernel="isotropic"``: one ℓ, as eq. 43) and ε ~ N(0, σ_n² + noise_floor). All
    hyperparameters are in these normalised units.

Fitting
    Maximum of the log marginal likelihood of the normalised targets over
    θ = [log σ_f², log ℓ…, log σ_n²] within bounds, by the core's projected L-BFGS for
    box constraints, from ``2 n_restarts + 1`` starts (the initial values, plain
    log-uniform draws as scikit-learn's, and screened draws); every run is in
    :attr:`GaussianProcess.optimiser_runs_`. The method, its tolerances and why both
    kinds of starts: :mod:`uamgpr.learn.fitting`.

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

    And a :class:`GPScaleFloorWarning` when a column of X varies, but by a standard
    deviation at or below the standardisation's floor √ε · max(|mean|, 1) (the core's
    ``standardise_values``): it is standardised as a constant (scale 1), so the model
    does not see its variation; rescale that input if its variation matters. A column
    that is exactly constant is not warned about.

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
    The model file's format and checks: :mod:`uamgpr.learn.model_file`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Literal, cast, overload

import numpy as np
import numpy.typing as npt

from .. import _core
from .._io import atomic_write, path_argument
from ..errors import KernelMatrixError, ModelFileError, ParameterError
from ..validation import RANDOM_STATE_SEED_MAX, bounds, choice, describe, flag, integer, is_real_scalar, real, real_array
from .fitting import OptimiserRun, at_bounds, maximise
from .integrity import data_hash, posterior_parts
from .model_file import (
    DEFAULT_MAX_FILE_BYTES,
    FORMAT_NAME,
    FORMAT_VERSION,
    TrainingContext,
    canonical,
    check_context,
    check_keys,
    encode,
    read_model_file,
)

__all__ = [
    "GaussianProcess",
    "GPConvergenceWarning",
    "GPScaleFloorWarning",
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
#: Relative tolerance between a stored factor/α and the refitted one on load.
_LOAD_RTOL = 1e-9
_KERNELS = ("ard", "isotropic")


def _kernel(name: str, value: object) -> Literal["ard", "isotropic"]:
    return cast(Literal["ard", "isotropic"], choice(name, value, _KERNELS))


def _seed(name: str, value: object) -> int | None:
    """None or a seed of numpy's ``RandomState``, 0 … 2³² − 1 (see :mod:`uamgpr.validation`)."""
    return None if value is None else integer(name, value, 0, RANDOM_STATE_SEED_MAX)


def _bounds(name: str, value: object) -> Bounds:
    """A pair (low, high) of reals in :data:`HYPERPARAMETER_RANGE` with low <= high."""
    return bounds(name, value, HYPERPARAMETER_RANGE)


def _length_scale(name: str, value: object) -> float | FloatArray:
    if is_real_scalar(value):
        return real(name, value, minimum=0.0, strict=True)
    a = real_array(name, value, 1)
    if a.size == 0:
        raise ParameterError(name, "must be a number or a non-empty 1-D array, got an empty array")
    if np.any(a <= 0):
        k = int(np.argmax(a <= 0))
        raise ParameterError(f"{name}[{k}]", f"must be > 0, got {float(a[k])!r}")
    return a



class GPScaleFloorWarning(UserWarning):
    """A column of X varies by less than the standardisation's scale floor, and is
    treated as a constant (module docs, "Warnings")."""


class GPConvergenceWarning(UserWarning):
    """The fitted model is worse than it should be because of a setting the user can
    change: the signal variance at its upper bound, an optimiser stopped at its limit, or
    jitter needed (see the module docs, "Warnings")."""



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
        self.n_restarts = integer("n_restarts", n_restarts, 0, MAX_RESTARTS)
        self.signal_variance_bounds = _bounds("signal_variance_bounds", signal_variance_bounds)
        self.length_scale_bounds = _bounds("length_scale_bounds", length_scale_bounds)
        self.noise_variance_bounds = _bounds("noise_variance_bounds", noise_variance_bounds)
        self.signal_variance = real("signal_variance", signal_variance, minimum=0.0, strict=True)
        self.length_scale = _length_scale("length_scale", length_scale)
        self.noise_variance = real("noise_variance", noise_variance, minimum=0.0, strict=True)
        self.noise_floor = real("noise_floor", noise_floor, minimum=0.0, maximum=HYPERPARAMETER_RANGE[1])
        self.seed = _seed("seed", seed)
        self.optimize = flag("optimize", optimize)
        self.max_points = integer("max_points", max_points, 1, 2**31 - 1)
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
                "length_scale", f"has {ell.size} values; the {self.kernel} kernel on {d} inputs needs 1"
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
        Xa = real_array("X", X, 2, max_abs=MAX_ABS_VALUE)
        ya = real_array("y", y, 1, max_abs=MAX_ABS_VALUE)
        n, d = Xa.shape
        if n < 1 or d < 1:
            raise ParameterError("X", f"must have at least one row and one column, got shape {Xa.shape}")
        check_context(context, d)
        if n > self.max_points:
            raise ParameterError(
                "X", f"has {n} rows, more than max_points = {self.max_points} (K_y would take "
                f"{8 * n * n / 2**20:.0f} MiB per copy); pass a larger max_points to allow it"
            )
        if ya.shape != (n,):
            raise ParameterError("y", f"must have {n} elements (one per row of X), got {ya.size}")
        trainer = _core.GpTrainer(Xa, ya, kernel=self.kernel, noise_floor=self.noise_floor)
        theta0 = self._initial_theta(d)
        runs: tuple[OptimiserRun, ...] = ()
        if self.optimize:
            theta, runs = self._maximise(trainer, theta0)
        else:
            theta = theta0
        posterior = trainer.posterior(theta)
        self._warn_of_floored_inputs(Xa, posterior.input_scale, context)
        self._fitted = _Fitted(trainer, posterior, theta, Xa, ya, runs, context)
        if self.optimize:
            self._warn_if_worse_than_it_should_be()
        return self

    @staticmethod
    def _warn_of_floored_inputs(X: FloatArray, scale: FloatArray, context: TrainingContext | None) -> None:
        """:class:`GPScaleFloorWarning` for each column the core standardised with scale 1
        although it varies (and not by a standard deviation of exactly 1)."""
        for k, (std, s) in enumerate(zip(X.std(axis=0), scale)):
            if s == 1.0 and 0.0 < std != 1.0:
                name = f" ({context.features[k]})" if context is not None else ""
                warnings.warn(
                    f"X[:, {k}]{name} varies by a standard deviation of {std:.3g} around {X[:, k].mean():.3g}, at or "
                    "below the GP's scale floor √ε·max(|mean|, 1): it is treated as constant (scale 1) and its "
                    "variation is not seen; rescale it if it matters",
                    GPScaleFloorWarning, stacklevel=3,
                )  # fmt: skip

    def _maximise(self, trainer: _core.GpTrainer, theta0: FloatArray) -> tuple[FloatArray, tuple[OptimiserRun, ...]]:
        """The runs of :func:`uamgpr.learn.fitting.maximise` from ``theta0``."""
        return maximise(trainer, theta0, self._theta_bounds(trainer.d), self.n_restarts, self.seed)

    def _parameter_names(self, d: int) -> list[str]:
        names = ["signal_variance"]
        names += [f"length_scale[{k}]" for k in range(d)] if self.kernel == "ard" else ["length_scale"]
        names.append("noise_variance")
        return names

    def _at_bounds(self, theta: FloatArray, d: int) -> tuple[tuple[str, str], ...]:
        return at_bounds(theta, self._theta_bounds(d), self._parameter_names(d))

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
            raise ParameterError("GaussianProcess", "is not fitted: call fit(X, y) or load(path) first")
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
            raise ParameterError("context", "missing: this model has no training context: fit(X, y, context=...) records it")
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
        eval_gradient = flag("eval_gradient", eval_gradient)
        t = st.theta if theta is None else real_array("theta", theta, 1)
        if t.shape != st.theta.shape:
            raise ParameterError("theta", f"must have {st.theta.size} elements, got {t.size}")
        try:
            if eval_gradient:
                return st.trainer.log_marginal_likelihood_and_gradient(t)
            return st.trainer.log_marginal_likelihood(t)
        except KernelMatrixError:
            raise
        except ParameterError as e:  # θ is the hyperparameters' logarithm: name what was given
            raise ParameterError("theta", f"(log hyperparameters) = {t.tolist()!r} gives {e}") from None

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
            return_std = flag("return_std", return_std)
        if include_noise is not False and include_noise is not True:
            include_noise = flag("include_noise", include_noise)
        # Fast path (the core checks shape and finiteness): a float64 array of 2 dimensions.
        if not (type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2):
            X = real_array("X", X, 2)
        return fitted.posterior.predict(X, return_std, include_noise)  # type: ignore[no-any-return]

    def predict_one(self, x: npt.ArrayLike, return_std: bool = False, include_noise: bool = False) -> Any:
        """Mean (float), or (mean, std), at one point ``x`` of length d (real, finite)."""
        st = self._state()
        return_std = flag("return_std", return_std)
        include_noise = flag("include_noise", include_noise)
        if not (type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1):
            x = real_array("x", x, 1)
        return st.posterior.predict_one(x, return_std, include_noise)

    # ------------------------------------------------------------------ core model

    def to_core(self, dtype: Literal["float64", "float32"] = "float64") -> _core.CoreGaussianProcess:
        """The flight computer's model ``uam_core::gp::GaussianProcess<T, 256, 18>``
        (T = f64 or f32; any n ≤ 256 points of d ≤ 18 inputs, predicting in O(n·d)),
        validated by the core. Larger models raise :class:`ParameterError`."""
        st = self._state()
        if not isinstance(dtype, str) or dtype not in ("float64", "float32"):
            raise ParameterError("dtype", f"must be 'float64' or 'float32', got {describe(dtype)}")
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
        return canonical(payload)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the fitted model to ``path`` (format version 3, see the module docs),
        atomically, with the user's umask (:mod:`uamgpr._io`). The model needs its
        training context (``fit(X, y, context=...)``)."""
        payload = self._payload()
        if payload["context"] is None:
            raise ParameterError(
                "context",
                "missing: this model has no training context (feature names, vehicle, gains), which its file must "
                "record: fit(X, y, context=TrainingContext(features, vehicle, gains)), e.g. "
                "context=uamgpr.data.paper_dataset(...).roll.context"
            )
        payload["data_sha256"] = self.data_sha256_
        data = encode(payload)

        def write(f: IO[bytes]) -> None:
            f.write(data)

        return atomic_write(path_argument("path", path), write)

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, max_bytes: int = DEFAULT_MAX_FILE_BYTES) -> GaussianProcess:
        """Read a model written by :meth:`save` (format version 3). Only a regular file of
        at most ``max_bytes`` bytes (default :data:`DEFAULT_MAX_FILE_BYTES`) is read;
        every problem is a :class:`ModelFileError` (module docs, "Files"); a file of
        version 1 or 2 is refused with the way to re-save it (:meth:`upgrade_file`)."""
        name = os.fspath(path_argument("path", path))
        version, payload = read_model_file(name, max_bytes)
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
        name = os.fspath(path_argument("path", path))
        if not isinstance(context, TrainingContext):
            raise ParameterError("context", f"must be a TrainingContext, got {describe(context)}")
        version, payload = read_model_file(name, max_bytes)
        if version == FORMAT_VERSION:
            raise ModelFileError(f"{name}: is already a version-{FORMAT_VERSION} model file (load it)")
        try:
            gp = cls._from_payload(payload, stored_context=False)
        except (ModelFileError, ParameterError) as e:
            raise ModelFileError(f"{name}: {e}") from None
        st = gp._state()
        try:
            check_context(context, st.X.shape[1])
        except ParameterError as e:
            raise ParameterError(f"{name}: {e.field}", e.problem) from None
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
        check_keys("the payload", p, keys)
        context = None
        if stored_context or p.get("context") is not None:
            context = TrainingContext.from_json(p["context"])
        s = p["settings"]
        if not isinstance(s, dict):
            raise ModelFileError(f"settings must be a JSON object, got {describe(s)}")
        setting_keys = {"n_restarts", "signal_variance_bounds", "length_scale_bounds", "noise_variance_bounds", "seed"}
        check_keys("settings", s, setting_keys)
        gp = cls(
            kernel=_kernel("kernel", p["kernel"]),
            n_restarts=integer("settings.n_restarts", s["n_restarts"], 0, MAX_RESTARTS),
            signal_variance_bounds=_bounds("settings.signal_variance_bounds", s["signal_variance_bounds"]),
            length_scale_bounds=_bounds("settings.length_scale_bounds", s["length_scale_bounds"]),
            noise_variance_bounds=_bounds("settings.noise_variance_bounds", s["noise_variance_bounds"]),
            noise_floor=real("noise_floor", p["noise_floor"], minimum=0.0, maximum=HYPERPARAMETER_RANGE[1]),
            seed=_seed("settings.seed", s["seed"]),
        )
        X = real_array("X", p["X"], 2, max_abs=MAX_ABS_VALUE)
        y = real_array("y", p["y"], 1, max_abs=MAX_ABS_VALUE)
        theta = real_array("theta", p["theta"], 1)
        L = real_array("cholesky_factor", p["cholesky_factor"], 2)
        alpha = real_array("alpha", p["alpha"], 1)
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
            key: real(key, p[key]) for key in ("output_offset", "output_scale", "jitter", "log_marginal_likelihood")
        }
        input_offset = real_array("input_offset", p["input_offset"], 1)
        input_scale = real_array("input_scale", p["input_scale"], 1)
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
                check_context(context, d)
            except ParameterError as e:
                raise ModelFileError(f"context.{e}") from None
        gp._fitted = _Fitted(trainer, posterior, theta, X, y, (), context)
        if stored_context:
            stored_hash = p["data_sha256"]
            if stored_hash != gp.data_sha256_:
                raise ModelFileError(
                    f"data_sha256 {describe(stored_hash)} does not match the model's data "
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



def _canonical_state(gp: GaussianProcess) -> str:
    return json.dumps(gp.__getstate__(), sort_keys=True, default=lambda v: np.asarray(v).tolist())

