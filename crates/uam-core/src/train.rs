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
    Normalisation, jitter_schedule, pivot_floor, standardise_values,
};
use faer::linalg::solvers::{Llt, Solve};
use faer::{Col, Mat, Side};
use nalgebra::SVector;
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
    /// K without noise or jitter (lower triangle only).
    kernel: Mat<f64>,
    /// x̃_ik / ℓ_k, row k (n values) per input.
    by_input: Vec<f64>,
    llt: Llt<f64>,
    alpha: Col<f64>,
    jitter: f64,
    /// Effective noise variance σ_n² + noise_floor.
    noise: f64,
    length_scales: Vec<f64>,
}

/// x̃_ik / ℓ_k stored by input: row k holds the n values of input k.
fn scaled_by_input(set: &TrainingSet, ell: &[f64]) -> Vec<f64> {
    let (n, d) = (set.n, set.d);
    let mut out = vec![0.0; n * d];
    for i in 0..n {
        for (k, (&x, &l)) in set.row(i).iter().zip(ell).enumerate() {
            out[k * n + i] = x / l;
        }
    }
    out
}

/// Σ a_i b_i with four partial sums (vectorises, and is not a long dependency chain).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for q in 0..4 {
            acc[q] += x[q] * y[q];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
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
    // Lower triangle of K only (the factorisation and the gradient read no more), one
    // column at a time over contiguous storage so that the loops vectorise:
    // K_ij = σ_f² exp(−½ Σ_k (x̃_ik/ℓ_k − x̃_jk/ℓ_k)²).
    let by_input = scaled_by_input(set, &ell);
    let mut kernel = Mat::<f64>::zeros(n, n);
    let arch = faer::traits::pulp::Arch::new();
    arch.dispatch(
        #[inline(always)]
        || {
            for j in 0..n {
                let col = &mut kernel.col_as_slice_mut(j)[j..];
                for row in by_input.chunks_exact(n) {
                    let uj = row[j];
                    for (c, &ui) in col.iter_mut().zip(&row[j..]) {
                        let diff = ui - uj;
                        *c += diff * diff;
                    }
                }
                for c in col.iter_mut() {
                    *c = sf2 * (-0.5 * *c).exp_nonpositive();
                }
            }
        },
    );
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
            by_input,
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
    Ok((lml_of(set, &f), gradient_of(set, hyper, &f)))
}

/// The gradient of [`log_marginal_likelihood_and_gradient`] from the factored K_y.
fn gradient_of(set: &TrainingSet, hyper: &Hyperparameters, f: &Factored) -> Vec<f64> {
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
    // Per input k: Σ_ij A_ij K_ij (u_ik − u_jk)² with A = α αᵀ − K_y⁻¹ and u = x̃/ℓ,
    // summed over the lower triangle (off-diagonal terms twice; the diagonal adds nothing
    // to the length-scale terms).
    let mut per_input = vec![0.0; d];
    let mut grad_sf2 = 0.0;
    let mut grad_noise = 0.0;
    let mut t = vec![0.0; n];
    let by_input = &f.by_input;
    let alpha_all: Vec<f64> = (0..n).map(|i| f.alpha[i]).collect();
    let arch = faer::traits::pulp::Arch::new();
    arch.dispatch(
        #[inline(always)]
        || {
            for j in 0..n {
                let kcol = &f.kernel.col_as_slice(j)[j..];
                let icol = &ky_inv.col_as_slice(j)[j..];
                let aj = f.alpha[j];
                let alpha = &alpha_all[j..];
                let t = &mut t[j..];
                for (((ti, &k), &inv), &ai) in t.iter_mut().zip(kcol).zip(icol).zip(alpha) {
                    *ti = 2.0 * (ai * aj - inv) * k;
                }
                // Diagonal: weight 1, not 2.
                let a_jj = aj * aj - icol[0];
                t[0] = a_jj * kcol[0];
                grad_noise += a_jj;
                grad_sf2 += t.iter().sum::<f64>();
                for (g, row) in per_input.iter_mut().zip(by_input.chunks_exact(n)) {
                    let uj = row[j];
                    let mut acc = 0.0;
                    for (&ti, &ui) in t.iter().zip(&row[j..]) {
                        let diff = ui - uj;
                        acc += ti * diff * diff;
                    }
                    *g += acc;
                }
            }
        },
    );
    let mut grad = Vec::with_capacity(num_ell + 2);
    grad.push(0.5 * grad_sf2);
    if num_ell == 1 {
        grad.push(0.5 * per_input.iter().sum::<f64>());
    } else {
        grad.extend(per_input.iter().map(|g| 0.5 * g));
    }
    grad.push(0.5 * grad_noise * hyper.noise_variance);
    grad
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
    /// The core model of capacity `CAP` and `D` input slots holding this posterior,
    /// converted to `T` (rounded for `f32`) and validated by
    /// [`crate::gp::GaussianProcess::from_parts`]. With d < D the unused input slots are
    /// padded (input 0, length scale 1, offset 0, scale 1) and not used.
    ///
    /// Errors: `"inputs"` [`Problem::WrongSize`] when n > CAP or d > D (or the stored
    /// vectors disagree with n and d), then whatever `from_parts` reports.
    pub fn to_gaussian_process<T: Real, const CAP: usize, const D: usize>(
        &self,
    ) -> Result<GaussianProcess<T, CAP, D>, Error> {
        let (n, d) = (self.n, self.d);
        if n > CAP || d > D || d == 0 || self.inputs.len() != n * d {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        if self.cholesky_factor.len() != n * n {
            return Err(Error::invalid("cholesky_factor", Problem::WrongSize));
        }
        if self.alpha.len() != n {
            return Err(Error::invalid("alpha", Problem::WrongSize));
        }
        if self.length_scales.len() != d {
            return Err(Error::invalid("length_scales", Problem::WrongSize));
        }
        if self.input_offset.len() != d || self.input_scale.len() != d {
            return Err(Error::invalid("input_offset", Problem::WrongSize));
        }
        let cv = |x: f64| -> T { nalgebra::convert(x) };
        let padded = |v: &[f64], pad: f64| {
            SVector::<T, D>::from_fn(|k, _| cv(v.get(k).copied().unwrap_or(pad)))
        };
        let kernel = match self.kind {
            KernelKind::Isotropic => Kernel::Isotropic {
                length_scale: cv(self.length_scales[0]),
            },
            KernelKind::Ard => Kernel::Ard {
                length_scales: padded(&self.length_scales, 1.0),
            },
        };
        let inputs: Vec<[T; D]> = self
            .inputs
            .chunks_exact(d)
            .map(|row| core::array::from_fn(|k| cv(row.get(k).copied().unwrap_or(0.0))))
            .collect();
        let cholesky: Vec<T> = self.cholesky_factor.iter().map(|&v| cv(v)).collect();
        let alpha: Vec<T> = self.alpha.iter().map(|&v| cv(v)).collect();
        GaussianProcess::from_parts(&ModelParts {
            dim: d,
            inputs: &inputs,
            cholesky_factor: &cholesky,
            alpha: &alpha,
            hyperparameters: CoreHyperparameters {
                kernel,
                signal_variance: cv(self.signal_variance),
                noise_variance: cv(self.noise_variance),
            },
            normalisation: Normalisation {
                input_offset: padded(&self.input_offset, 0.0),
                input_scale: padded(&self.input_scale, 1.0),
                output_offset: cv(self.output_offset),
                output_scale: cv(self.output_scale),
            },
            jitter: cv(self.jitter),
        })
    }
}

// ---------------------------------------------------------------- fast prediction, any n

/// Posterior prediction for any number of training points, from a [`Posterior`]: one
/// point (no allocation) or many (blocked, vectorised, the variance by one blocked
/// triangular solve per block). The same formulas as [`crate::gp::GaussianProcess`]:
/// mean = output_offset + Σ_i w_i exp(−|z* − z_i|²) with z = x̃ / (√2 ℓ) and
/// w = output_scale · σ_f² · α; latent variance output_scale² · (σ_f² − |L⁻¹ k*|²) clipped
/// at zero; predictive variance adds output_scale² · σ_n² (σ_n² the effective noise
/// variance, floor included; the jitter is not noise). The exponential is
/// [`crate::Real::exp_nonpositive`] (the core's), so results agree with the core model to about 1e-15 relative.
#[derive(Debug, Clone)]
pub struct Predictor {
    n: usize,
    d: usize,
    /// Scaled training inputs by input: row k (n values) holds z_ik for every point i.
    by_input: Vec<f64>,
    /// Scaled training inputs by point, row-major n × d.
    by_point: Vec<f64>,
    input_offset: Vec<f64>,
    /// 1 / (√2 · input_scale · ℓ).
    query_scale: Vec<f64>,
    weights: Vec<f64>,
    /// L, column-major.
    cholesky_cols: Vec<f64>,
    inv_diagonal: Vec<f64>,
    cholesky: Mat<f64>,
    signal_variance: f64,
    noise_variance: f64,
    output_offset: f64,
    output_scale: f64,
    arch: faer::traits::pulp::Arch,
}

/// Queries per block in [`Predictor::predict`]: the block's kernel matrix (n × 128
/// values) stays in cache.
const BLOCK: usize = 128;

impl Predictor {
    /// Precompute the scaled inputs and weights of `post`.
    ///
    /// Errors: a wrong-sized part (`"inputs"`, `"cholesky_factor"`, `"alpha"`,
    /// `"length_scales"`, `"input_offset"`, `"input_scale"` [`Problem::WrongSize`]), or
    /// `"cholesky_factor"` with a non-positive diagonal.
    pub fn new(post: &Posterior) -> Result<Self, Error> {
        let (n, d) = (post.n, post.d);
        if n == 0 || d == 0 || post.inputs.len() != n * d {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        if post.cholesky_factor.len() != n * n {
            return Err(Error::invalid("cholesky_factor", Problem::WrongSize));
        }
        if post.alpha.len() != n {
            return Err(Error::invalid("alpha", Problem::WrongSize));
        }
        if post.length_scales.len() != d {
            return Err(Error::invalid("length_scales", Problem::WrongSize));
        }
        if post.input_offset.len() != d {
            return Err(Error::invalid("input_offset", Problem::WrongSize));
        }
        if post.input_scale.len() != d {
            return Err(Error::invalid("input_scale", Problem::WrongSize));
        }
        let root_two = std::f64::consts::SQRT_2;
        let ell = &post.length_scales;
        let by_point: Vec<f64> = (0..n * d)
            .map(|idx| post.inputs[idx] / (root_two * ell[idx % d]))
            .collect();
        let mut by_input = vec![0.0; n * d];
        for i in 0..n {
            for k in 0..d {
                by_input[k * n + i] = by_point[i * d + k];
            }
        }
        let query_scale = (0..d)
            .map(|k| 1.0 / (root_two * ell[k] * post.input_scale[k]))
            .collect();
        let weights = post
            .alpha
            .iter()
            .map(|a| a * (post.signal_variance * post.output_scale))
            .collect();
        let cholesky = Mat::<f64>::from_fn(n, n, |i, j| {
            if i >= j {
                post.cholesky_factor[i * n + j]
            } else {
                0.0
            }
        });
        let mut cholesky_cols = vec![0.0; n * n];
        for j in 0..n {
            for i in j..n {
                cholesky_cols[j * n + i] = post.cholesky_factor[i * n + j];
            }
        }
        let mut inv_diagonal = Vec::with_capacity(n);
        for j in 0..n {
            let l = crate::error::positive("cholesky_factor", post.cholesky_factor[j * n + j])?;
            inv_diagonal.push(1.0 / l);
        }
        Ok(Predictor {
            n,
            d,
            by_input,
            by_point,
            input_offset: post.input_offset.clone(),
            query_scale,
            weights,
            cholesky_cols,
            inv_diagonal,
            cholesky,
            signal_variance: post.signal_variance,
            noise_variance: post.noise_variance,
            output_offset: post.output_offset,
            output_scale: post.output_scale,
            arch: faer::traits::pulp::Arch::new(),
        })
    }

    /// Number of training points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a model has at least one training point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.d
    }

    /// z* = (x − input_offset) / (√2 · input_scale · ℓ) into `z`.
    #[inline(always)]
    fn scale_query(&self, x: &[f64], z: &mut [f64]) {
        for (((zk, &xk), &o), &s) in z
            .iter_mut()
            .zip(x)
            .zip(&self.input_offset)
            .zip(&self.query_scale)
        {
            *zk = (xk - o) * s;
        }
    }

    /// exp(−|z* − z_i|²) for every training point i, into `out` (length n).
    #[inline(always)]
    fn unit_kernel_one(&self, x: &[f64], out: &mut [f64]) {
        let d = self.d;
        let mut z = vec![0.0; d];
        self.scale_query(x, &mut z);
        for (o, zi) in out.iter_mut().zip(self.by_point.chunks_exact(d)) {
            let mut s = 0.0;
            for (a, b) in z.iter().zip(zi) {
                let diff = a - b;
                s += diff * diff;
            }
            *o = (-s).exp_nonpositive();
        }
    }

    /// Posterior mean at one raw point `x` (length d; not checked, see
    /// [`Self::checked_one`]).
    pub fn mean_one(&self, x: &[f64]) -> f64 {
        let d = self.d;
        let mut z = [0.0f64; 16];
        let mut acc = 0.0;
        if d <= z.len() {
            self.scale_query(x, &mut z[..d]);
            for (zi, &w) in self.by_point.chunks_exact(d).zip(&self.weights) {
                let mut s = 0.0;
                for (a, b) in z[..d].iter().zip(zi) {
                    let diff = a - b;
                    s += diff * diff;
                }
                acc += w * (-s).exp_nonpositive();
            }
        } else {
            let mut e = vec![0.0; self.n];
            self.unit_kernel_one(x, &mut e);
            acc = e.iter().zip(&self.weights).map(|(e, w)| e * w).sum();
        }
        self.output_offset + acc
    }

    /// Posterior mean and variance (of the given kind) at one raw point `x` (length d;
    /// not checked). Allocates one vector of length n.
    pub fn mean_and_variance_one(&self, x: &[f64], kind: crate::gp::VarianceKind) -> (f64, f64) {
        let n = self.n;
        let mut v = vec![0.0; n];
        self.unit_kernel_one(x, &mut v);
        let mut acc = 0.0;
        for (vi, &w) in v.iter_mut().zip(&self.weights) {
            acc += w * *vi;
            *vi *= self.signal_variance;
        }
        // Forward substitution L v = k*, column by column.
        let mut vtv = 0.0;
        for j in 0..n {
            let vj = v[j] * self.inv_diagonal[j];
            v[j] = vj;
            vtv += vj * vj;
            let col = &self.cholesky_cols[j * n..(j + 1) * n];
            for (vi, &l) in v[j + 1..].iter_mut().zip(&col[j + 1..]) {
                *vi -= l * vj;
            }
        }
        (self.output_offset + acc, self.finish_variance(vtv, kind))
    }

    #[inline(always)]
    fn finish_variance(&self, vtv: f64, kind: crate::gp::VarianceKind) -> f64 {
        let mut var = (self.signal_variance - vtv).max(0.0);
        if kind == crate::gp::VarianceKind::Predictive {
            var += self.noise_variance;
        }
        var * self.output_scale * self.output_scale
    }

    /// Check `x` (length d, finite; field `"x"`).
    pub fn checked_one(&self, x: &[f64]) -> Result<(), Error> {
        if x.len() != self.d {
            return Err(Error::invalid("x", Problem::WrongSize));
        }
        for &v in x {
            crate::error::finite("x", v)?;
        }
        Ok(())
    }

    /// Predict at `m` raw points (`inputs` row-major m × d): the means into `mean`
    /// (length m) and, when `variance` is given, the variances of the given kind into its
    /// slice (length m). Inputs are not checked for finiteness (NaN in, NaN out).
    ///
    /// Errors: `"inputs"`, `"mean"` or `"variance"` [`Problem::WrongSize`].
    pub fn predict(
        &self,
        inputs: &[f64],
        mean: &mut [f64],
        variance: Option<(&mut [f64], crate::gp::VarianceKind)>,
    ) -> Result<(), Error> {
        let (n, d) = (self.n, self.d);
        let m = mean.len();
        if m.checked_mul(d) != Some(inputs.len()) {
            return Err(Error::invalid("inputs", Problem::WrongSize));
        }
        let mut variance = variance;
        if let Some((v, _)) = &variance {
            if v.len() != m {
                return Err(Error::invalid("variance", Problem::WrongSize));
            }
        }
        let mut kernel = Mat::<f64>::zeros(n, BLOCK.min(m.max(1)));
        let mut z = vec![0.0; d];
        let mut start = 0;
        while start < m {
            let b = BLOCK.min(m - start);
            let rows = &inputs[start * d..(start + b) * d];
            // Kernel block, column q = query start + q; compiled for the best SIMD level.
            self.arch.dispatch(
                #[inline(always)]
                || {
                    for q in 0..b {
                        let x = &rows[q * d..(q + 1) * d];
                        self.scale_query(x, &mut z);
                        let col = kernel.col_as_slice_mut(q);
                        col.fill(0.0);
                        for (&zk, row) in z.iter().zip(self.by_input.chunks_exact(n)) {
                            for (c, &zi) in col.iter_mut().zip(row) {
                                let diff = zk - zi;
                                *c += diff * diff;
                            }
                        }
                        for c in col.iter_mut() {
                            *c = (-*c).exp_nonpositive();
                        }
                        let acc = dot(col, &self.weights);
                        mean[start + q] = self.output_offset + acc;
                    }
                },
            );
            if let Some((var, kind)) = variance.as_mut() {
                let sf2 = self.signal_variance;
                for q in 0..b {
                    for c in kernel.col_as_slice_mut(q) {
                        *c *= sf2;
                    }
                }
                faer::linalg::triangular_solve::solve_lower_triangular_in_place(
                    self.cholesky.as_ref(),
                    kernel.as_mut().subcols_mut(0, b),
                    faer::Par::Seq,
                );
                for q in 0..b {
                    let col = kernel.col_as_slice(q);
                    let vtv: f64 = col.iter().map(|v| v * v).sum();
                    var[start + q] = self.finish_variance(vtv, *kind);
                }
            }
            start += b;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------- bounded optimisation

/// Options of [`minimize_box`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxLbfgsOptions {
    /// Number of (s, y) pairs kept for the inverse-Hessian approximation (≥ 1).
    pub memory: usize,
    /// Stop when the infinity norm of the projected gradient is at most this (as scipy's
    /// L-BFGS-B `pgtol`/`gtol`).
    pub gradient_tolerance: f64,
    /// Stop when (f_k − f_{k+1}) ≤ this · max(|f_k|, |f_{k+1}|, 1) (as scipy's `ftol`).
    pub relative_decrease_tolerance: f64,
    /// Largest number of iterations (accepted steps).
    pub max_iterations: usize,
    /// Largest number of objective evaluations.
    pub max_evaluations: usize,
}

impl Default for BoxLbfgsOptions {
    /// m = 10, gradient 1e-6, relative decrease 1e-10, 1000 iterations, 15 000
    /// evaluations.
    fn default() -> Self {
        BoxLbfgsOptions {
            memory: 10,
            gradient_tolerance: 1e-6,
            relative_decrease_tolerance: 1e-10,
            max_iterations: 1000,
            max_evaluations: 15_000,
        }
    }
}

impl BoxLbfgsOptions {
    fn validated(&self) -> Result<Self, Error> {
        if self.memory == 0 {
            return Err(Error::invalid("memory", Problem::OutOfRange));
        }
        if crate::error::finite("gradient_tolerance", self.gradient_tolerance)? < 0.0 {
            return Err(Error::invalid("gradient_tolerance", Problem::Negative));
        }
        let ftol = crate::error::finite(
            "relative_decrease_tolerance",
            self.relative_decrease_tolerance,
        )?;
        if ftol < 0.0 {
            return Err(Error::invalid(
                "relative_decrease_tolerance",
                Problem::Negative,
            ));
        }
        if self.max_evaluations == 0 {
            return Err(Error::invalid("max_evaluations", Problem::OutOfRange));
        }
        Ok(*self)
    }
}

/// Why [`minimize_box`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The projected gradient is within [`BoxLbfgsOptions::gradient_tolerance`].
    ProjectedGradient,
    /// The relative decrease of the last step is within
    /// [`BoxLbfgsOptions::relative_decrease_tolerance`].
    RelativeDecrease,
    /// [`BoxLbfgsOptions::max_iterations`] reached.
    MaxIterations,
    /// [`BoxLbfgsOptions::max_evaluations`] reached.
    MaxEvaluations,
    /// No step along the steepest-descent path decreased the objective enough (the
    /// point is a minimiser to the precision of the objective, usually).
    LineSearchFailed,
}

impl Termination {
    /// True for the two convergence tests.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Termination::ProjectedGradient | Termination::RelativeDecrease
        )
    }

    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Termination::ProjectedGradient => "converged: projected gradient below tolerance",
            Termination::RelativeDecrease => "converged: relative decrease below tolerance",
            Termination::MaxIterations => "stopped: maximum number of iterations",
            Termination::MaxEvaluations => "stopped: maximum number of evaluations",
            Termination::LineSearchFailed => "stopped: line search found no decrease",
        }
    }
}

/// The end point of [`minimize_box`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The best point found (within the bounds).
    pub x: Vec<f64>,
    /// f(x).
    pub value: f64,
    /// ∇f(x).
    pub gradient: Vec<f64>,
    /// Accepted steps.
    pub iterations: usize,
    /// Objective values computed ([`Objective::value`]).
    pub evaluations: usize,
    /// Gradients computed ([`Objective::gradient`]): at the start and at accepted points
    /// only, never at a rejected trial.
    pub gradient_evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

/// What [`minimize_box`] minimises: f(x), and ∇f at the point last valued. A trial point of
/// the line search that is rejected needs only f, so the two are asked for separately.
pub trait Objective {
    /// The error of an evaluation (invalid inputs of [`minimize_box`] are [`Error`]s).
    type Error: From<Error>;
    /// f(x).
    fn value(&mut self, x: &[f64]) -> Result<f64, Self::Error>;
    /// ∇f(x), asked for only right after a successful [`Objective::value`] at the same x,
    /// so that an implementation may reuse what that call computed.
    fn gradient(&mut self, x: &[f64]) -> Result<Vec<f64>, Self::Error>;
}

/// An [`Objective`] from a function that returns f(x) and ∇f(x) together (the gradient is
/// kept from the value call).
pub struct ValueAndGradient<F> {
    function: F,
    gradient: Vec<f64>,
}

impl<F> fmt::Debug for ValueAndGradient<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ValueAndGradient")
            .field("gradient", &self.gradient)
            .finish_non_exhaustive()
    }
}

impl<F> ValueAndGradient<F> {
    /// Wrap `function(x) -> (f(x), ∇f(x))`.
    pub fn new(function: F) -> Self {
        ValueAndGradient {
            function,
            gradient: Vec::new(),
        }
    }
}

impl<E: From<Error>, F: FnMut(&[f64]) -> Result<(f64, Vec<f64>), E>> Objective
    for ValueAndGradient<F>
{
    type Error = E;
    fn value(&mut self, x: &[f64]) -> Result<f64, E> {
        let (f, g) = (self.function)(x)?;
        self.gradient = g;
        Ok(f)
    }
    fn gradient(&mut self, _x: &[f64]) -> Result<Vec<f64>, E> {
        Ok(core::mem::take(&mut self.gradient))
    }
}

/// ∇f at a point just valued, if it has the right length and is finite.
fn checked_gradient<O: Objective>(objective: &mut O, x: &[f64]) -> Option<Vec<f64>> {
    objective
        .gradient(x)
        .ok()
        .filter(|g| g.len() == x.len() && g.iter().all(|v| v.is_finite()))
}

/// Infinity norm of the projected gradient, as scipy's L-BFGS-B (`projgr`): each
/// component is clipped to the distance to the bound it points towards.
fn projected_gradient_norm(x: &[f64], g: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    let mut norm = 0.0f64;
    for i in 0..x.len() {
        let gi = if g[i] < 0.0 {
            g[i].max(x[i] - upper[i])
        } else {
            g[i].min(x[i] - lower[i])
        };
        norm = norm.max(gi.abs());
    }
    norm
}

/// Σ a_i b_i over the free variables.
fn free_dot(free: &[bool], a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..free.len() {
        if free[i] {
            s += a[i] * b[i];
        }
    }
    s
}

/// Minimise `objective` within the box `lower ≤ x ≤ upper` from `x0` (projected onto the
/// box) by a projected L-BFGS method.
///
/// The method is the projected quasi-Newton idea of Bertsekas (1982, "Projected Newton
/// methods for optimization problems with simple constraints", SIAM J. Control Optim.
/// 20(2)) with the limited-memory BFGS matrix of Nocedal (1980) — a simpler relative of
/// L-BFGS-B (Byrd, Lu, Nocedal & Zhu 1995, SIAM J. Sci. Comput. 16(5)), which uses a
/// generalised Cauchy point instead of a fixed active set. Each iteration:
///
/// 1. stop if the infinity norm of the projected gradient is within
///    [`BoxLbfgsOptions::gradient_tolerance`];
/// 2. hold fixed the variables at a bound whose gradient pushes outward; on the other
///    (free) variables, d = −H g by the two-loop recursion with the last
///    [`BoxLbfgsOptions::memory`] pairs (s, y) restricted to the free variables (pairs
///    with no positive curvature there are skipped) and H₀ = γI, γ = sᵀy / yᵀy of the
///    newest pair. Without pairs (the first iteration, or after the memory was dropped)
///    d = P(x − g) − x, the projected-gradient step in the unit metric (the direction
///    to L-BFGS-B's first Cauchy point); d = −g on the free variables when the
///    quasi-Newton direction is not a descent direction;
/// 3. backtrack along the projected path x(α) = P(x + α d) from α = 1 (from
///    min(1, 1/‖d‖₂) when the memory was dropped later) until the Armijo condition
///    f(x(α)) ≤ f(x) + 10⁻⁴ ∇f(x)ᵀ(x(α) − x) holds (safeguarded quadratic interpolation,
///    α shrinks by a factor in [0.1, 0.5]) — or, when the first trial is accepted but the
///    slope along the path there is still below 0.9 times the initial slope (the
///    curvature condition of Wolfe), doubles α while f keeps decreasing. The first
///    iteration is not expanded: like L-BFGS-B, whose first Cauchy point with every
///    variable bounded is P(x − g), it tries that point first, however far it is (on
///    multimodal objectives such as a GP likelihood, this long first step decides the
///    basin, and taking it as scipy does makes runs from the same start end at the same
///    optimum more often). A trial where the objective fails or is not
///    finite counts as no decrease. If this fails the memory is dropped and the step is
///    retried along −g; if that fails too the method stops
///    ([`Termination::LineSearchFailed`]);
/// 4. keep the pair (s, y) when sᵀy > ε yᵀy, and stop on a relative decrease within
///    [`BoxLbfgsOptions::relative_decrease_tolerance`] or at the iteration or evaluation
///    limit.
///
/// `objective` gives f(x), and ∇f(x) at the start and at each accepted point only (see
/// [`Objective`]; [`ValueAndGradient`] wraps a function that returns both). An error at
/// `x0` (or a non-finite value or gradient there, `"objective"` [`Problem::NotFinite`])
/// is returned; later errors only reject a trial point. Errors: `"x0"`, `"lower"`, `"upper"` [`Problem::WrongSize`] or
/// [`Problem::NotFinite`], `"bounds"` [`Problem::OutOfRange`] when a lower bound exceeds
/// its upper bound, and invalid options.
pub fn minimize_box<O: Objective>(
    mut objective: O,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    options: &BoxLbfgsOptions,
) -> Result<Minimum, O::Error> {
    const ARMIJO: f64 = 1e-4;
    const MAX_BACKTRACKS: usize = 40;
    const CURVATURE: f64 = 0.9;
    const MAX_EXPANSIONS: usize = 10;
    let options = options.validated()?;
    let n = x0.len();
    if lower.len() != n {
        return Err(Error::invalid("lower", Problem::WrongSize).into());
    }
    if upper.len() != n {
        return Err(Error::invalid("upper", Problem::WrongSize).into());
    }
    for i in 0..n {
        crate::error::finite("x0", x0[i])?;
        crate::error::finite("lower", lower[i])?;
        crate::error::finite("upper", upper[i])?;
        if lower[i] > upper[i] {
            return Err(Error::invalid("bounds", Problem::OutOfRange).into());
        }
    }
    let project = |i: usize, v: f64| v.clamp(lower[i], upper[i]);
    let mut x: Vec<f64> = (0..n).map(|i| project(i, x0[i])).collect();
    let mut f = objective.value(&x)?;
    let mut g = objective.gradient(&x)?;
    let (mut evaluations, mut gradient_evaluations) = (1, 1);
    if !f.is_finite() || g.len() != n || g.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid("objective", Problem::NotFinite).into());
    }
    let mut pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>)> =
        std::collections::VecDeque::with_capacity(options.memory);
    let mut free = vec![true; n];
    let mut d = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let mut expanded = vec![0.0; n];
    let mut alphas = vec![0.0; options.memory];
    let mut iterations = 0;
    let termination = loop {
        if projected_gradient_norm(&x, &g, lower, upper) <= options.gradient_tolerance {
            break Termination::ProjectedGradient;
        }
        if iterations >= options.max_iterations {
            break Termination::MaxIterations;
        }
        for i in 0..n {
            free[i] = !((x[i] <= lower[i] && g[i] > 0.0) || (x[i] >= upper[i] && g[i] < 0.0));
        }
        // Up to two attempts: the quasi-Newton direction, then steepest descent.
        let mut accepted = None;
        for steepest in [pairs.is_empty(), true] {
            if steepest {
                pairs.clear();
            }
            if pairs.is_empty() {
                // The projected-gradient step with the unit metric: P(x − g) − x.
                for i in 0..n {
                    d[i] = if free[i] {
                        project(i, x[i] - g[i]) - x[i]
                    } else {
                        0.0
                    };
                }
            } else {
                two_loop(&free, &g, &pairs, &mut alphas, &mut d);
            }
            let mut slope = free_dot(&free, &g, &d);
            if slope.is_nan() || slope >= 0.0 {
                for i in 0..n {
                    d[i] = if free[i] { -g[i] } else { 0.0 };
                }
                slope = free_dot(&free, &g, &d);
            }
            if slope.is_nan() || slope >= 0.0 {
                break;
            }
            // The first iteration goes to P(x − g) itself (step 1, as L-BFGS-B's first
            // Cauchy point when every variable is bounded), later restarts without memory
            // start at a unit-length step.
            let first = iterations == 0;
            let mut alpha = if pairs.is_empty() && !first {
                let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
                (1.0 / norm).min(1.0)
            } else {
                1.0
            };
            let mut backtracked = false;
            for _ in 0..MAX_BACKTRACKS {
                if evaluations >= options.max_evaluations {
                    break;
                }
                for i in 0..n {
                    trial[i] = project(i, x[i] + alpha * d[i]);
                }
                let decrease: f64 = (0..n).map(|i| g[i] * (trial[i] - x[i])).sum();
                if decrease.is_nan() || decrease >= 0.0 {
                    // Nothing moves (or the projection turned the step uphill): shorter.
                    alpha *= 0.5;
                    continue;
                }
                evaluations += 1;
                let value = match objective.value(&trial) {
                    Ok(ft) if ft.is_finite() => {
                        if ft <= f + ARMIJO * decrease {
                            gradient_evaluations += 1;
                            if let Some(gt) = checked_gradient(&mut objective, &trial) {
                                accepted = Some((ft, gt));
                                break;
                            }
                            f64::INFINITY
                        } else {
                            ft
                        }
                    }
                    _ => f64::INFINITY,
                };
                // Quadratic through f, the slope along the path and the trial value.
                let slope_alpha = decrease / alpha;
                let curvature = value - f - decrease;
                let next = if value.is_finite() && curvature > 0.0 {
                    -slope_alpha * alpha * alpha / (2.0 * curvature)
                } else {
                    0.1 * alpha
                };
                alpha = next.clamp(0.1 * alpha, 0.5 * alpha);
                backtracked = true;
            }
            // Expansion (the curvature half of the weak Wolfe conditions): while the first
            // trial was accepted and the slope along the path there is still steeper than
            // 0.9 × the initial slope, double the step and keep it if it decreases f more.
            if let (Some((ft, gt)), false) = (accepted.as_mut(), backtracked || first) {
                for _ in 0..MAX_EXPANSIONS {
                    let path_slope: f64 = (0..n)
                        .filter(|&i| trial[i] > lower[i] && trial[i] < upper[i])
                        .map(|i| gt[i] * d[i])
                        .sum();
                    if path_slope >= CURVATURE * slope || evaluations >= options.max_evaluations {
                        break;
                    }
                    let longer = 2.0 * alpha;
                    for i in 0..n {
                        expanded[i] = project(i, x[i] + longer * d[i]);
                    }
                    if expanded == trial {
                        break;
                    }
                    let decrease: f64 = (0..n).map(|i| g[i] * (expanded[i] - x[i])).sum();
                    evaluations += 1;
                    let fe = match objective.value(&expanded) {
                        Ok(fe) if fe.is_finite() && fe <= f + ARMIJO * decrease && fe < *ft => fe,
                        _ => break,
                    };
                    gradient_evaluations += 1;
                    let Some(ge) = checked_gradient(&mut objective, &expanded) else {
                        break;
                    };
                    *ft = fe;
                    *gt = ge;
                    std::mem::swap(&mut trial, &mut expanded);
                    alpha = longer;
                }
            }
            if accepted.is_some() || evaluations >= options.max_evaluations || steepest {
                break;
            }
        }
        let Some((f_new, g_new)) = accepted else {
            break if evaluations >= options.max_evaluations {
                Termination::MaxEvaluations
            } else {
                Termination::LineSearchFailed
            };
        };
        iterations += 1;
        let s: Vec<f64> = (0..n).map(|i| trial[i] - x[i]).collect();
        let y: Vec<f64> = (0..n).map(|i| g_new[i] - g[i]).collect();
        let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
        let yy: f64 = y.iter().map(|v| v * v).sum();
        if sy > f64::EPSILON * yy {
            if pairs.len() == options.memory {
                pairs.pop_front();
            }
            pairs.push_back((s, y));
        }
        let f_old = f;
        x.copy_from_slice(&trial);
        f = f_new;
        g = g_new;
        if f_old - f <= options.relative_decrease_tolerance * f_old.abs().max(f.abs()).max(1.0) {
            break Termination::RelativeDecrease;
        }
        if evaluations >= options.max_evaluations {
            break Termination::MaxEvaluations;
        }
    };
    Ok(Minimum {
        x,
        value: f,
        gradient: g,
        iterations,
        evaluations,
        gradient_evaluations,
        termination,
    })
}

/// d = −H g on the free variables (0 elsewhere) by the L-BFGS two-loop recursion over
/// `pairs` (oldest first) restricted to the free variables. `alphas` has room for every
/// pair.
fn two_loop(
    free: &[bool],
    g: &[f64],
    pairs: &std::collections::VecDeque<(Vec<f64>, Vec<f64>)>,
    alphas: &mut [f64],
    d: &mut [f64],
) {
    for i in 0..g.len() {
        d[i] = if free[i] { g[i] } else { 0.0 };
    }
    let mut gamma = 1.0;
    let mut newest = true;
    for (k, (s, y)) in pairs.iter().enumerate().rev() {
        let sy = free_dot(free, s, y);
        if sy.is_nan() || sy <= 0.0 {
            alphas[k] = f64::NAN; // skipped
            continue;
        }
        if newest {
            gamma = sy / free_dot(free, y, y);
            newest = false;
        }
        let a = free_dot(free, s, d) / sy;
        alphas[k] = a;
        for i in 0..d.len() {
            if free[i] {
                d[i] -= a * y[i];
            }
        }
    }
    for v in d.iter_mut() {
        *v *= gamma;
    }
    for (k, (s, y)) in pairs.iter().enumerate() {
        let a = alphas[k];
        if a.is_nan() {
            continue;
        }
        let b = free_dot(free, y, d) / free_dot(free, s, y);
        for i in 0..d.len() {
            if free[i] {
                d[i] += s[i] * (a - b);
            }
        }
    }
    for v in d.iter_mut() {
        *v = -*v;
    }
}

// ---------------------------------------------------------------- work sharing

/// `f` of every item, in order, computed on up to `threads` scoped threads (the calling
/// thread is one): each thread takes the next item from a shared counter, since the items
/// differ in cost. The results do not depend on `threads`.
fn parallel_map<I, R, F>(items: &[I], threads: usize, f: F) -> Vec<Result<R, TrainError>>
where
    I: Sync,
    R: Send + Clone,
    F: Fn(&I) -> Result<R, TrainError> + Sync,
{
    let threads = threads.clamp(1, items.len().max(1));
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(item) = items.get(i) else {
                break done;
            };
            done.push((i, f(item)));
        }
    };
    let mut slots: Vec<Option<Result<R, TrainError>>> = vec![None; items.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (1..threads).map(|_| scope.spawn(work)).collect();
        let mut finished = vec![work()];
        for h in handles {
            // A worker can only fail by panicking, which `f` does not do; its items then
            // stay empty and are reported as not evaluated below.
            finished.extend(h.join());
        }
        for (i, r) in finished.into_iter().flatten() {
            slots[i] = Some(r);
        }
    });
    slots
        .into_iter()
        .map(|s| {
            s.unwrap_or(Err(TrainError::Invalid(Error::invalid(
                "threads",
                Problem::Inconsistent,
            ))))
        })
        .collect()
}

/// [`log_marginal_likelihood`] at each θ of `thetas` ([`Hyperparameters::to_log`]),
/// shared among up to `threads` threads: the screening of many candidate starts in one
/// call. Per θ, the value or its error (a wrong length or a non-finite value as
/// [`Hyperparameters::from_log`], [`TrainError::KernelNotPositiveDefinite`]).
pub fn log_marginal_likelihoods(
    set: &TrainingSet,
    kind: KernelKind,
    options: &TrainOptions,
    thetas: &[Vec<f64>],
    threads: usize,
) -> Vec<Result<f64, TrainError>> {
    parallel_map(thetas, threads, |theta| {
        let h = Hyperparameters::from_log(kind, set.d, theta)?;
        log_marginal_likelihood(set, &h, options)
    })
}

// ---------------------------------------------------------------- hyperparameter fitting

/// −log marginal likelihood of θ for [`minimize_box`]; the gradient reuses the
/// factorisation of the value call at the same θ.
struct NegativeLogLikelihood<'a> {
    set: &'a TrainingSet,
    kind: KernelKind,
    options: &'a TrainOptions,
    /// θ, its hyperparameters and factored K_y from the latest value call.
    last: Option<(Vec<f64>, Hyperparameters, Factored)>,
}

impl Objective for NegativeLogLikelihood<'_> {
    type Error = TrainError;
    fn value(&mut self, theta: &[f64]) -> Result<f64, TrainError> {
        self.last = None;
        let h = Hyperparameters::from_log(self.kind, self.set.d, theta)?;
        let f = factor(self.set, &h, self.options)?;
        let lml = lml_of(self.set, &f);
        self.last = Some((theta.to_vec(), h, f));
        Ok(-lml)
    }
    fn gradient(&mut self, theta: &[f64]) -> Result<Vec<f64>, TrainError> {
        let grad = match &self.last {
            Some((at, h, f)) if at.as_slice() == theta => gradient_of(self.set, h, f),
            _ => {
                let h = Hyperparameters::from_log(self.kind, self.set.d, theta)?;
                log_marginal_likelihood_and_gradient(self.set, &h, self.options)?.1
            }
        };
        Ok(grad.into_iter().map(|v| -v).collect())
    }
}

/// Options of [`fit_hyperparameters`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// The optimiser's options (on −log marginal likelihood).
    pub optimiser: BoxLbfgsOptions,
    /// Threads over which the starts are shared (1: the calling thread only).
    pub threads: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            optimiser: BoxLbfgsOptions::default(),
            threads: 1,
        }
    }
}

/// One start of [`fit_hyperparameters`]: where it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct StartOutcome {
    /// End point θ.
    pub theta: Vec<f64>,
    /// Log marginal likelihood at `theta`.
    pub log_marginal_likelihood: f64,
    /// Accepted optimiser steps.
    pub iterations: usize,
    /// Likelihood evaluations.
    pub evaluations: usize,
    /// Gradient evaluations (at the start and at accepted points).
    pub gradient_evaluations: usize,
    /// Why the optimiser stopped.
    pub termination: Termination,
}

/// The result of [`fit_hyperparameters`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// θ of the most likely end point.
    pub theta: Vec<f64>,
    /// Its log marginal likelihood.
    pub log_marginal_likelihood: f64,
    /// Index of that start.
    pub best: usize,
    /// Per start, in the order given: the outcome, or the error at the starting point
    /// (typically [`TrainError::KernelNotPositiveDefinite`]).
    pub starts: Vec<Result<StartOutcome, TrainError>>,
}

/// Maximise the log marginal likelihood over θ ([`Hyperparameters::to_log`]) within
/// `lower ≤ θ ≤ upper`, by [`minimize_box`] on −LML with the analytic gradient, once from
/// each of `starts` (each projected onto the bounds); the most likely end point wins
/// (the first one on a tie, whatever the number of threads). The starts are independent,
/// so with [`FitOptions::threads`] > 1 they are shared among scoped threads (the results
/// are the same).
///
/// Errors: no starts (`"starts"` [`Problem::WrongSize`]), a start or bound of the wrong
/// length or not finite, invalid options, or — when no start can be evaluated — the
/// error of the first start.
pub fn fit_hyperparameters(
    set: &TrainingSet,
    kind: KernelKind,
    options: &TrainOptions,
    starts: &[Vec<f64>],
    lower: &[f64],
    upper: &[f64],
    fit: &FitOptions,
) -> Result<Fit, TrainError> {
    let options = options.validated()?;
    let optimiser = fit.optimiser.validated()?;
    let p = Hyperparameters::num_log_parameters(kind, set.d);
    if starts.is_empty() {
        return Err(Error::invalid("starts", Problem::WrongSize).into());
    }
    if starts.iter().any(|s| s.len() != p) {
        return Err(Error::invalid("theta", Problem::WrongSize).into());
    }
    if lower.len() != p {
        return Err(Error::invalid("lower", Problem::WrongSize).into());
    }
    if upper.len() != p {
        return Err(Error::invalid("upper", Problem::WrongSize).into());
    }
    let run = |start: &Vec<f64>| -> Result<StartOutcome, TrainError> {
        let objective = NegativeLogLikelihood {
            set,
            kind,
            options: &options,
            last: None,
        };
        let m = minimize_box(objective, start, lower, upper, &optimiser)?;
        Ok(StartOutcome {
            theta: m.x,
            log_marginal_likelihood: -m.value,
            iterations: m.iterations,
            evaluations: m.evaluations,
            gradient_evaluations: m.gradient_evaluations,
            termination: m.termination,
        })
    };
    let outcomes = parallel_map(starts, fit.threads, run);
    let mut best: Option<(usize, &StartOutcome)> = None;
    for (i, r) in outcomes.iter().enumerate() {
        if let Ok(o) = r {
            if best.is_none_or(|(_, b)| o.log_marginal_likelihood > b.log_marginal_likelihood) {
                best = Some((i, o));
            }
        }
    }
    let Some((index, outcome)) = best else {
        return Err(match outcomes.into_iter().next() {
            Some(Err(e)) => e,
            _ => Error::invalid("starts", Problem::WrongSize).into(),
        });
    };
    Ok(Fit {
        theta: outcome.theta.clone(),
        log_marginal_likelihood: outcome.log_marginal_likelihood,
        best: index,
        starts: outcomes,
    })
}
