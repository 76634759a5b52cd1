//! Gaussian-process regression with a fixed capacity, no allocation: kernels and
//! hyperparameters, the model (fit, parts), the sliding window and prediction, and the
//! flat layout of a model's parts (model files, exports, the C ABI).

mod flat;
mod model;

pub use flat::*;
pub use model::*;
