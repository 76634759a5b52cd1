//! The compensated autopilot: one control step with a disturbance estimator (estimate →
//! control → allocate → update, [`compensated_step`]), and the integrity of the
//! compensator's models (SHA-256 digests, the model-file check).

pub mod integrity;
pub mod step;

pub use integrity::*;
pub use step::*;
