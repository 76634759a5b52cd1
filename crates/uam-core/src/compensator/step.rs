//! The compensated control step, written once: estimate → control → allocate → update.
//!
//! The Python binding's `Autopilot.step`, the C ABI's `uamgpr_step`, the simulator's
//! [`crate::sim::ClosedLoop`] and the benches all call [`compensated_step`]. The
//! configuration (the [`Autopilot`]: model, gains, allocator) is kept apart from the
//! state (the estimator's), as idsp keeps `Lowpass` apart from `LowpassState`: the step
//! reads the one and advances the other. Allocation-free; errors as values.

use crate::Real;
use crate::control::{Autopilot, AutopilotOutput};
use crate::error::{Error, Problem};
use crate::estimation::{DisturbanceEstimator, Estimate, EstimatorInput};

/// What a compensated step does with a control output that is not finite (NaN or
/// infinite in the throttles, the commands or the estimate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputCheck {
    /// Hand it on and update the estimator with it: the simulator, whose plant reports a
    /// diverging flight by the part of its state that diverged.
    #[default]
    Unchecked,
    /// Refuse it before the estimator learns from it (`"output"` [`Problem::NotFinite`],
    /// the estimator's state unchanged): a flight computer, which then holds its last
    /// valid command (the C ABI).
    Finite,
}

/// One compensated step's result: the autopilot's output and the estimate it used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compensated<T: Real> {
    /// The autopilot's output (commands and allocation).
    pub output: AutopilotOutput<T>,
    /// The estimator's estimate this step (mean d̂ fed to the inner loop, and variance).
    pub estimate: Estimate<T>,
}

impl<T: Real> Compensated<T> {
    /// Whether every value is finite: throttles, estimate, rate, moment and thrust
    /// commands.
    pub fn is_finite(&self) -> bool {
        let all = |v: &[T]| v.iter().all(|x| x.is_finite());
        let o = &self.output;
        all(&o.allocation.throttle)
            && all(self.estimate.mean.as_slice())
            && all(self.estimate.variance.as_slice())
            && all(o.rate_command.as_slice())
            && all(o.moment_command.as_slice())
            && o.thrust_command.is_finite()
    }
}

/// One control step with a disturbance estimator: `estimator` estimates d̂ for `input`,
/// `autopilot` computes the commands with it and allocates, then (after `check`) the
/// estimator is updated with the allocated moment over the control period `dt` (s).
///
/// Errors: the estimator's, the autopilot's ([`Error::EulerSingularity`], invalid
/// measurement or command), `"output"` [`Problem::NotFinite`] under
/// [`OutputCheck::Finite`], and the estimator update's (`"dt"` not positive, ...).
pub fn compensated_step<T, E>(
    autopilot: &Autopilot<T>,
    estimator: &mut E,
    input: &EstimatorInput<T>,
    dt: T,
    check: OutputCheck,
) -> Result<Compensated<T>, Error>
where
    T: Real,
    E: DisturbanceEstimator<T> + ?Sized,
{
    let estimate = estimator.estimate(input)?;
    let output = autopilot.step(&input.measurement, &input.command, &estimate.mean)?;
    let step = Compensated { output, estimate };
    if check == OutputCheck::Finite && !step.is_finite() {
        return Err(Error::invalid("output", Problem::NotFinite));
    }
    estimator.update(input, &estimate, &output.allocation.achieved.moment, dt)?;
    Ok(step)
}
