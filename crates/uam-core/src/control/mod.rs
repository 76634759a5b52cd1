//! The baseline autopilot and control allocation, on the vehicle model of
//! [`crate::vehicle`].

pub mod allocation;
pub mod autopilot;

pub use allocation::*;
pub use autopilot::*;
