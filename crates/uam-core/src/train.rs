//! Gaussian-process training on the host (feature `train`: std + faer): the log marginal
//! likelihood (eq. 45, corrected), its analytic gradient with respect to the
//! log-hyperparameters, and the posterior parts that [`crate::gp::GaussianProcess`] loads
//! with [`crate::gp::GaussianProcess::from_parts`]. Any number of points.
//!
//! # Conventions (shared with [`crate::gp`])
//!
//! * Data: inputs row-major `n × d` in a `&[f64]`, targets `&[f64]` of length `n`.
//! * Normalisation: [`TrainingSet::new`] standardises inputs and targets with
//!   [`crate::gp::standardise_values`] (population statistics, scale floor), exactly as
//!   [`crate::gp::Normalisation::standardise`], so both sides see bit-identical
//!   normalised data. Hyperparameters are in normalised units, and the likelihood is
//!   that of the normalised targets (the normalisation's Jacobian is a constant in θ and
//!   is left out).
//! * Noise floor: K_y = K + (σ_n² + noise_floor) I + jitter I. The floor
//!   ([`TrainOptions::noise_floor`]) keeps an optimiser away from singular K_y; it is
//!   reported in [`Posterior::noise_variance`] as part of the effective noise variance.
//! * Jitter: the schedule of [`crate::gp::jitter_schedule`] with the pivot test of
//!   [`crate::gp::pivot_floor`], as [`crate::gp::GaussianProcess::fit`]. The jitter is
//!   held constant when differentiating.
//! * Log-hyperparameters θ = [log σ_f², log ℓ_1, …, log ℓ_d, log σ_n²] for ARD, or
//!   [log σ_f², log ℓ, log σ_n²] for the isotropic kernel ([`Hyperparameters::to_log`]).

use crate::Real;
use crate::error::{Error, Problem};
use crate::gp::{
    GaussianProcess, Hyperparameters as CoreHyperparameters, Kernel, KernelKind, ModelParts,
    Normalisation, jitter_schedule, pivot_floor, squared_exponential, standardise_values,
};
use faer::linalg::solvers::{Llt, Solve};
use faer::{Col, Mat, Side};
use nalgebra::{SMatrix, SVector};
use std::fmt;

/// Errors of the trainer: an invalid input, or a kernel matrix that stays singular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrainError {
    /// An input value is invalid (named field).
    Invalid(Error),
    /// K + (σ_n² + noise_floor) I is not positive definite even with the largest jitter
    /// of the schedule.
    KernelNotPositiveDefinite {
        /// Largest jitter tried (normalised units).
        largest_jitter: f64,
    },
}

impl From<Error> for TrainError {
    fn from(e: Error) -> Self {
        TrainError::Invalid(e)
    }
}

impl fmt::Display for TrainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainError::Invalid(e) => e.fmt(f),
            TrainError::KernelNotPositiveDefinite { largest_jitter } => write!(
                f,
                "kernel matrix K + σ_n² I is not positive definite even with a jitter of \
                 {largest_jitter:e}: increase noise_floor or remove duplicate inputs"
            ),
        }
    }
}

impl std::error::Error for TrainError {}

/// Options of the trainer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainOptions {
    /// Added to σ_n² on the diagonal of K_y (normalised output units², ≥ 0). Default 1e-6.
    pub noise_floor: f64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions { noise_floor: 1e-6 }
    }
}

impl TrainOptions {
    fn validated(&self) -> Result<Self, Error> {
        if crate::error::finite("noise_floor", self.noise_floor)? < 0.0 {
            return Err(Error::invalid("noise_floor", Problem::Negative));
        }
        Ok(*self)
    }
}

/// A normalised training set: `n` points of dimension `d`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    n: usize,
    d: usize,
    /// Normalised inputs, row-major n × d.
    inputs: Vec<f64>,
    /// Normalised targets.
    targets: Vec<f64>,
    input_offset: Vec<f64>,
    input_scale: Vec<f64>,
    output_offset: f64,
    output_scale: f64,
}

impl TrainingSet {
    /// Standardise `inputs` (row-major, `d` columns) and `targets` to zero mean and unit
    /// standard deviation, as [`crate::gp::Normalisation::standardise`].
    ///
    /// Errors: `"inputs"` or `"targets"` [`Problem::WrongSize`] (no points, `d` = 0, a
    /// length that is not n·d or n) or [`Problem::NotFinite`].
    pub fn new(inputs: &[f64], targets: &[f64], d: usize) -> Result<Self, Error> {
        let n = check_sizes(inputs, targets, d)?;
        let mut input_offset = vec![0.0; d];
        let mut input_scale = vec![1.0; d];
        for k in 0..d {
            let (m, s) = standardise_values(inputs.iter().skip(k).step_by(d).copied());
            input_offset[k] = m;
            input_scale[k] = s;
        }
        let (output_offset, output_scale) = standardise_values(targets.iter().copied());
        Self::build(
            inputs,
            targets,
            n,
            d,
            input_offset,
            input_scale,
            output_offset,
            output_scale,
        )
    }

    /// Use the given normalisation instead (e.g. offsets 0 and scales 1 for none).
    ///
    /// Errors as [`Self::new`], plus `"input_offset"`/`"input_scale"` of the wrong length
    /// and the checks of [`crate::gp::Normalisation::validated`].
    pub fn with_normalisation(
        inputs: &[f64],
        targets: &[f64],
        d: usize,
        input_offset: &[f64],
        input_scale: &[f64],
        output_offset: f64,
        output_scale: f64,
    ) -> Result<Self, Error> {
        let n = check_sizes(inputs, targets, d)?;
        if input_offset.len() != d {
            return Err(Error::invalid("input_offset", Problem::WrongSize));
        }
        if input_scale.len() != d {
            return Err(Error::invalid("input_scale", Problem::WrongSize));
        }
        for &o in input_offset {
            crate::error::finite("input_offset", o)?;
        }
        for &s in input_scale {
            crate::error::positive("input_scale", s)?;
        }
        crate::error::finite("output_offset", output_offset)?;
        crate::error::positive("output_scale", output_scale)?;
        Self::build(
            inputs,
            targets,
            n,
            d,
            input_offset.to_vec(),
            input_scale.to_vec(),
            output_offset,
            output_scale,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        inputs: &[f64],
        targets: &[f64],
        n: usize,
        d: usize,
        input_offset: Vec<f64>,
        input_scale: Vec<f64>,
        output_offset: f64,
        output_scale: f64,
    ) -> Result<Self, Error> {
        let normalised: Vec<f64> = inputs
            .iter()
            .enumerate()
            .map(|(idx, &v)| (v - input_offset[idx % d]) / input_scale[idx % d])
            .collect();
        let y: Vec<f64> = targets
            .iter()
            .map(|&t| (t - output_offset) / output_scale)
            .collect();
        Ok(TrainingSet {
            n,
            d,
            inputs: normalised,
            targets: y,
            input_offset,
            input_scale,
            output_offset,
            output_scale,
        })
    }

    /// Number of points n.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a training set has at least one point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// Normalised inputs, row-major n × d.
    pub fn normalised_inputs(&self) -> &[f64] {
        &self.inputs
    }

    /// Normalised targets.
    pub fn normalised_targets(&self) -> &[f64] {
        &self.targets
    }

    /// Per-input offsets.
    pub fn input_offset(&self) -> &[f64] {
        &self.input_offset
    }

    /// Per-input scales.
    pub fn input_scale(&self) -> &[f64] {
        &self.input_scale
    }

    /// Output offset.
    pub fn output_offset(&self) -> f64 {
        self.output_offset
    }

    /// Output scale.
    pub fn output_scale(&self) -> f64 {
        self.output_scale
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.inputs[i * self.d..(i + 1) * self.d]
    }
}

fn check_sizes(inputs: &[f64], targets: &[f64], d: usize) -> Result<usize, Error> {
    let n = targets.len();
    if n == 0 {
        return Err(Error::invalid("targets", Problem::WrongSize));
    }
    if d == 0 || n.checked_mul(d) != Some(inputs.len()) {
        return Err(Error::invalid("inputs", Problem::WrongSize));
    }
    for &v in inputs {
        crate::error::finite("inputs", v)?;
    }
    for &v in targets {
        crate::error::finite("targets", v)?;
    }
    Ok(n)
}

/// Kernel hyperparameters in natural (not log) form, normalised units.
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperparameters {
    /// Isotropic (one length scale) or ARD (one per input).
    pub kind: KernelKind,
    /// Signal variance σ_f² > 0.
    pub signal_variance: f64,
    /// Length scales: one for [`KernelKind::Isotropic`], d for [`KernelKind::Ard`].
    pub length_scales: Vec<f64>,
    /// Noise variance σ_n² ≥ 0 (the noise floor is added on top).
    pub noise_variance: f64,
}

impl Hyperparameters {
    /// Isotropic kernel.
    pub fn isotropic(signal_variance: f64, length_scale: f64, noise_variance: f64) -> Self {
        Hyperparameters {
            kind: KernelKind::Isotropic,
            signal_variance,
            length_scales: vec![length_scale],
            noise_variance,
        }
    }

    /// ARD kernel.
    pub fn ard(signal_variance: f64, length_scales: Vec<f64>, noise_variance: f64) -> Self {
        Hyperparameters {
            kind: KernelKind::Ard,
            signal_variance,
            length_scales,
            noise_variance,
        }
    }

    /// Number of log-hyperparameters for this kernel kind and input dimension `d`:
    /// 3 (isotropic) or d + 2 (ARD).
    pub fn num_log_parameters(kind: KernelKind, d: usize) -> usize {
        match kind {
            KernelKind::Isotropic => 3,
            KernelKind::Ard => d + 2,
        }
    }

    /// θ = [log σ_f², log ℓ…, log σ_n²] (σ_n² must be > 0 for a finite logarithm).
    pub fn to_log(&self) -> Vec<f64> {
        let mut theta = Vec::with_capacity(self.length_scales.len() + 2);
        theta.push(self.signal_variance.ln());
        theta.extend(self.length_scales.iter().map(|l| l.ln()));
        theta.push(self.noise_variance.ln());
        theta
    }

    /// Inverse of [`Self::to_log`]. Errors: `"theta"` [`Problem::WrongSize`] or
    /// [`Problem::NotFinite`].
    pub fn from_log(kind: KernelKind, d: usize, theta: &[f64]) -> Result<Self, Error> {
        if theta.len() != Self::num_log_parameters(kind, d) {
            return Err(Error::invalid("theta", Problem::WrongSize));
        }
        for &t in theta {
            crate::error::finite("theta", t)?;
        }
        let m = theta.len();
        Ok(Hyperparameters {
            kind,
            signal_variance: theta[0].exp(),
            length_scales: theta[1..m - 1].iter().map(|t| t.exp()).collect(),
            noise_variance: theta[m - 1].exp(),
        })
    }

    /// The length scales expanded to one per input (d of them).
    fn expanded(&self, d: usize) -> Result<Vec<f64>, Error> {
        let field = match self.kind {
            KernelKind::Isotropic => "length_scale",
            KernelKind::Ard => "length_scales",
        };
        let expected = match self.kind {
            KernelKind::Isotropic => 1,
            KernelKind::Ard => d,
        };
        if self.length_scales.len() != expected {
            return Err(Error::invalid(field, Problem::WrongSize));
        }
        for &l in &self.length_scales {
            crate::error::positive(field, l)?;
        }
        crate::error::positive("signal_variance", self.signal_variance)?;
        if crate::error::finite("noise_variance", self.noise_variance)? < 0.0 {
            return Err(Error::invalid("noise_variance", Problem::Negative));
        }
        Ok(match self.kind {
            KernelKind::Isotropic => vec![self.length_scales[0]; d],
            KernelKind::Ard => self.length_scales.clone(),
        })
    }
}

/// The factored kernel matrix of a training set.
struct Factored {
    /// K without noise or jitter.
    kernel: Mat<f64>,
    llt: Llt<f64>,
    alpha: Col<f64>,
    jitter: f64,
    /// Effective noise variance σ_n² + noise_floor.
    noise: f64,
    length_scales: Vec<f64>,
}

fn factor(
    set: &TrainingSet,
    hyper: &Hyperparameters,
    options: &TrainOptions,
) -> Result<Factored, TrainError> {
    let options = options.validated()?;
    let ell = hyper.expanded(set.d)?;
    let n = set.n;
    let sf2 = hyper.signal_variance;
    let noise = hyper.noise_variance + options.noise_floor;
    // Fill the lower triangle with the same expression as the core, then mirror it.
    let mut kernel = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in j..n {
            let kij = squared_exponential(sf2, set.row(i), set.row(j), &ell);
            kernel[(i, j)] = kij;
            kernel[(j, i)] = kij;
        }
    }
    let mut largest_jitter = 0.0;
    for jitter in jitter_schedule(sf2) {
        largest_jitter = jitter;
        let mut ky = kernel.clone();
        for j in 0..n {
            ky[(j, j)] += noise + jitter;
        }
        let Ok(llt) = Llt::new(ky.as_ref(), Side::Lower) else {
            continue;
        };
        let floor = pivot_floor::<f64>(n, sf2 + noise + jitter);
        let l = llt.L();
        if !(0..n).all(|j| l[(j, j)] * l[(j, j)] > floor) {
            continue;
        }
        let mut alpha = Col::<f64>::from_fn(n, |i| set.targets[i]);
        llt.solve_in_place(&mut alpha);
        return Ok(Factored {
            kernel,
            llt,
            alpha,
            jitter,
            noise,
            length_scales: ell,
        });
    }
    Err(TrainError::KernelNotPositiveDefinite { largest_jitter })
}

const LOG_2PI: f64 = 1.837_877_066_409_345_5; // ln(2π)

fn lml_of(set: &TrainingSet, f: &Factored) -> f64 {
    let n = set.n;
    let fit: f64 = (0..n).map(|i| set.targets[i] * f.alpha[i]).sum();
    let l = f.llt.L();
    let log_det: f64 = (0..n).map(|j| l[(j, j)].ln()).sum::<f64>() * 2.0;
    -0.5 * (fit + log_det + n as f64 * LOG_2PI)
}

/// Log marginal likelihood of the normalised targets (eq. 45, corrected):
/// log p(ỹ | X, θ) = −½ (ỹᵀ K_y⁻¹ ỹ + log det K_y + n log 2π),
/// K_y = K + (σ_n² + noise_floor + jitter) I, through one Cholesky factorisation.
pub fn log_marginal_likelihood(
    set: &TrainingSet,
    hyper: &Hyperparameters,
    options: &TrainOptions,
) -> Result<f64, TrainError> {
    let f = factor(set, hyper, options)?;
    Ok(lml_of(set, &f))
}

/// Log marginal likelihood and its gradient with respect to θ ([`Hyperparameters::to_log`]):
///
/// ∂/∂θ_p = ½ tr((α αᵀ − K_y⁻¹) ∂K_y/∂θ_p), with ∂K/∂log σ_f² = K,
/// ∂K_ij/∂log ℓ_k = K_ij (x̃_ik − x̃_jk)² / ℓ_k² (summed over k for the isotropic kernel),
/// ∂K_y/∂log σ_n² = σ_n² I (the noise floor and the jitter are constants).
///
/// The gradient is analytic even when σ_n² is tiny, but needs σ_n² > 0 to be meaningful
/// in log form.
pub fn log_marginal_likelihood_and_gradient(
    set: &TrainingSet,
    hyper: &Hyperparameters,
    options: &TrainOptions,
) -> Result<(f64, Vec<f64>), TrainError> {
    let f = factor(set, hyper, options)?;
    let lml = lml_of(set, &f);
    let (n, d) = (set.n, set.d);
    // K_y⁻¹ for the trace term, formed column by column from the Cholesky factor by two
    // triangular solves against the identity (no general matrix inverse). O(n³), done once
    // per gradient; the trace terms below are then O(n² d).
    let mut ky_inv = Mat::<f64>::identity(n, n);
    f.llt.solve_in_place(&mut ky_inv);

    let num_ell = match hyper.kind {
        KernelKind::Isotropic => 1,
        KernelKind::Ard => d,
    };
    let mut grad = vec![0.0; num_ell + 2];
    let ell = &f.length_scales;
    // Sum over the full matrix using symmetry: off-diagonal terms count twice.
    for j in 0..n {
        for i in j..n {
            let weight = if i == j { 1.0 } else { 2.0 };
            let a = (f.alpha[i] * f.alpha[j] - ky_inv[(i, j)]) * weight;
            let kij = f.kernel[(i, j)];
            grad[0] += a * kij;
            if i != j {
                let (xi, xj) = (set.row(i), set.row(j));
                for k in 0..d {
                    let r = (xi[k] - xj[k]) / ell[k];
                    let slot = if num_ell == 1 { 1 } else { 1 + k };
                    grad[slot] += a * kij * r * r;
                }
            } else {
                grad[num_ell + 1] += a * hyper.noise_variance;
            }
        }
    }
    for g in &mut grad {
        *g *= 0.5;
    }
    Ok((lml, grad))
}

/// Everything [`crate::gp::GaussianProcess::from_parts`] needs, for any n and d (row-major
/// storage). Convert with [`Posterior::to_model_parts`] or
/// [`Posterior::to_gaussian_process`].
#[derive(Debug, Clone, PartialEq)]
pub struct Posterior {
    /// Number of points n.
    pub n: usize,
    /// Input dimension d.
    pub d: usize,
    /// Normalised inputs, row-major n × d.
    pub inputs: Vec<f64>,
    /// Lower Cholesky factor of K_y, row-major n × n, exactly zero above the diagonal.
    pub cholesky_factor: Vec<f64>,
    /// α = K_y⁻¹ ỹ.
    pub alpha: Vec<f64>,
    /// Isotropic or ARD.
    pub kind: KernelKind,
    /// σ_f².
    pub signal_variance: f64,
    /// Length scales expanded to one per input (all equal for the isotropic kernel).
    pub length_scales: Vec<f64>,
    /// Effective noise variance σ_n² + noise_floor.
    pub noise_variance: f64,
    /// Jitter used.
    pub jitter: f64,
    /// Per-input offsets.
    pub input_offset: Vec<f64>,
    /// Per-input scales.
    pub input_scale: Vec<f64>,
    /// Output offset.
    pub output_offset: f64,
    /// Output scale.
    pub output_scale: f64,
    /// Log marginal likelihood at these hyperparameters.
    pub log_marginal_likelihood: f64,
}

/// Factor K_y for `hyper` and return the posterior parts.
pub fn posterior(
    set: &TrainingSet,
    hyper: &Hyperparameters,
    options: &TrainOptions,
) -> Result<Posterior, TrainError> {
    let f = factor(set, hyper, options)?;
    let lml = lml_of(set, &f);
    let n = set.n;
    let l = f.llt.L();
    let mut chol = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            chol[i * n + j] = l[(i, j)];
        }
    }
    Ok(Posterior {
        n,
        d: set.d,
        inputs: set.inputs.clone(),
        cholesky_factor: chol,
        alpha: (0..n).map(|i| f.alpha[i]).collect(),
        kind: hyper.kind,
        signal_variance: hyper.signal_variance,
        length_scales: f.length_scales.clone(),
        noise_variance: f.noise,
        jitter: f.jitter,
        input_offset: set.input_offset.clone(),
        input_scale: set.input_scale.clone(),
        output_offset: set.output_offset,
        output_scale: set.output_scale,
        log_marginal_likelihood: lml,
    })
}

impl Posterior {
    /// The parts as fixed-size arrays for the core, converted to `T` (rounded for `f32`).
    /// Errors: `"inputs"` [`Problem::WrongSize`] when n ≠ N or d ≠ D.
    pub fn to_model_parts<T: Real, const N: usize, const D: usize>(
        &self,
    ) -> Result<ModelParts<T, N, D>, Error> {
        if self.n != N || self.d != D || self.inputs.len() != N * D {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        if self.cholesky_factor.len() != N * N {
            return Err(Error::invalid("cholesky_factor", Problem::WrongSize));
        }
        if self.alpha.len() != N {
            return Err(Error::invalid("alpha", Problem::WrongSize));
        }
        if self.length_scales.len() != D {
            return Err(Error::invalid("length_scales", Problem::WrongSize));
        }
        if self.input_offset.len() != D || self.input_scale.len() != D {
            return Err(Error::invalid("input_offset", Problem::WrongSize));
        }
        let cv = |x: f64| -> T { nalgebra::convert(x) };
        let kernel = match self.kind {
            KernelKind::Isotropic => {
                let Some(&l) = self.length_scales.first() else {
                    return Err(Error::invalid("length_scales", Problem::WrongSize));
                };
                Kernel::Isotropic {
                    length_scale: cv(l),
                }
            }
            KernelKind::Ard => Kernel::Ard {
                length_scales: SVector::from_fn(|k, _| cv(self.length_scales[k])),
            },
        };
        Ok(ModelParts {
            inputs: core::array::from_fn(|i| core::array::from_fn(|k| cv(self.inputs[i * D + k]))),
            cholesky_factor: SMatrix::from_fn(|i, j| cv(self.cholesky_factor[i * N + j])),
            alpha: SVector::from_fn(|i, _| cv(self.alpha[i])),
            hyperparameters: CoreHyperparameters {
                kernel,
                signal_variance: cv(self.signal_variance),
                noise_variance: cv(self.noise_variance),
            },
            normalisation: Normalisation {
                input_offset: SVector::from_fn(|k, _| cv(self.input_offset[k])),
                input_scale: SVector::from_fn(|k, _| cv(self.input_scale[k])),
                output_offset: cv(self.output_offset),
                output_scale: cv(self.output_scale),
            },
            jitter: cv(self.jitter),
        })
    }

    /// [`Self::to_model_parts`] then [`crate::gp::GaussianProcess::from_parts`].
    pub fn to_gaussian_process<T: Real, const N: usize, const D: usize>(
        &self,
    ) -> Result<GaussianProcess<T, N, D>, Error> {
        GaussianProcess::from_parts(&self.to_model_parts::<T, N, D>()?)
    }
}
