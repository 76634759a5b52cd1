//! Gaussian-process regression with a fixed capacity, no allocation: kernels,
//! hyperparameters and normalisation ([`kernel`]), the model and its parts ([`model`]:
//! fit, load), the sliding window ([`window`]), prediction ([`predict`]), and the flat
//! layout of a model's parts for model files, exports and the C ABI ([`flat`]).

pub mod flat;
pub mod kernel;
pub mod model;
pub mod predict;
pub mod window;

pub use flat::*;
pub use kernel::*;
pub use model::*;
