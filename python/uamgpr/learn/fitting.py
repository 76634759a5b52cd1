"""Fitting a :class:`~uamgpr.learn.gp.GaussianProcess`'s hyperparameters: where the
optimiser starts and how it is run (``uam_core::train``), one call into the core for all
runs.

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

"""

from __future__ import annotations

import math
import os
from typing import NamedTuple, cast

import numpy as np
import numpy.typing as npt

from .. import _core

__all__ = ["OptimiserRun", "at_bounds", "grid", "maximise", "starts"]

FloatArray = npt.NDArray[np.float64]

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



def grid(trainer: _core.GpTrainer, bounds: FloatArray) -> FloatArray:
    """Data-driven candidates (rows of θ, clipped to ``bounds``): σ_f² = 1 (the variance
    of the standardised targets), a common length scale of
    :data:`_GRID_LENGTH_SCALES` (standardised inputs) and a noise variance of
    :data:`_GRID_NOISE_VARIANCES` (fractions of the target variance)."""
    n_ell = trainer.num_parameters - 2
    rows = [
        [0.0] + [math.log(ell)] * n_ell + [math.log(noise)]
        for ell in _GRID_LENGTH_SCALES
        for noise in _GRID_NOISE_VARIANCES
    ]
    return cast(FloatArray, np.clip(np.array(rows), bounds[:, 0], bounds[:, 1]))


def starts(trainer: _core.GpTrainer, theta0: FloatArray, bounds: FloatArray, n_restarts: int,
           seed: int | None) -> list[FloatArray]:  # fmt: skip
    """Start 0 is ``theta0``; then one plain log-uniform draw per restart, in
    scikit-learn's order (``numpy.random.RandomState(seed).uniform`` over the bounds,
    one vector per restart); then, per restart, the most likely of
    :data:`_SCREEN_DRAWS` log-uniform draws by ``numpy.random.default_rng(seed)``
    (restart 1 also considers :func:`grid`). Candidates where K_y cannot be factored
    count as least likely."""
    plain = np.random.RandomState(seed)
    out = [theta0] + [plain.uniform(bounds[:, 0], bounds[:, 1]) for _ in range(n_restarts)]
    rng = np.random.default_rng(seed)
    draws = [rng.uniform(bounds[:, 0], bounds[:, 1], size=(_SCREEN_DRAWS, len(bounds))) for _ in range(n_restarts)]
    if draws:
        draws[0] = np.vstack([grid(trainer, bounds), draws[0]])
        scores = trainer.log_marginal_likelihoods(np.vstack(draws), threads=_THREADS)
        first = 0
        for candidates in draws:
            best = int(np.argmax(scores[first : first + len(candidates)]))
            out.append(candidates[best].copy())
            first += len(candidates)
    return out


def maximise(trainer: _core.GpTrainer, theta0: FloatArray, bounds: FloatArray, n_restarts: int,
             seed: int | None) -> tuple[FloatArray, tuple[OptimiserRun, ...]]:  # fmt: skip
    """All starts of :func:`starts` optimised in one call into the core; the most
    likely end point and every run."""
    first = np.array(starts(trainer, theta0, bounds, n_restarts, seed))
    theta, _, runs = trainer.maximise(
        first,
        bounds,
        gtol=_GTOL,
        ftol=_FTOL,
        max_iterations=_MAX_ITERATIONS,
        threads=_THREADS,
    )
    return theta, tuple(
        OptimiserRun(start, *run) for start, run in zip(first, runs)
    )


def at_bounds(theta: FloatArray, bounds: FloatArray, names: list[str]) -> tuple[tuple[str, str], ...]:
    """The hyperparameters of ``theta`` within :data:`_AT_BOUND` (log space) of a bound,
    as ``(name, "lower" | "upper")``."""
    found = []
    for name, t, (lo, hi) in zip(names, theta, bounds):
        if t - lo < _AT_BOUND:
            found.append((name, "lower"))
        elif hi - t < _AT_BOUND:
            found.append((name, "upper"))
    return tuple(found)
