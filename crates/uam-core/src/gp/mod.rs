//! Gaussian-process regression with a fixed capacity, no allocation: kernels and
//! hyperparameters, the model (fit, parts), the sliding window and prediction.

mod model;

pub use model::*;
