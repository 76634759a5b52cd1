//! The compensated control step, written once: estimate → control → allocate → update.
//!
//! The Python binding's `Autopilot.step`, the C ABI's `uamgpr_step`, the simulator's
//! [`crate::sim::ClosedLoop`] and the benches all call [`compensated_step_into`] (or
//! [`compensated_step`], the same step returning its result by value). The
//! configuration (the [`Autopilot`]: model, gains, allocator) is kept apart from the
//! state (the estimator's), as idsp keeps `Lowpass` apart from `LowpassState`: the step
//! reads the one and advances the other. Allocation-free; errors as values.

use crate::Real;
use crate::control::{Allocation, Autopilot, AutopilotOutput, ExternalCommand, Wrench};
use crate::error::{Error, Problem};
use crate::estimation::{DisturbanceEstimator, Estimate, EstimatorInput};
use crate::vehicle::NUM_ROTORS;
use nalgebra::Vector3;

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
    /// All zero: no command, no estimate (before a first step).
    pub fn zero() -> Self {
        let w = Wrench {
            thrust: T::zero(),
            moment: Vector3::zeros(),
        };
        Compensated {
            output: AutopilotOutput {
                rate_command: Vector3::zeros(),
                moment_command: Vector3::zeros(),
                thrust_command: T::zero(),
                allocation: Allocation {
                    throttle: [T::zero(); NUM_ROTORS],
                    achieved: w,
                    unallocated: w,
                },
            },
            estimate: Estimate::point(Vector3::zeros()),
        }
    }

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
/// estimator is updated with the allocated moment over the control period `dt` (s). The
/// result is written into `out` in place (a flight loop keeps it where the plant reads
/// it, with no copy of the ~200-byte result per step); on an error `out` may hold part
/// of this step, so a flight computer keeps its last valid output elsewhere (the C ABI
/// does). [`compensated_step`] returns it by value instead.
///
/// Errors: the estimator's, the autopilot's ([`Error::EulerSingularity`], invalid
/// measurement or command), `"output"` [`Problem::NotFinite`] under
/// [`OutputCheck::Finite`] (the estimator then not updated), and the estimator update's
/// (`"dt"` not positive, ...).
pub fn compensated_step_into<T, E>(
    autopilot: &Autopilot<T>,
    estimator: &mut E,
    input: &EstimatorInput<T>,
    dt: T,
    check: OutputCheck,
    out: &mut Compensated<T>,
) -> Result<(), Error>
where
    T: Real,
    E: DisturbanceEstimator<T> + ?Sized,
{
    compensated_step_with(
        autopilot,
        estimator,
        input,
        &ExternalCommand::None,
        dt,
        check,
        out,
    )
}

/// [`compensated_step_into`] with an external controller's `external` command in place
/// of the loops it replaces ([`Autopilot::step_with`]); the estimator is updated with the
/// moment achieved, as in every step. [`ExternalCommand::None`] is
/// [`compensated_step_into`].
pub fn compensated_step_with<T, E>(
    autopilot: &Autopilot<T>,
    estimator: &mut E,
    input: &EstimatorInput<T>,
    external: &ExternalCommand<T>,
    dt: T,
    check: OutputCheck,
    out: &mut Compensated<T>,
) -> Result<(), Error>
where
    T: Real,
    E: DisturbanceEstimator<T> + ?Sized,
{
    out.estimate = estimator.estimate(input)?;
    out.output = autopilot.step_with(
        &input.measurement,
        &input.command,
        &out.estimate.mean,
        external,
    )?;
    if check == OutputCheck::Finite && !out.is_finite() {
        return Err(Error::invalid("output", Problem::NotFinite));
    }
    estimator.update(
        input,
        &out.estimate,
        &out.output.allocation.achieved.moment,
        dt,
    )
}

/// [`compensated_step_into`], its result returned by value (the binding, the C ABI, a
/// single step); the arithmetic is the same.
#[inline]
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
    let mut out = Compensated::zero();
    compensated_step_into(autopilot, estimator, input, dt, check, &mut out)?;
    Ok(out)
}
