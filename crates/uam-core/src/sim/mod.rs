//! Closed-loop flight: plant, autopilot, sensors, disturbances and an estimator flown
//! step by step ([`ClosedLoop`]), and the in-flight metric reducer
//! ([`MetricsReducer`]).

pub mod closed_loop;
pub mod plan;
pub mod reduce;

pub use closed_loop::*;
pub use plan::*;
pub use reduce::*;
