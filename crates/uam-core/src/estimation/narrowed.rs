//! An estimator of a narrower scalar type inside a wider loop (f32 in f64).

use crate::Real;
use crate::error::Error;
use crate::estimation::DisturbanceEstimator;
use crate::estimation::Estimate;
use crate::estimation::EstimatorInput;
use crate::vehicle::Measurement;
use nalgebra::Vector3;

/// An estimator of scalar `S` (e.g. an `f32` [`GpEstimator`](crate::estimation::GpEstimator), as a single-precision
/// flight computer holds it) inside a loop of scalar `T` (e.g. the `f64` simulation):
/// every input is converted down to `S` (rounded to nearest), the estimate is computed
/// and advanced entirely in `S`, and the estimate and variance are converted up to `T`
/// (exactly, when `T` holds every `S`). So a flight with it differs from one with the `T`
/// estimator only by the estimator's precision. No allocation, no state of its own: the
/// estimate that [`DisturbanceEstimator::update`] receives is converted down again, which
/// gives back the inner estimator's own estimate exactly when `S → T → S` round-trips
/// (f32 → f64 → f32 does).
#[derive(Debug, Clone)]
pub struct Narrowed<S, E> {
    pub(crate) inner: E,
    pub(crate) scalar: core::marker::PhantomData<fn() -> S>,
}

impl<S: Real, E: DisturbanceEstimator<S>> Narrowed<S, E> {
    /// Run `inner` (an estimator of scalar `S`) in a loop of another scalar.
    pub fn new(inner: E) -> Self {
        Narrowed {
            inner,
            scalar: core::marker::PhantomData,
        }
    }

    /// The estimator inside.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

/// `x` in the scalar `S`, rounded to nearest, by way of f64 (exact for f32 and f64, so
/// f64 → f32 rounds once and f32 → f64 is exact).
pub(crate) fn cast<T: Real, S: Real>(x: T) -> S {
    nalgebra::convert::<f64, S>(nalgebra::convert_unchecked::<T, f64>(x))
}

pub(crate) fn down3<T: Real, S: Real>(v: &Vector3<T>) -> Vector3<S> {
    v.map(cast)
}

pub(crate) fn down_input<T: Real, S: Real>(input: &EstimatorInput<T>) -> EstimatorInput<S> {
    let m = &input.measurement;
    EstimatorInput {
        time: cast(input.time),
        measurement: Measurement {
            euler: down3(&m.euler),
            rates: down3(&m.rates),
            velocity: down3(&m.velocity),
        },
        command: down3(&input.command),
    }
}

impl<T: Real, S: Real, E: DisturbanceEstimator<S>> DisturbanceEstimator<T> for Narrowed<S, E> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let e = self.inner.estimate(&down_input(input))?;
        Ok(Estimate {
            mean: e.mean.map(cast),
            variance: e.variance.map(cast),
        })
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        allocated_moment: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        let estimate = Estimate {
            mean: down3(&estimate.mean),
            variance: down3(&estimate.variance),
        };
        self.inner.update(
            &down_input(input),
            &estimate,
            &down3(allocated_moment),
            cast(dt),
        )
    }
}
