//! The trainer's errors.

use std::fmt;
use uam_core::error::Error;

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
