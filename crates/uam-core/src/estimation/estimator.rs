//! Disturbance estimators that plug into the inner loop (eqs. 28-30) through one small
//! interface, [`DisturbanceEstimator`]. All are allocation-free and fit for a flight
//! computer.
//!
//! * [`NoEstimate`]: the baseline autopilot, d̂ = 0.
//! * [`Oracle`]: the injected disturbance, for reference only.
//! * [`TruthEstimator`]: the plant's true lumped disturbance each step, handed over by the
//!   simulator: the floor of every estimator in this autopilot (simulation only).
//! * [`DisturbanceObserver`](crate::estimation::DisturbanceObserver): the nonlinear disturbance observer of Chen (2004).
//! * [`GpEstimator`](crate::estimation::GpEstimator): one Gaussian process per axis (section 3.2); posterior mean as d̂,
//!   posterior variance alongside.

use crate::Real;
use crate::error::{Error, Problem};
use crate::vehicle::Measurement;
use nalgebra::Vector3;

/// What an estimator sees each control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorInput<T: Real> {
    /// Time (s).
    pub time: T,
    /// The measurement the autopilot uses.
    pub measurement: Measurement<T>,
    /// The attitude command (rad).
    pub command: Vector3<T>,
}

/// An estimate of the disturbance on the rate dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<T: Real> {
    /// d̂ (rad/s²).
    pub mean: Vector3<T>,
    /// Variance of d̂ ((rad/s²)²) where the estimator has one, else zero.
    pub variance: Vector3<T>,
}

impl<T: Real> Estimate<T> {
    /// A point estimate without variance.
    pub fn point(mean: Vector3<T>) -> Self {
        Estimate {
            mean,
            variance: Vector3::zeros(),
        }
    }
}

/// A disturbance estimator for the inner loop. Each control step: [`estimate`] for this
/// step's measurement (it changes nothing: calling it twice gives the same answer), then,
/// after allocation, [`update`] with the same input and the estimate it gave, which
/// advances the estimator's state.
///
/// [`estimate`]: DisturbanceEstimator::estimate
/// [`update`]: DisturbanceEstimator::update
pub trait DisturbanceEstimator<T: Real> {
    /// The estimate to use in this control step; no side effect.
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error>;

    /// After allocation: advance the state with this step's input, the `estimate` that
    /// [`DisturbanceEstimator::estimate`] returned for it (so that it is not computed
    /// twice), and the moment the allocator actually produced (not the one requested, so
    /// that an observer does not wind up while the rotors saturate).
    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        _allocated_moment: &Vector3<T>,
        _dt: T,
    ) -> Result<(), Error> {
        Ok(())
    }

    /// Whether this estimator reads the plant's true lumped disturbance (only a
    /// [`TruthEstimator`] does): a simulator computes it for such an estimator each
    /// control step and hands it over with [`DisturbanceEstimator::observe_truth`]
    /// before [`DisturbanceEstimator::estimate`]; for any other it computes nothing.
    fn wants_truth(&self) -> bool {
        false
    }

    /// Before this step's [`DisturbanceEstimator::estimate`]: the plant's true lumped
    /// disturbance on the rate dynamics as the autopilot's model sees it (rad/s²), from a
    /// simulator, for an estimator that [`wants_truth`](DisturbanceEstimator::wants_truth).
    fn observe_truth(&mut self, _disturbance: &Vector3<T>) {}
}

impl<T: Real, E: DisturbanceEstimator<T> + ?Sized> DisturbanceEstimator<T> for &mut E {
    fn wants_truth(&self) -> bool {
        (**self).wants_truth()
    }
    fn observe_truth(&mut self, disturbance: &Vector3<T>) {
        (**self).observe_truth(disturbance)
    }
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        (**self).estimate(input)
    }
    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        (**self).update(input, estimate, m, dt)
    }
}

/// No compensation: the baseline autopilot.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoEstimate;

impl<T: Real> DisturbanceEstimator<T> for NoEstimate {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(Vector3::zeros()))
    }
}

/// The injected disturbance itself (rad/s²): a reference for what perfect knowledge of
/// the disturbance achieves. With an inertia error it is *not* the whole lumped
/// disturbance the model sees.
#[derive(Debug, Clone, Copy)]
pub struct Oracle<T: Real>(pub Vector3<T>);

impl<T: Real> DisturbanceEstimator<T> for Oracle<T> {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(self.0))
    }
}

/// The plant's true lumped disturbance, each control step (rad/s²): everything that makes
/// ω̇ differ from the autopilot's model I⁻¹(−ω × Iω + M) given the moment M the rotors
/// actually produce (the model's effectiveness Ψ times the rotors' states): the injected
/// d, the inertia error, rotor and body aerodynamics, a CG offset, a payload, a fault not
/// yet detected. A simulator computes it ([`crate::sim::ClosedLoop`], the
/// [`crate::sim::Sample::disturbance`] of the same step) and hands it over through
/// [`DisturbanceEstimator::observe_truth`]; this estimator returns it as d̂. No estimator
/// that sees only the measurements can know more of the disturbance acting now, so it is
/// the floor of every estimator in this autopilot (a reference, never flown: a flight
/// computer has no truth, and [`DisturbanceEstimator::estimate`] then refuses with
/// `"true_disturbance"` [`Problem::Missing`]).
///
/// Delayed ([`Self::delayed`]) it returns the truth of `delay_steps` control steps before
/// (zero before there is one): the most an estimator can know from measurements that
/// arrive as late as the sensors deliver them. It is not a floor for one that also
/// predicts from the commands it gives (a disturbance that follows the moment is known
/// without the delay).
#[derive(Debug, Clone, Copy)]
pub struct TruthEstimator<T: Real> {
    truth: Option<Vector3<T>>,
    delay_steps: usize,
    /// The truths of the last [`MAX_TRUTH_DELAY`] steps, by step number modulo it.
    history: [Vector3<T>; MAX_TRUTH_DELAY],
    steps: usize,
}

/// The longest delay of a [`TruthEstimator`] (control steps).
pub const MAX_TRUTH_DELAY: usize = 16;

impl<T: Real> Default for TruthEstimator<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> TruthEstimator<T> {
    /// Without a truth yet; the truth of this step.
    pub fn new() -> Self {
        TruthEstimator {
            truth: None,
            delay_steps: 0,
            history: [Vector3::zeros(); MAX_TRUTH_DELAY],
            steps: 0,
        }
    }

    /// The truth of `delay_steps` control steps before. Errors: `"delay_steps"`
    /// [`Problem::OutOfRange`] above [`MAX_TRUTH_DELAY`].
    pub fn delayed(delay_steps: usize) -> Result<Self, Error> {
        if delay_steps > MAX_TRUTH_DELAY {
            return Err(Error::invalid("delay_steps", Problem::OutOfRange));
        }
        Ok(TruthEstimator {
            delay_steps,
            ..Self::new()
        })
    }
}

impl<T: Real> DisturbanceEstimator<T> for TruthEstimator<T> {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let now = self
            .truth
            .ok_or(Error::invalid("true_disturbance", Problem::Missing))?;
        let d = if self.delay_steps == 0 {
            now
        } else {
            match self.steps.checked_sub(self.delay_steps) {
                Some(step) => self.history[step % MAX_TRUTH_DELAY],
                None => Vector3::zeros(),
            }
        };
        Ok(Estimate::point(d))
    }

    /// This step's truth is kept for the delayed estimate, and used up: the next step
    /// needs its own.
    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        _allocated_moment: &Vector3<T>,
        _dt: T,
    ) -> Result<(), Error> {
        if let Some(d) = self.truth.take() {
            self.history[self.steps % MAX_TRUTH_DELAY] = d;
            self.steps += 1;
        }
        Ok(())
    }

    fn wants_truth(&self) -> bool {
        true
    }

    fn observe_truth(&mut self, disturbance: &Vector3<T>) {
        self.truth = Some(*disturbance);
    }
}
