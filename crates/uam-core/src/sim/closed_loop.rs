//! Closed-loop flight: plant, autopilot, sensors, disturbance models and a disturbance
//! estimator, at a fixed control rate with zero-order hold, entirely allocation-free.
//! Samples are handed to a caller's sink one control step at a time.
//!
//! A flight is configured by a [`ClosedLoop`] (plant, autopilot, sensors, timing) and
//! flown by [`ClosedLoop::run`] (or step by step: [`ClosedLoop::start`], then
//! [`ClosedLoop::step`]) with a [`FlightPlan`]: the step commands and a
//! time-ordered list of [`TimedEvent`](super::TimedEvent)s (rotor faults, payload changes, disturbance
//! switches), each taking effect at the start of the first control period at or after
//! its time. Faults, payloads and the allocator's knowledge change working copies inside
//! the run: the configuration is never modified.

use crate::compensator::{Compensated, OutputCheck, compensated_step_with};
use crate::control::{Autopilot, ExternalCommand};
use crate::environment::Disturbance;
use crate::error::{Error, Problem, positive};
use crate::estimation::{DisturbanceEstimator, EstimatorInput};
use crate::vehicle::Measurement;
use crate::vehicle::NUM_ROTORS;
use crate::vehicle::{Exogenous, Plant, PlantState, first_non_finite};
use crate::vehicle::{SensorConfig, Sensors};
use crate::{Real, c};
use core::fmt;
use nalgebra::Vector3;

use super::plan::{Event, FlightPlan, command_at};

/// One logged control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<T: Real> {
    /// Time (s).
    pub time: T,
    /// True Euler angles (rad).
    pub euler: Vector3<T>,
    /// True body rates (rad/s).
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
    /// (rad/s²): the true ω̇ minus the model's I⁻¹(−ω×Iω + M) for the moment M its
    /// allocator's Ψ gives for the rotors' actual states. Equals the injected disturbance
    /// when plant and model agree (no aerodynamics, CG offset, payload or fault).
    pub disturbance: Vector3<T>,
    /// Wind at the vehicle, NED (m/s).
    pub wind: Vector3<T>,
    /// Euler angles the flight computer measured (rad).
    pub measured_euler: Vector3<T>,
    /// Body rates the flight computer measured (rad/s).
    pub measured_rates: Vector3<T>,
    /// The estimator's d̂ (rad/s²).
    pub estimate: Vector3<T>,
    /// The estimator's variance ((rad/s²)²).
    pub estimate_variance: Vector3<T>,
}

/// Why a flight stopped: `error` at `time` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunError<T: Real> {
    /// Time of the control step at which it stopped (s).
    pub time: T,
    /// What went wrong.
    pub error: Error,
}

impl<T: Real> fmt::Display for RunError<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at t = {:.4} s: {}", self.time, self.error)
    }
}

impl<T: Real> core::error::Error for RunError<T> {}

/// A closed-loop flight: the plant (true parameters), the autopilot (its own model), the
/// sensors, and timing. Configuration only; the state is a [`PlantState`].
///
/// # Example
///
/// A 10° roll step from the hover trim, with no disturbance, at 1 kHz: after 4 s (eight
/// outer time constants τ_φ) the roll is on the command, pitch and yaw have stayed level,
/// and the tilt-compensated collective has held the altitude.
///
/// ```
/// use nalgebra::Vector3;
/// use uam_core::environment::NoDisturbance;
/// use uam_core::estimation::NoEstimate;
/// use uam_core::sim::{ClosedLoop, FlightPlan, StepCommand};
/// use uam_core::{AllocationMethod, Autopilot, AutopilotGains, Plant, VehicleParams};
///
/// fn main() -> Result<(), Box<dyn std::error::Error>> {
///     let vehicle = VehicleParams::<f64>::paper();
///     let gains = AutopilotGains::paper();
///     let autopilot = Autopilot::new(vehicle, gains, AllocationMethod::default(), [false; 8])?;
///     let flight = ClosedLoop::new(Plant::new(vehicle, [false; 8])?, autopilot, 1e-3, 1)?;
///     let command = Vector3::new(10f64.to_radians(), 0.0, 0.0);
///     let steps = [StepCommand { time: 0.0, euler: command }];
///     let (mut state, mut altitude_error) = (flight.hover_state(), 0.0f64);
///     let plan = FlightPlan::commands(&steps);
///     flight.run(&mut state, &plan, 4_000, &mut NoDisturbance, &mut NoEstimate, |sample| {
///         altitude_error = altitude_error.max(sample.position.z.abs())
///     })?;
///     assert!((state.euler() - command).norm() < 0.01f64.to_radians());
///     assert!(altitude_error < 0.05); // m
///     Ok(())
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoop<T: Real> {
    /// The plant.
    pub plant: Plant<T>,
    /// The autopilot.
    pub autopilot: Autopilot<T>,
    /// The sensors (perfect unless set with [`ClosedLoop::with_sensors`]).
    pub sensors: SensorConfig<T>,
    /// Control period (s); the plant is integrated with RK4 in `substeps` steps per period.
    pub dt: T,
    /// RK4 steps per control period (≥ 1).
    pub substeps: u32,
}

impl<T: Real> ClosedLoop<T> {
    /// Validate and build, with perfect sensors.
    pub fn new(
        plant: Plant<T>,
        autopilot: Autopilot<T>,
        dt: T,
        substeps: u32,
    ) -> Result<Self, Error> {
        positive("dt", dt)?;
        if substeps == 0 {
            return Err(Error::invalid("substeps", Problem::NotPositive));
        }
        Ok(ClosedLoop {
            plant,
            autopilot,
            sensors: SensorConfig::perfect(),
            dt,
            substeps,
        })
    }

    /// The same loop with sensor errors `sensors` (validated).
    pub fn with_sensors(mut self, sensors: SensorConfig<T>) -> Result<Self, Error> {
        self.sensors = sensors.validated()?;
        Ok(self)
    }

    /// The integration step dt / substeps (s).
    pub fn integration_step(&self) -> T {
        self.dt / c::<T>(f64::from(self.substeps))
    }

    /// The plant state trimmed for hover: level, at rest, each rotor at the throttle the
    /// autopilot's allocator gives the hover wrench (uniform with all rotors working).
    pub fn hover_state(&self) -> PlantState<T> {
        let p = self.autopilot.model();
        let hover = crate::control::Wrench {
            thrust: -p.mass * p.gravity,
            moment: Vector3::zeros(),
        };
        let mut state = PlantState::at_rest(T::zero());
        if let Ok(a) = self.autopilot.allocator().allocate(&hover) {
            state.rotors = a.throttle;
        }
        state
    }

    /// Start a flight along `plan` (validated): the working copies of the plant and the
    /// autopilot (faults, payloads and the allocator's knowledge change them, never the
    /// configuration), the sensors from their configuration, and the plan's position.
    /// Fly it with [`ClosedLoop::step`] (or [`ClosedLoop::control`] then
    /// [`ClosedLoop::advance`]; or [`ClosedLoop::sense`], [`ClosedLoop::actuate`] and
    /// [`ClosedLoop::advance`] for an external controller) from a [`PlantState`] such as
    /// [`ClosedLoop::hover_state`], handing each step the same `plan` (a different one is
    /// refused: `"plan"` [`Problem::Changed`]).
    pub fn start(&self, plan: &FlightPlan<'_, T>) -> Result<FlightState<T>, RunError<T>> {
        let at = |error: Error| RunError {
            time: T::zero(),
            error,
        };
        let plan = plan.validated().map_err(at)?;
        let sensors = Sensors::new(self.sensors).map_err(at)?;
        Ok(FlightState {
            plan: PlanId::of(&plan),
            sensors,
            plant: self.plant,
            autopilot: self.autopilot,
            known_health: *self.autopilot.allocator().health(),
            detections: [None; NUM_ROTORS],
            next_event: 0,
            step: 0,
            control: Control::zero(),
        })
    }

    /// The first half of a control step of `flight` along `plan`: the events due at its
    /// time (see [`FlightPlan`]), the sensors' measurement of `state`, and the compensated
    /// step ([`compensated_step_into`](crate::compensator::compensated_step_into): estimate → control → allocate → update) with
    /// `estimator` ([`ClosedLoop::sense`] then [`ClosedLoop::actuate`] with no external
    /// command). Then [`ClosedLoop::advance`] integrates the plant over the period. The
    /// control half is kept in `flight` (written in place, not moved) until the next step.
    pub fn control<'f, D, E>(
        &self,
        flight: &'f mut FlightState<T>,
        plan: &FlightPlan<'_, T>,
        state: &PlantState<T>,
        disturbance: &mut D,
        estimator: &mut E,
    ) -> Result<&'f Control<T>, RunError<T>>
    where
        D: Disturbance<T> + ?Sized,
        E: DisturbanceEstimator<T> + ?Sized,
    {
        self.sense(flight, plan, state, disturbance, estimator)?;
        self.actuate(flight, estimator, &ExternalCommand::None)
    }

    /// What the flight computer knows at the start of a control step of `flight` along
    /// `plan`: the events due at its time (see [`FlightPlan`]), the disturbance models'
    /// exogenous inputs, the sensors' measurement of `state` and the command in force
    /// (and, for an estimator that wants it, the true disturbance), kept in `flight`'s
    /// control half. Once per step, before [`ClosedLoop::actuate`]: an external
    /// controller reads the measurement here and chooses its command.
    pub fn sense<'f, D, E>(
        &self,
        flight: &'f mut FlightState<T>,
        plan: &FlightPlan<'_, T>,
        state: &PlantState<T>,
        disturbance: &mut D,
        estimator: &mut E,
    ) -> Result<&'f Control<T>, RunError<T>>
    where
        D: Disturbance<T> + ?Sized,
        E: DisturbanceEstimator<T> + ?Sized,
    {
        let time = self.dt * c::<T>(flight.step as f64);
        let fail = |error: Error| RunError { time, error };
        if PlanId::of(plan) != flight.plan {
            return Err(fail(Error::invalid("plan", Problem::Changed)));
        }
        while let Some(e) = plan
            .events
            .get(flight.next_event)
            .filter(|e| e.time <= time)
        {
            match e.event {
                Event::RotorFault {
                    rotor,
                    health,
                    detection_delay,
                } => {
                    flight.plant.set_rotor_health(rotor, health).map_err(fail)?;
                    flight.detections[rotor] = Some((e.time + detection_delay, health));
                }
                Event::Payload(p) => flight.plant.apply_payload(&p).map_err(fail)?,
                Event::Disturbance(change) => disturbance.apply(&change),
            }
            flight.next_event += 1;
        }
        let mut reload = false;
        for (rotor, pending) in flight.detections.iter_mut().enumerate() {
            if let Some((when, health)) = *pending {
                if when <= time {
                    flight.known_health[rotor] = health;
                    *pending = None;
                    reload = true;
                }
            }
        }
        if reload {
            flight
                .autopilot
                .set_rotor_health(&flight.known_health)
                .map_err(fail)?;
        }

        // The disturbance models at the start of the period, after its events (`advance`
        // holds them over the first substep).
        let exogenous = disturbance.sample(time, state);
        let truth = Measurement {
            euler: state.euler(),
            rates: state.rates,
            velocity: state.velocity,
        };
        let measurement = flight.sensors.measure(&truth, self.dt);
        let command = command_at(plan.commands, time);
        if estimator.wants_truth() {
            let omega_dot = flight
                .plant
                .rate_derivative(state, &exogenous)
                .map_err(fail)?;
            estimator.observe_truth(&model_sees(&flight.autopilot, state, &omega_dot));
        }
        let control = &mut flight.control;
        control.exogenous = exogenous;
        control.time = time;
        control.truth = truth;
        control.measurement = measurement;
        control.command = command;
        Ok(&flight.control)
    }

    /// The compensated step of the control step [`ClosedLoop::sense`] began
    /// ([`compensated_step_with`]: estimate → control, with `external` in place of the
    /// loops it replaces → allocate → update `estimator`), into `flight`'s control half,
    /// where [`ClosedLoop::advance`] reads the throttles.
    pub fn actuate<'f, E>(
        &self,
        flight: &'f mut FlightState<T>,
        estimator: &mut E,
        external: &ExternalCommand<T>,
    ) -> Result<&'f Control<T>, RunError<T>>
    where
        E: DisturbanceEstimator<T> + ?Sized,
    {
        let control = &mut flight.control;
        let time = control.time;
        let input = EstimatorInput {
            time,
            measurement: control.measurement,
            command: control.command,
        };
        // The result straight into the flight's control half, where `advance` reads it.
        compensated_step_with(
            &flight.autopilot,
            estimator,
            &input,
            external,
            self.dt,
            OutputCheck::Unchecked,
            &mut control.step,
        )
        .map_err(|error| RunError { time, error })?;
        Ok(&flight.control)
    }

    /// The second half of a control step of `flight`: the plant integrated over the
    /// control period from `state` with the throttles of its control half
    /// ([`ClosedLoop::control`], which must come first; the disturbance
    /// models sampled once per integration substep, the first sample taken by `control`). The step's [`Sample`] (taken at the
    /// start of the period) goes to `sink` after the first substep, as soon as it is
    /// known; an error in a later substep comes after it.
    pub fn advance<D, F>(
        &self,
        flight: &mut FlightState<T>,
        state: &mut PlantState<T>,
        disturbance: &mut D,
        sink: F,
    ) -> Result<(), RunError<T>>
    where
        D: Disturbance<T> + ?Sized,
        F: FnOnce(&Sample<T>),
    {
        let control = &flight.control;
        let time = control.time;
        let fail = |error: Error| RunError { time, error };
        let h = self.integration_step();
        let out = &control.step.output;
        let exogenous = control.exogenous;
        let sampled = *state;
        let omega_dot = flight
            .plant
            .step(state, &out.allocation.throttle, &exogenous, h)
            .map_err(fail)?;
        if let Some(part) = first_non_finite(state) {
            return Err(fail(Error::Diverged { state: part }));
        }
        let u = out.allocation.unallocated.to_vector();
        sink(&Sample {
            time,
            euler: control.truth.euler,
            rates: control.truth.rates,
            velocity: sampled.velocity,
            position: sampled.position,
            command: control.command,
            rate_command: out.rate_command,
            moment_command: out.moment_command,
            throttle: out.allocation.throttle,
            unallocated: [u.x, u.y, u.z, u.w],
            disturbance: model_sees(&flight.autopilot, &sampled, &omega_dot),
            estimate: control.step.estimate.mean,
            estimate_variance: control.step.estimate.variance,
            wind: exogenous.wind,
            measured_euler: control.measurement.euler,
            measured_rates: control.measurement.rates,
        });
        for j in 1..self.substeps {
            let exo = disturbance.sample(time + h * c::<T>(f64::from(j)), state);
            flight
                .plant
                .step(state, &out.allocation.throttle, &exo, h)
                .map_err(fail)?;
            if let Some(part) = first_non_finite(state) {
                return Err(fail(Error::Diverged { state: part }));
            }
        }
        flight.step += 1;
        Ok(())
    }

    /// One whole control step of `flight` ([`ClosedLoop::control`] then
    /// [`ClosedLoop::advance`]) from `state`; its sample.
    pub fn step<D, E>(
        &self,
        flight: &mut FlightState<T>,
        plan: &FlightPlan<'_, T>,
        state: &mut PlantState<T>,
        disturbance: &mut D,
        estimator: &mut E,
    ) -> Result<Sample<T>, RunError<T>>
    where
        D: Disturbance<T> + ?Sized,
        E: DisturbanceEstimator<T> + ?Sized,
    {
        let time = self
            .control(flight, plan, state, disturbance, estimator)?
            .time;
        let mut sample = None;
        self.advance(flight, state, disturbance, |s| sample = Some(*s))?;
        sample.ok_or(RunError {
            time,
            error: Error::invalid("substeps", Problem::NotPositive),
        })
    }

    /// Fly `steps` control periods from `state` along `plan`, with the disturbance models
    /// `disturbance` (sampled once per integration substep) and `estimator`; each sample
    /// (taken at the start of its period) goes to `sink`. The disturbance models,
    /// estimator and sensors start from their current state (the sensors from their
    /// configuration). [`ClosedLoop::start`] and [`ClosedLoop::step`] step by step.
    pub fn run<D, E, F>(
        &self,
        state: &mut PlantState<T>,
        plan: &FlightPlan<'_, T>,
        steps: usize,
        disturbance: &mut D,
        estimator: &mut E,
        mut sink: F,
    ) -> Result<(), RunError<T>>
    where
        D: Disturbance<T> + ?Sized,
        E: DisturbanceEstimator<T> + ?Sized,
        F: FnMut(&Sample<T>),
    {
        let mut flight = self.start(plan)?;
        for _ in 0..steps {
            self.control(&mut flight, plan, state, disturbance, estimator)?;
            self.advance(&mut flight, state, disturbance, &mut sink)?;
        }
        Ok(())
    }
}

/// The disturbance on the rate dynamics as `autopilot`'s model sees it in `state` whose
/// true angular acceleration is `omega_dot` (rad/s²): ω̇ minus the model's
/// I⁻¹(−ω×Iω + M), M the moment its allocator's Ψ gives for the rotors' actual states
/// ([`Sample::disturbance`], and what a [`crate::estimation::TruthEstimator`] is handed).
fn model_sees<T: Real>(
    autopilot: &Autopilot<T>,
    state: &PlantState<T>,
    omega_dot: &Vector3<T>,
) -> Vector3<T> {
    let w = autopilot.allocator().effectiveness()
        * nalgebra::SVector::<T, NUM_ROTORS>::from(state.rotors);
    omega_dot
        - autopilot
            .model()
            .angular_acceleration(&state.rates, &Vector3::new(w.y, w.z, w.w))
}

/// Which plan a flight started with: where its lists are and how long (a flight's plan is
/// borrowed at each step, not kept, so that the state owns nothing borrowed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct PlanId {
    commands: (usize, usize),
    events: (usize, usize),
}

impl PlanId {
    fn of<T: Real>(plan: &FlightPlan<'_, T>) -> Self {
        PlanId {
            commands: (plan.commands.as_ptr() as usize, plan.commands.len()),
            events: (plan.events.as_ptr() as usize, plan.events.len()),
        }
    }
}

/// A flight in progress (the state of [`ClosedLoop`]'s stepping, apart from its
/// configuration, its [`FlightPlan`] and the [`PlantState`]): how far it has come along
/// its plan, the sensors' state, and the working copies of the plant and the autopilot.
#[derive(Debug, Clone)]
pub struct FlightState<T: Real> {
    plan: PlanId,
    sensors: Sensors<T>,
    plant: Plant<T>,
    autopilot: Autopilot<T>,
    known_health: [T; NUM_ROTORS],
    detections: [Option<(T, T)>; NUM_ROTORS],
    next_event: usize,
    step: usize,
    /// The control half of the step in progress (see [`ClosedLoop::control`]).
    control: Control<T>,
}

impl<T: Real> FlightState<T> {
    /// Control steps flown.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// The working copy of the plant (with the faults and payloads so far).
    pub fn plant(&self) -> &Plant<T> {
        &self.plant
    }

    /// The working copy of the autopilot (with the rotor health it was told).
    pub fn autopilot(&self) -> &Autopilot<T> {
        &self.autopilot
    }

    /// The control half of the step in progress (after [`ClosedLoop::sense`]: what the
    /// flight computer measured and the command in force, and the true state).
    pub fn control(&self) -> &Control<T> {
        &self.control
    }
}

/// The first half of a control step ([`ClosedLoop::control`]): what the flight computer
/// measured and commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Control<T: Real> {
    /// Time of the step (s).
    pub time: T,
    /// The true state as a measurement.
    pub truth: Measurement<T>,
    /// What the sensors gave.
    pub measurement: Measurement<T>,
    /// The attitude command in force (rad).
    pub command: Vector3<T>,
    /// The compensated step's result: the autopilot's output and the estimate it used.
    pub step: Compensated<T>,
    /// The disturbance models' exogenous inputs at the start of the period, after its
    /// events.
    pub exogenous: Exogenous<T>,
}

impl<T: Real> Control<T> {
    /// Before the first step: all zero.
    fn zero() -> Self {
        let m = Measurement {
            euler: Vector3::zeros(),
            rates: Vector3::zeros(),
            velocity: Vector3::zeros(),
        };
        Control {
            time: T::zero(),
            truth: m,
            measurement: m,
            command: Vector3::zeros(),
            step: Compensated::zero(),
            exogenous: Exogenous::none(),
        }
    }
}
