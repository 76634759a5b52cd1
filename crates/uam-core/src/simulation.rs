//! Closed-loop flight: plant, autopilot and a disturbance estimator, at a fixed control
//! rate with zero-order hold, entirely allocation-free. Samples are handed to a caller's
//! sink one control step at a time.

use crate::allocation::Wrench;
use crate::autopilot::{Autopilot, Measurement};
use crate::error::{Error, finite, positive};
use crate::estimator::{DisturbanceEstimator, EstimatorInput};
use crate::params::NUM_ROTORS;
use crate::plant::{Plant, PlantState};
use crate::{Real, c};
use nalgebra::Vector3;

/// The disturbance acting on the rate dynamics (eqs. 22-24), in rad/s².
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Disturbance<T: Real> {
    /// No disturbance.
    #[default]
    None,
    /// A constant (d_p, d_q, d_r), as in the paper's cases 1 and 2.
    Constant(Vector3<T>),
}

impl<T: Real> Disturbance<T> {
    /// The disturbance at time `t` (s) in plant state `state`.
    pub fn at(&self, _t: T, _state: &PlantState<T>) -> Vector3<T> {
        match self {
            Disturbance::None => Vector3::zeros(),
            Disturbance::Constant(d) => *d,
        }
    }

    fn validated(self) -> Result<Self, Error> {
        if let Disturbance::Constant(d) = &self {
            for i in 0..3 {
                finite("disturbance", d[i])?;
            }
        }
        Ok(self)
    }
}

/// One command step: from `time` on, hold the attitude command `euler` (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCommand<T: Real> {
    /// Start time of this command (s).
    pub time: T,
    /// Commanded (φ, θ, ψ) (rad).
    pub euler: Vector3<T>,
}

/// The command in force at `t`: the last step whose time is ≤ t (zero before the first).
pub fn command_at<T: Real>(steps: &[StepCommand<T>], t: T) -> Vector3<T> {
    steps
        .iter()
        .take_while(|s| s.time <= t)
        .last()
        .map_or_else(Vector3::zeros, |s| s.euler)
}

/// One logged control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<T: Real> {
    /// Time (s).
    pub time: T,
    /// Euler angles (rad).
    pub euler: Vector3<T>,
    /// Body rates (rad/s).
    pub rates: Vector3<T>,
    /// Body velocity (m/s).
    pub velocity: Vector3<T>,
    /// NED position (m).
    pub position: Vector3<T>,
    /// Attitude command (rad).
    pub command: Vector3<T>,
    /// Body-rate command of the outer loop (rad/s).
    pub rate_command: Vector3<T>,
    /// Moment command of the inner loop (N·m).
    pub moment_command: Vector3<T>,
    /// Throttle commanded by the allocator.
    pub throttle: [T; NUM_ROTORS],
    /// The wrench [ΣF_z, L, M, N] the allocator could not produce.
    pub unallocated: [T; 4],
    /// The true disturbance on the rate dynamics as the autopilot's model sees it
    /// (rad/s²): measured ω̇ minus the model's I⁻¹(−ω×Iω + M) for the rotor moment M
    /// actually produced. Equals the injected disturbance when plant and model agree.
    pub disturbance: Vector3<T>,
    /// The estimator's d̂ (rad/s²).
    pub estimate: Vector3<T>,
    /// The estimator's variance ((rad/s²)²).
    pub estimate_variance: Vector3<T>,
}

/// A closed-loop flight: the plant (true parameters), the autopilot (its own model), the
/// disturbance, and timing. Configuration only; the state is a [`PlantState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoop<T: Real> {
    /// The plant.
    pub plant: Plant<T>,
    /// The autopilot.
    pub autopilot: Autopilot<T>,
    /// The disturbance on the rate dynamics.
    pub disturbance: Disturbance<T>,
    /// Control period (s); the plant is integrated with RK4 in `substeps` steps per period.
    pub dt: T,
    /// RK4 steps per control period (≥ 1).
    pub substeps: u32,
}

impl<T: Real> ClosedLoop<T> {
    /// Validate and build.
    pub fn new(
        plant: Plant<T>,
        autopilot: Autopilot<T>,
        disturbance: Disturbance<T>,
        dt: T,
        substeps: u32,
    ) -> Result<Self, Error> {
        positive("dt", dt)?;
        if substeps == 0 {
            return Err(Error::invalid("substeps", crate::Problem::NotPositive));
        }
        Ok(ClosedLoop {
            plant,
            autopilot,
            disturbance: disturbance.validated()?,
            dt,
            substeps,
        })
    }

    /// The plant state trimmed for hover: level, at rest, each rotor at the throttle the
    /// autopilot's allocator gives the hover wrench (uniform with all rotors working).
    pub fn hover_state(&self) -> PlantState<T> {
        let p = self.plant.params();
        let hover = Wrench {
            thrust: -p.mass * p.gravity,
            moment: Vector3::zeros(),
        };
        let mut state = PlantState::at_rest(T::zero());
        if let Ok(a) = self.autopilot.allocator().allocate(&hover) {
            state.rotors = a.throttle;
        }
        state
    }

    /// Fly `steps` control periods from `state`, commanded by `commands`, with
    /// `estimator`; each sample (taken at the start of its period) goes to `sink`.
    pub fn run<E, F>(
        &self,
        state: &mut PlantState<T>,
        commands: &[StepCommand<T>],
        steps: usize,
        estimator: &mut E,
        mut sink: F,
    ) -> Result<(), Error>
    where
        E: DisturbanceEstimator<T> + ?Sized,
        F: FnMut(&Sample<T>),
    {
        for command in commands {
            finite("commands.time", command.time)?;
            for i in 0..3 {
                finite("commands.euler", command.euler[i])?;
            }
        }
        let h = self.dt / c::<T>(f64::from(self.substeps));
        let model = self.autopilot.model();
        for k in 0..steps {
            let time = self.dt * c::<T>(k as f64);
            let measurement = Measurement {
                euler: state.euler(),
                rates: state.rates,
                velocity: state.velocity,
            };
            let command = command_at(commands, time);
            let input = EstimatorInput {
                time,
                measurement,
                command,
            };
            let estimate = estimator.estimate(&input)?;
            let out = self
                .autopilot
                .step(&measurement, &command, &estimate.mean)?;
            estimator.update(&input, &out.allocation.achieved.moment, self.dt)?;

            let d = self.disturbance.at(time, state);
            let forces = self.plant.forces(&state.rotors);
            let omega_dot = self
                .plant
                .angular_acceleration(&state.rates, &forces.moment, &d);
            let modelled = model.angular_acceleration(&state.rates, &forces.moment);
            let u = out.allocation.unallocated.to_vector();
            sink(&Sample {
                time,
                euler: measurement.euler,
                rates: state.rates,
                velocity: state.velocity,
                position: state.position,
                command,
                rate_command: out.rate_command,
                moment_command: out.moment_command,
                throttle: out.allocation.throttle,
                unallocated: [u.x, u.y, u.z, u.w],
                disturbance: omega_dot - modelled,
                estimate: estimate.mean,
                estimate_variance: estimate.variance,
            });
            for j in 0..self.substeps {
                let tj = time + h * c::<T>(f64::from(j));
                let dj = self.disturbance.at(tj, state);
                self.plant.step(state, &out.allocation.throttle, &dj, h)?;
            }
        }
        Ok(())
    }
}
