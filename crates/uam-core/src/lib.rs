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
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![warn(missing_docs)]

pub mod allocation;
pub mod autopilot;
pub mod error;
pub mod estimator;
pub mod gp;
pub mod params;
pub mod plant;
pub mod simulation;
#[cfg(feature = "train")]
pub mod train;

pub use allocation::{Allocation, AllocationMethod, Allocator, Wrench};
pub use autopilot::{Autopilot, AutopilotGains, AutopilotOutput, Measurement};
pub use error::{Error, Problem};
pub use params::{NUM_ROTORS, VehicleParams};
pub use plant::{Plant, PlantState};

/// The scalar type of the core: `f32` or `f64`.
pub trait Real: nalgebra::RealField + Copy {}
impl Real for f32 {}
impl Real for f64 {}

/// Convert an `f64` literal to the scalar type (exact for `f64`, rounded for `f32`).
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}
