//! The compensated autopilot: one control step with a disturbance estimator (estimate →
//! control → allocate → update), and the integrity of the compensator's models.

pub mod integrity;

pub use integrity::*;
