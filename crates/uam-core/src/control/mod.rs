//! The baseline autopilot and control allocation, on the vehicle model of
//! [`crate::vehicle`]: the two-loop autopilot ([`autopilot`]), the allocator
//! ([`allocation`]) and its bounded least squares ([`bounded_least_squares`]).

pub mod allocation;
pub mod autopilot;
pub mod bounded_least_squares;

pub use allocation::*;
pub use autopilot::*;
pub use bounded_least_squares::*;
