//! Closed-loop flight: plant, autopilot, sensors, disturbances and an estimator flown
//! step by step, and the in-flight metric reducer.

pub mod closed_loop;

pub use closed_loop::*;
