#![doc = include_str!("../README.md")]
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![warn(missing_docs)]

pub mod error;
mod real;
pub mod rng;

pub mod vehicle;

pub mod environment;

pub mod control;

pub mod gp;

pub mod estimation;

pub mod compensator;

pub mod sim;

/// The path of the feature enum in models exported before the modules moved (`uamgpr
/// export` wrote `uam_core::estimator::Feature`, and the C header documents the feature
/// codes by it): kept so that those files still compile. New code and new exports name
/// [`estimation::Feature`].
#[deprecated(note = "use uam_core::estimation::Feature (uamgpr export writes it since issue 17)")]
pub mod estimator {
    pub use crate::estimation::Feature;
}

/// The path of the start-up check in models exported before the modules moved
/// (`uam_core::integrity::load_compensator`): kept so that those files still compile.
/// New code and new exports name [`compensator`].
#[deprecated(note = "use uam_core::compensator (uamgpr export writes it since issue 17)")]
pub mod integrity {
    pub use crate::compensator::integrity::*;
}

pub use control::{
    Allocation, AllocationMethod, Allocator, Autopilot, AutopilotGains, AutopilotOutput, Wrench,
};
pub use error::{Error, Problem};
pub use real::Real;
pub(crate) use real::c;
pub use vehicle::{Measurement, NUM_ROTORS, PayloadChange, Plant, PlantState, VehicleParams};
