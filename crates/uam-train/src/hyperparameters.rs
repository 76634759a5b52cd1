//! Kernel hyperparameters in natural form, and their log-parameterisation θ.

use uam_core::error::{Error, Problem};
use uam_core::gp::KernelKind;

/// Kernel hyperparameters in natural (not log) form, normalised units, of any input
/// dimension (known at run time), as the trainer optimises them; a trained model carries
/// the flight computer's fixed-size [`uam_core::gp::Hyperparameters`] instead.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingHyperparameters {
    /// Isotropic (one length scale) or ARD (one per input).
    pub kind: KernelKind,
    /// Signal variance σ_f² > 0.
    pub signal_variance: f64,
    /// Length scales: one for [`KernelKind::Isotropic`], d for [`KernelKind::Ard`].
    pub length_scales: Vec<f64>,
    /// Noise variance σ_n² ≥ 0 (the noise floor is added on top).
    pub noise_variance: f64,
}

impl TrainingHyperparameters {
    /// Isotropic kernel.
    pub fn isotropic(signal_variance: f64, length_scale: f64, noise_variance: f64) -> Self {
        TrainingHyperparameters {
            kind: KernelKind::Isotropic,
            signal_variance,
            length_scales: vec![length_scale],
            noise_variance,
        }
    }

    /// ARD kernel.
    pub fn ard(signal_variance: f64, length_scales: Vec<f64>, noise_variance: f64) -> Self {
        TrainingHyperparameters {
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
            uam_core::error::finite("theta", t)?;
        }
        let m = theta.len();
        Ok(TrainingHyperparameters {
            kind,
            signal_variance: theta[0].exp(),
            length_scales: theta[1..m - 1].iter().map(|t| t.exp()).collect(),
            noise_variance: theta[m - 1].exp(),
        })
    }

    /// The length scales expanded to one per input (d of them).
    pub(crate) fn expanded(&self, d: usize) -> Result<Vec<f64>, Error> {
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
            uam_core::error::positive(field, l)?;
        }
        uam_core::error::positive("signal_variance", self.signal_variance)?;
        if uam_core::error::finite("noise_variance", self.noise_variance)? < 0.0 {
            return Err(Error::invalid("noise_variance", Problem::Negative));
        }
        Ok(match self.kind {
            KernelKind::Isotropic => vec![self.length_scales[0]; d],
            KernelKind::Ard => self.length_scales.clone(),
        })
    }
}
