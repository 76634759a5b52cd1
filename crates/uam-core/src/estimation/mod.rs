//! Disturbance estimation for the inner loop: the estimator trait, Chen's observer, the
//! GP estimator on named features, the hybrid (learning) estimator and the f32 adaptor.

pub mod estimator;

pub use estimator::*;
