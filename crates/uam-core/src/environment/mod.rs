//! What acts on the vehicle from outside: disturbance models (constant, wind, gusts,
//! Dryden turbulence), sampled with the time and the plant state of [`crate::vehicle`].

pub mod disturbance;

pub use disturbance::*;
