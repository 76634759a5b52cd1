//! Gaussian-process training on the host (std + faer), apart from the `no_std` core: the log marginal
//! likelihood (eq. 45, corrected), its analytic gradient with respect to the
//! log-hyperparameters, and the posterior parts that [`uam_core::gp::GaussianProcess`] loads
//! with [`uam_core::gp::GaussianProcess::from_parts`]. Any number of points.
//!
//! # Conventions (shared with [`uam_core::gp`])
//!
//! * Data: inputs row-major `n × d` in a `&[f64]`, targets `&[f64]` of length `n`.
//! * Normalisation: [`TrainingSet::new`] standardises inputs and targets with
//!   [`uam_core::gp::standardise_values`] (population statistics, scale floor), exactly as
//!   [`uam_core::gp::Normalisation::standardise`], so both sides see bit-identical
//!   normalised data. Hyperparameters are in normalised units, and the likelihood is
//!   that of the normalised targets (the normalisation's Jacobian is a constant in θ and
//!   is left out).
//! * Noise floor: K_y = K + (σ_n² + noise_floor) I + jitter I. The floor
//!   ([`TrainOptions::noise_floor`]) keeps an optimiser away from singular K_y; it is
//!   reported in [`Posterior::noise_variance`] as part of the effective noise variance.
//! * Jitter: the schedule of [`uam_core::gp::jitter_schedule`] with the pivot test of
//!   [`uam_core::gp::pivot_floor`], as [`uam_core::gp::GaussianProcess::fit`]. The jitter is
//!   held constant when differentiating.
//! * Log-hyperparameters θ = [log σ_f², log ℓ_1, …, log ℓ_d, log σ_n²] for ARD, or
//!   [log σ_f², log ℓ, log σ_n²] for the isotropic kernel ([`TrainingHyperparameters::to_log`]).

#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![warn(missing_docs)]

pub mod error;
pub mod fit;
pub mod hyperparameters;
pub mod lbfgs;
pub mod likelihood;
pub mod parallel;
pub mod posterior;
pub mod predictor;
pub mod training_set;

pub use error::TrainError;
pub use fit::*;
pub use hyperparameters::TrainingHyperparameters;
pub use lbfgs::*;
pub use likelihood::{
    log_marginal_likelihood, log_marginal_likelihood_and_gradient, log_marginal_likelihoods,
};
pub use posterior::{Posterior, posterior};
pub use predictor::*;
pub use training_set::{TrainOptions, TrainingSet};
