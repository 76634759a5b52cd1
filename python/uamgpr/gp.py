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
    start this optimiser and scipy's L-BFGS-B can reach different local maxima.
    The screening costs about 100 likelihood evaluations, in one call into the core
    shared among the same threads (about 1.5 ms at N = 50, D = 7). A
    run whose start cannot be factored (K_y singular even with jitter) is reported and
    skipped; when none can, :class:`uamgpr.errors.KernelMatrixError`. A hyperparameter
    that ends within 1e-4 (in log space) of a bound raises a
    :class:`GPConvergenceWarning`.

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
    :meth:`GaussianProcess.save` writes JSON: ``{"format": "uamgpr.GaussianProcess",
    "version": 1, "sha256": …, "payload": {…}}`` where the hash is over the canonical
    JSON of the payload (sorted keys, no spaces), atomically. :meth:`GaussianProcess.load`
    checks the format, version and hash, every shape and number, refits the posterior
    from the stored data and hyperparameters and compares it with the stored factor and
    α; any problem is a :class:`uamgpr.errors.ModelFileError`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Literal, NamedTuple, cast, overload

import numpy as np
import numpy.typing as npt

from . import _core
from ._io import atomic_write
from .errors import ModelFileError, ParameterError

__all__ = ["GaussianProcess", "GPConvergenceWarning", "OptimiserRun", "FORMAT_NAME", "FORMAT_VERSION"]

FloatArray = npt.NDArray[np.float64]
Bounds = tuple[float, float]

#: Name written in every model file.
FORMAT_NAME = "uamgpr.GaussianProcess"
#: Version of the model-file format this module writes and reads.
FORMAT_VERSION = 1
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
    """A fitted hyperparameter ended at (or very near) one of its bounds: widen the
    bound, or accept that the data does not determine it."""


@dataclass(frozen=True)
class _Fitted:
    trainer: _core.GpTrainer
    posterior: _core.GpPosterior
    theta: FloatArray
    X: FloatArray
    y: FloatArray
    runs: tuple[OptimiserRun, ...] = ()


def _check_bounds(name: str, b: Bounds) -> Bounds:
    lo, hi = float(b[0]), float(b[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
        raise ParameterError(f"{name} must be (low, high) with 0 < low <= high, got {b!r}")
    return lo, hi


class GaussianProcess:
    """Exact GP regression with a squared-exponential kernel (see the module docs).

    Parameters
    ----------
    kernel : "ard" (one length scale per input, default) or "isotropic" (eq. 43).
    n_restarts : restarts after the run from the initial values, as scikit-learn's
        ``n_restarts_optimizer``; each restart is two runs, from a plain log-uniform draw
        and from the most likely of 16 draws (module docs).
    signal_variance_bounds, length_scale_bounds, noise_variance_bounds : (low, high) for
        σ_f², every ℓ and σ_n² (normalised units).
    signal_variance, length_scale, noise_variance : initial values (clipped to bounds).
    noise_floor : added to σ_n² on the diagonal (normalised units², default 1e-6).
    seed : seed of the restarts' draws (``RandomState(seed)`` for the plain draws,
        as scikit-learn's ``random_state``; ``default_rng(seed)`` for the screened ones).
    optimize : False keeps the initial hyperparameters (no fitting).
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
    ) -> None:
        if kernel not in ("ard", "isotropic"):
            raise ParameterError(f"kernel must be 'ard' or 'isotropic', got {kernel!r}")
        if int(n_restarts) != n_restarts or n_restarts < 0:
            raise ParameterError("n_restarts must be an integer >= 0")
        if not (math.isfinite(noise_floor) and noise_floor >= 0.0):
            raise ParameterError("noise_floor must be finite and >= 0")
        self.kernel = kernel
        self.n_restarts = int(n_restarts)
        self.signal_variance_bounds = _check_bounds("signal_variance_bounds", signal_variance_bounds)
        self.length_scale_bounds = _check_bounds("length_scale_bounds", length_scale_bounds)
        self.noise_variance_bounds = _check_bounds("noise_variance_bounds", noise_variance_bounds)
        self.signal_variance = float(signal_variance)
        self.length_scale = length_scale
        self.noise_variance = float(noise_variance)
        self.noise_floor = float(noise_floor)
        self.seed = seed
        self.optimize = bool(optimize)
        self._fitted: _Fitted | None = None

    # ------------------------------------------------------------------ fitting

    def _theta_bounds(self, d: int) -> FloatArray:
        n_ell = d if self.kernel == "ard" else 1
        rows = [self.signal_variance_bounds] + [self.length_scale_bounds] * n_ell + [self.noise_variance_bounds]
        return np.log(np.array(rows, dtype=np.float64))

    def _initial_theta(self, d: int) -> FloatArray:
        n_ell = d if self.kernel == "ard" else 1
        ell = np.broadcast_to(np.asarray(self.length_scale, dtype=np.float64), (n_ell,))
        values = np.concatenate([[self.signal_variance], ell, [self.noise_variance]])
        if not np.all(np.isfinite(values)) or np.any(values <= 0):
            raise ParameterError("initial hyperparameters must be finite and > 0")
        bounds = self._theta_bounds(d)
        return cast(FloatArray, np.clip(np.log(values), bounds[:, 0], bounds[:, 1]))

    def fit(self, X: npt.ArrayLike, y: npt.ArrayLike) -> GaussianProcess:
        """Fit to inputs ``X`` (n, d) and targets ``y`` (n,); returns ``self``."""
        Xa = np.array(X, dtype=np.float64, copy=True)
        ya = np.array(y, dtype=np.float64, copy=True)
        if Xa.ndim != 2:
            raise ParameterError(f"X must be 2-D (n, d), got shape {Xa.shape}")
        if ya.ndim != 1:
            raise ParameterError(f"y must be 1-D (n,), got shape {ya.shape}")
        trainer = _core.GpTrainer(Xa, ya, kernel=self.kernel, noise_floor=self.noise_floor)
        d = Xa.shape[1]
        theta0 = self._initial_theta(d)
        runs: tuple[OptimiserRun, ...] = ()
        if self.optimize:
            theta, runs = self._maximise(trainer, theta0)
        else:
            theta = theta0
        posterior = trainer.posterior(theta)
        self._fitted = _Fitted(trainer, posterior, theta, Xa, ya, runs)
        if self.optimize:
            self._warn_at_bounds(theta, d)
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

    def _warn_at_bounds(self, theta: FloatArray, d: int) -> None:
        bounds = self._theta_bounds(d)
        names = ["signal_variance"]
        names += [f"length_scale[{k}]" for k in range(d)] if self.kernel == "ard" else ["length_scale"]
        names.append("noise_variance")
        for name, t, (lo, hi) in zip(names, theta, bounds):
            if t - lo < _AT_BOUND or hi - t < _AT_BOUND:
                side = "lower" if t - lo < _AT_BOUND else "upper"
                warnings.warn(
                    f"{name} = {math.exp(t):.3g} is at its {side} bound; widen the bound if "
                    "the fit should be able to go further",
                    GPConvergenceWarning,
                    stacklevel=3,
                )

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
    def n_features_in_(self) -> int:
        """Input dimension d."""
        return self._state().posterior.d

    def log_marginal_likelihood(
        self, theta: npt.ArrayLike | None = None, eval_gradient: bool = False
    ) -> float | tuple[float, FloatArray]:
        """Log marginal likelihood of the normalised training targets at ``theta``
        (default: the fitted θ), and its gradient with respect to θ if asked."""
        st = self._state()
        t = st.theta if theta is None else np.asarray(theta, dtype=np.float64)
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
        measurement). NaN or infinite inputs raise :class:`ParameterError`."""
        fitted = self._fitted
        if fitted is None:
            self._state()
            raise AssertionError  # unreachable
        return fitted.posterior.predict(X, return_std, include_noise)  # type: ignore[no-any-return]

    def predict_one(self, x: npt.ArrayLike, return_std: bool = False, include_noise: bool = False) -> Any:
        """Mean (float), or (mean, std), at one point ``x`` of length d."""
        return self._state().posterior.predict_one(x, return_std, include_noise)

    # ------------------------------------------------------------------ core model

    def to_core(self, dtype: Literal["float64", "float32"] = "float64") -> _core.CoreGaussianProcess:
        """The flight computer's fixed-size model ``uam_core::gp::GaussianProcess<T, 50, 7>``
        (T = f64 or f32), validated by the core. Needs exactly 50 points of dimension 7
        (the paper's size, eq. 38); other sizes raise :class:`ParameterError`."""
        return self._state().posterior.to_core(dtype)

    # ------------------------------------------------------------------ files

    def _payload(self) -> dict[str, Any]:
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
        }

    @staticmethod
    def _canonical(payload: dict[str, Any]) -> bytes:
        return json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the fitted model to ``path`` (JSON, see the module docs), atomically."""
        payload = self._payload()
        body = self._canonical(payload)
        document = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "sha256": hashlib.sha256(body).hexdigest(),
            "payload": payload,
        }
        data = json.dumps(document, sort_keys=True, allow_nan=False).encode()

        def write(f: IO[bytes]) -> None:
            f.write(data)

        return atomic_write(path, write)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GaussianProcess:
        """Read a model written by :meth:`save`; every problem is a :class:`ModelFileError`."""
        name = os.fspath(path)
        try:
            raw = Path(path).read_bytes()
        except OSError as e:
            raise ModelFileError(f"{name}: cannot read the model file: {e}") from e

        def reject(constant: str) -> float:
            raise ModelFileError(f"{name}: the model file contains {constant}, which is not a valid number")

        try:
            doc = json.loads(raw.decode("utf-8"), parse_constant=reject)
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise ModelFileError(f"{name}: not a complete uamgpr model file (truncated or edited?): {e}") from e
        if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
            raise ModelFileError(f"{name}: not a {FORMAT_NAME} file")
        version = doc.get("version")
        if version != FORMAT_VERSION:
            raise ModelFileError(
                f"{name}: model file version {version!r} is not supported (this uamgpr reads version {FORMAT_VERSION})"
            )
        payload = doc.get("payload")
        if not isinstance(payload, dict):
            raise ModelFileError(f"{name}: the model file has no payload")
        digest = hashlib.sha256(cls._canonical(payload)).hexdigest()
        if digest != doc.get("sha256"):
            raise ModelFileError(f"{name}: checksum mismatch: the model file was edited or corrupted")
        try:
            return cls._from_payload(payload)
        except ModelFileError as e:
            raise ModelFileError(f"{name}: {e}") from None
        except (KeyError, TypeError, ValueError) as e:
            raise ModelFileError(f"{name}: invalid model contents: {e}") from e

    @classmethod
    def _from_payload(cls, p: dict[str, Any]) -> GaussianProcess:
        def array(key: str, ndim: int) -> FloatArray:
            a = np.asarray(p[key], dtype=np.float64)
            if a.ndim != ndim:
                raise ModelFileError(f"{key} must be {ndim}-D, got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ModelFileError(f"{key} contains NaN or infinite values")
            return a

        X, y, theta = array("X", 2), array("y", 1), array("theta", 1)
        L, alpha = array("cholesky_factor", 2), array("alpha", 1)
        n, d = X.shape
        if y.shape != (n,) or L.shape != (n, n) or alpha.shape != (n,):
            raise ModelFileError(f"inconsistent shapes: X {X.shape}, y {y.shape}, factor {L.shape}, alpha {alpha.shape}")
        if np.any(np.triu(L, 1) != 0.0) or np.any(np.diag(L) <= 0.0):
            raise ModelFileError("cholesky_factor is not lower-triangular with a positive diagonal")
        s = p["settings"]
        gp = cls(
            kernel=p["kernel"],
            n_restarts=int(s["n_restarts"]),
            signal_variance_bounds=tuple(s["signal_variance_bounds"]),
            length_scale_bounds=tuple(s["length_scale_bounds"]),
            noise_variance_bounds=tuple(s["noise_variance_bounds"]),
            noise_floor=float(p["noise_floor"]),
            seed=s["seed"],
        )
        try:
            trainer = _core.GpTrainer(X, y, kernel=gp.kernel, noise_floor=gp.noise_floor)
            posterior = trainer.posterior(theta)
        except ParameterError as e:
            raise ModelFileError(f"the stored model is invalid: {e}") from None
        posterior.check_stored(L, alpha, _LOAD_RTOL)
        for key in ("input_offset", "input_scale"):
            if not np.allclose(array(key, 1), getattr(posterior, key), rtol=_LOAD_RTOL, atol=0.0):
                raise ModelFileError(f"{key} is inconsistent with the stored training data")
        for key in ("output_offset", "output_scale", "jitter", "log_marginal_likelihood"):
            stored, ours = float(p[key]), float(getattr(posterior, key))
            if not abs(stored - ours) <= _LOAD_RTOL * max(abs(ours), 1e-300):
                raise ModelFileError(f"{key} is inconsistent with the stored training data (stored {stored!r}, refitted {ours!r})")
        gp._fitted = _Fitted(trainer, posterior, theta, X, y)
        return gp

    def __repr__(self) -> str:
        state = "fitted" if self._fitted is not None else "not fitted"
        return f"GaussianProcess(kernel={self.kernel!r}, n_restarts={self.n_restarts}, {state})"
