//! The vehicle: its parameters, the 6-DOF plant with its exogenous inputs, the rotor
//! aerodynamics and the sensors of the flight computer (with the [`Measurement`] they
//! give). The bottom layer above [`crate::error`]: it imports nothing else of the crate.

pub mod aero;
pub mod params;
pub mod plant;
pub mod sensors;

pub use aero::*;
pub use params::*;
pub use plant::*;
pub use sensors::*;
