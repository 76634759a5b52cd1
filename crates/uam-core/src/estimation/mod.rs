//! Disturbance estimation for the inner loop: the estimator trait and the trivial
//! estimators ([`estimator`]), Chen's observer ([`observer`]), the named features the GP
//! sees ([`features`]), the GP estimator ([`gp_estimator`]), the f32 adaptor
//! ([`narrowed`]), the hybrid, learning estimator with its defaults ([`hybrid`]) and
//! INDI's estimate with its Butterworth filter ([`indi`]).

pub mod estimator;
pub mod features;
pub mod gp_estimator;
pub mod hybrid;
pub mod indi;
pub mod narrowed;
pub mod observer;

pub use estimator::*;
pub use features::*;
pub use gp_estimator::*;
pub use hybrid::*;
pub use indi::*;
pub use narrowed::*;
pub use observer::*;
