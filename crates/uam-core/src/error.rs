//! Errors as values: a small `Copy` enum that names the field and the problem.

use core::fmt;

/// The autopilot refuses |roll| or |pitch| beyond this limit (deg): the gains of
/// eqs. 17-19 grow as 1/cos φ and tan θ and are singular at ±90 deg.
pub const EULER_LIMIT_DEG: f64 = 85.0;

/// What is wrong with a named input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Problem {
    /// The value is NaN or infinite.
    NotFinite,
    /// The value must be strictly positive.
    NotPositive,
    /// The value must be zero or positive.
    Negative,
    /// The value lies outside the documented range.
    OutOfRange,
    /// The value is finite, but so large or so close to zero that a quantity the core
    /// computes from it (its reciprocal, a product with another field) overflows.
    Overflow,
    /// A frequency at or above the Nyquist frequency 1/(2 dt) of the sample period dt
    /// it is used with (for example a filter's cutoff for the control period).
    AboveNyquist,
    /// A matrix that must be symmetric positive definite is not.
    NotPositiveDefinite,
    /// A factor that must be lower-triangular has entries above the diagonal.
    NotLowerTriangular,
    /// Sizes do not agree (for example a data set larger than the model's capacity).
    WrongSize,
    /// A list that must be in time order is not.
    NotSorted,
    /// The value does not match the other parts it was stored with (for example a
    /// Cholesky factor that is not the factor of the stored kernel matrix).
    Inconsistent,
    /// A value the computation needs was not given (for example the true disturbance a
    /// simulator hands a [`TruthEstimator`](crate::estimation::TruthEstimator)).
    Missing,
    /// The value differs from the one the object was configured with (for example the
    /// control period of a filter designed for another).
    Changed,
}

impl Problem {
    /// A short human-readable description.
    pub const fn describe(self) -> &'static str {
        match self {
            Problem::NotFinite => "is NaN or infinite",
            Problem::NotPositive => "must be strictly positive",
            Problem::Negative => "must not be negative",
            Problem::OutOfRange => "is outside the allowed range",
            Problem::Overflow => {
                "is too large or too close to zero: a quantity computed from it overflows"
            }
            Problem::AboveNyquist => {
                "must be below the Nyquist frequency 1/(2 dt) of the control period dt"
            }
            Problem::NotPositiveDefinite => "is not positive definite",
            Problem::NotLowerTriangular => "is not lower-triangular",
            Problem::WrongSize => "has the wrong size",
            Problem::NotSorted => "must be sorted by time",
            Problem::Inconsistent => "does not match the rest of the model",
            Problem::Missing => "is missing",
            Problem::Changed => "differs from the value it was configured with",
        }
    }
}

/// Every error the core can return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// An input value is invalid; `field` names it (e.g. `"inertia[1]"`).
    Invalid {
        /// Name of the offending field.
        field: &'static str,
        /// What is wrong with it.
        problem: Problem,
    },
    /// The Euler-angle kinematics are singular: |roll| or |pitch| exceeds
    /// [`EULER_LIMIT_DEG`].
    EulerSingularity {
        /// `"roll"` or `"pitch"`.
        axis: &'static str,
    },
    /// With the rotors that remain, the allocator cannot produce thrust,
    /// roll, pitch and yaw independently.
    AllocationRankDeficient,
    /// The flight diverged: `state` (`"position"`, `"velocity"`, `"attitude"`,
    /// `"rates"` or `"rotors"`) became NaN or infinite.
    Diverged {
        /// The first part of the plant state that is not finite.
        state: &'static str,
    },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub const fn invalid(field: &'static str, problem: Problem) -> Self {
        Error::Invalid { field, problem }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid { field, problem } => write!(f, "{field} {}", problem.describe()),
            Error::EulerSingularity { axis } => write!(
                f,
                "{axis} angle beyond ±{} deg: the Euler-angle autopilot is singular there",
                EULER_LIMIT_DEG
            ),
            Error::AllocationRankDeficient => write!(
                f,
                "rotor health: the working rotors cannot control thrust, roll, pitch and yaw independently"
            ),
            Error::Diverged { state } => write!(
                f,
                "the flight diverged: the plant's {state} became NaN or infinite"
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Check that `value` is finite.
pub fn finite<T: crate::Real>(field: &'static str, value: T) -> Result<T, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, Problem::NotFinite))
    }
}

/// Check that `value` is finite and zero or positive.
pub fn non_negative<T: crate::Real>(field: &'static str, value: T) -> Result<T, Error> {
    if finite(field, value)? < T::zero() {
        Err(Error::invalid(field, Problem::Negative))
    } else {
        Ok(value)
    }
}

/// Check each component of a 3-vector with `check`, naming component k `fields[k]`
/// (e.g. `["length[0]", "length[1]", "length[2]"]`).
pub fn each3<T: crate::Real>(
    fields: [&'static str; 3],
    value: &nalgebra::Vector3<T>,
    check: fn(&'static str, T) -> Result<T, Error>,
) -> Result<(), Error> {
    for (field, v) in fields.into_iter().zip(value.iter()) {
        check(field, *v)?;
    }
    Ok(())
}

/// The names `"{name}[0]"`, `"{name}[1]"`, `"{name}[2]"` of a 3-vector's components, as
/// `&'static str` (a core error holds no allocated string).
#[macro_export]
macro_rules! components {
    ($name:literal) => {
        [
            concat!($name, "[0]"),
            concat!($name, "[1]"),
            concat!($name, "[2]"),
        ]
    };
}

/// Check that `value` is finite and strictly positive.
pub fn positive<T: crate::Real>(field: &'static str, value: T) -> Result<T, Error> {
    if finite(field, value)? > T::zero() {
        Ok(value)
    } else {
        Err(Error::invalid(field, Problem::NotPositive))
    }
}

/// Check that `value` is positive and its reciprocal finite: a time constant or an inertia
/// that a law divides by ([`Problem::Overflow`] for a subnormal one).
pub fn invertible<T: crate::Real>(field: &'static str, value: T) -> Result<T, Error> {
    if (T::one() / positive(field, value)?).is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, Problem::Overflow))
    }
}

/// Check that the product of two finite fields is finite; on overflow the error names
/// the one of larger magnitude ([`Problem::Overflow`]).
pub fn finite_product<T: crate::Real>(
    (a_field, a): (&'static str, T),
    (b_field, b): (&'static str, T),
) -> Result<T, Error> {
    let product = a * b;
    if product.is_finite() {
        Ok(product)
    } else {
        let field = if a.abs() >= b.abs() { a_field } else { b_field };
        Err(Error::invalid(field, Problem::Overflow))
    }
}
