//! The posterior parts a core model loads (α, the Cholesky factor, the normalisation).

use crate::error::TrainError;
use crate::hyperparameters::TrainingHyperparameters;
use crate::likelihood::{factor, lml_of};
use crate::training_set::{TrainOptions, TrainingSet};
use nalgebra::SVector;
use uam_core::Real;
use uam_core::error::{Error, Problem};
use uam_core::gp::{
    GaussianProcess, Hyperparameters as CoreHyperparameters, Kernel, KernelKind, ModelParts,
    Normalisation,
};

/// Everything [`uam_core::gp::GaussianProcess::from_parts`] needs, for any n and d (row-major
/// storage). Convert with [`Posterior::to_gaussian_process`].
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
    hyper: &TrainingHyperparameters,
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
    /// [`uam_core::gp::GaussianProcess::from_parts`]. With d < D the unused input slots are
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
