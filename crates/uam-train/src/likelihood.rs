//! The log marginal likelihood and its analytic gradient with respect to θ (one
//! Cholesky factorisation of K_y by faer), for one θ or many in parallel.

use crate::error::TrainError;
use crate::hyperparameters::TrainingHyperparameters;
use crate::parallel::parallel_map;
use crate::training_set::{TrainOptions, TrainingSet};
use faer::linalg::solvers::{Llt, Solve};
use faer::{Col, Mat, Side};
use uam_core::Real;
use uam_core::gp::{KernelKind, jitter_schedule, pivot_floor};

/// The factored kernel matrix of a training set.
pub(crate) struct Factored {
    /// K without noise or jitter (lower triangle only).
    pub(crate) kernel: Mat<f64>,
    /// x̃_ik / ℓ_k, row k (n values) per input.
    pub(crate) by_input: Vec<f64>,
    pub(crate) llt: Llt<f64>,
    pub(crate) alpha: Col<f64>,
    pub(crate) jitter: f64,
    /// Effective noise variance σ_n² + noise_floor.
    pub(crate) noise: f64,
    pub(crate) length_scales: Vec<f64>,
}

/// x̃_ik / ℓ_k stored by input: row k holds the n values of input k.
pub(crate) fn scaled_by_input(set: &TrainingSet, ell: &[f64]) -> Vec<f64> {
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
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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

pub(crate) fn factor(
    set: &TrainingSet,
    hyper: &TrainingHyperparameters,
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

pub(crate) fn lml_of(set: &TrainingSet, f: &Factored) -> f64 {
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
    hyper: &TrainingHyperparameters,
    options: &TrainOptions,
) -> Result<f64, TrainError> {
    let f = factor(set, hyper, options)?;
    Ok(lml_of(set, &f))
}

/// Log marginal likelihood and its gradient with respect to θ ([`TrainingHyperparameters::to_log`]):
///
/// ∂/∂θ_p = ½ tr((α αᵀ − K_y⁻¹) ∂K_y/∂θ_p), with ∂K/∂log σ_f² = K,
/// ∂K_ij/∂log ℓ_k = K_ij (x̃_ik − x̃_jk)² / ℓ_k² (summed over k for the isotropic kernel),
/// ∂K_y/∂log σ_n² = σ_n² I (the noise floor and the jitter are constants).
///
/// The gradient is analytic even when σ_n² is tiny, but needs σ_n² > 0 to be meaningful
/// in log form.
pub fn log_marginal_likelihood_and_gradient(
    set: &TrainingSet,
    hyper: &TrainingHyperparameters,
    options: &TrainOptions,
) -> Result<(f64, Vec<f64>), TrainError> {
    let f = factor(set, hyper, options)?;
    Ok((lml_of(set, &f), gradient_of(set, hyper, &f)))
}

/// The gradient of [`log_marginal_likelihood_and_gradient`] from the factored K_y.
pub(crate) fn gradient_of(
    set: &TrainingSet,
    hyper: &TrainingHyperparameters,
    f: &Factored,
) -> Vec<f64> {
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

/// [`log_marginal_likelihood`] at each θ of `thetas` ([`TrainingHyperparameters::to_log`]),
/// shared among up to `threads` threads: the screening of many candidate starts in one
/// call. Per θ, the value or its error (a wrong length or a non-finite value as
/// [`TrainingHyperparameters::from_log`], [`TrainError::KernelNotPositiveDefinite`]).
pub fn log_marginal_likelihoods(
    set: &TrainingSet,
    kind: KernelKind,
    options: &TrainOptions,
    thetas: &[Vec<f64>],
    threads: usize,
) -> Vec<Result<f64, TrainError>> {
    parallel_map(thetas, threads, |theta| {
        let h = TrainingHyperparameters::from_log(kind, set.d, theta)?;
        log_marginal_likelihood(set, &h, options)
    })
}
