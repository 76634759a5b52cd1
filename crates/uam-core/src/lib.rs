//! # uam-core
//!
//! The flight-critical mathematics of uamgpr: the octa-rotor plant (eqs. 1-9 of Yoon, Lee
//! & Tahk, EuroGNC 2022), the two-loop feedback-linearising autopilot (eqs. 10-36, errata
//! corrected as in the project's paper notes) and control allocation (eqs. 52-54 and a
//! saturation-aware allocator).
//!
//! `#![no_std]`, no allocator, no panics on any input: every fallible operation returns an
//! [`Error`] value. Generic over the scalar (`f32` or `f64`) through [`Real`].
//!
//! Frames: NED inertial, FRD body, Euler angles 3-2-1 (yaw, pitch, roll). SI units,
//! angles in radians.
//!
//! # Modules, bottom up
//!
//! Each layer imports only from the layers above it in this list (no import circle):
//!
//! * [`error`] (errors as values, the shared limits) and [`rng`];
//! * [`vehicle`]: parameters, the plant with its exogenous inputs, rotor aerodynamics,
//!   sensors and the [`Measurement`] they give;
//! * [`environment`]: disturbance models (constant, wind, gusts, Dryden);
//! * [`control`]: the autopilot and control allocation (with its bounded least squares);
//! * [`gp`]: the fixed-capacity Gaussian process;
//! * [`estimation`]: the disturbance estimators (observer, GP, hybrid and online);
//! * [`compensator`]: the compensated step (estimate → control → allocate → update,
//!   written once) and the integrity of the compensator's models;
//! * [`sim`]: the closed loop, stepped or run, and the in-flight metric reducer.
//!
//! The trainer of the GP hyperparameters is the crate `uam-train` (std + faer): this
//! crate is `no_std` in every build.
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
