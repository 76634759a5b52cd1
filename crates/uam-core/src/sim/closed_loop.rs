//! Closed-loop flight: plant, autopilot, sensors, disturbance models and a disturbance
//! estimator, at a fixed control rate with zero-order hold, entirely allocation-free.
//! Samples are handed to a caller's sink one control step at a time.
//!
//! A flight is configured by a [`ClosedLoop`] (plant, autopilot, sensors, timing) and
//! flown by [`ClosedLoop::run`] (or step by step: [`ClosedLoop::start`], then
//! [`ClosedLoop::step`]) with a [`FlightPlan`]: the step commands and a
//! time-ordered list of [`TimedEvent`]s (rotor faults, payload changes, disturbance
//! switches), each taking effect at the start of the first control period at or after
//! its time. Faults, payloads and the allocator's knowledge change working copies inside
//! the run: the configuration is never modified.

use crate::compensator::{Compensated, OutputCheck, compensated_step_into};
use crate::control::Autopilot;
use crate::environment::{Disturbance, DisturbanceChange};
use crate::error::{Error, Problem, each3, finite, non_negative, positive};
use crate::estimation::{DisturbanceEstimator, EstimatorInput};
use crate::vehicle::Measurement;
use crate::vehicle::NUM_ROTORS;
use crate::vehicle::{Exogenous, PayloadChange, Plant, PlantState, first_non_finite};
use crate::vehicle::{SensorConfig, Sensors};
use crate::{Real, c};
use core::fmt;
use nalgebra::Vector3;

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

/// What happens at an event of the flight plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event<T: Real> {
    /// Rotor `rotor` (0-based) keeps `health` ∈ [0, 1] of its thrust from now on (0: it
    /// fails); the allocator is told after `detection_delay` (s, ≥ 0) and allocates as if
    /// it were healthy until then.
    RotorFault {
        /// Rotor index, 0-based.
        rotor: usize,
        /// Remaining effectiveness in [0, 1].
        health: T,
        /// Time until the allocator learns of it (s).
        detection_delay: T,
    },
    /// A payload is added or released (the autopilot's model does not know).
    Payload(PayloadChange<T>),
    /// The disturbance models change.
    Disturbance(DisturbanceChange<T>),
}

/// An [`Event`] at a time (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedEvent<T: Real> {
    /// When (s).
    pub time: T,
    /// What.
    pub event: Event<T>,
}

/// The commands and events of one flight, each sorted by time.
#[derive(Debug, Clone, Copy)]
pub struct FlightPlan<'a, T: Real> {
    /// Step commands.
    pub commands: &'a [StepCommand<T>],
    /// Events.
    pub events: &'a [TimedEvent<T>],
}

impl<'a, T: Real> FlightPlan<'a, T> {
    /// Commands only.
    pub fn commands(commands: &'a [StepCommand<T>]) -> Self {
        FlightPlan {
            commands,
            events: &[],
        }
    }

    /// Check every time and value (fields `"commands.time"`, `"commands.euler"`, and
    /// each event's own ([`TimedEvent::validated`]); [`Problem::NotSorted`] for a list
    /// out of time order, `"commands"` or `"events"`).
    pub fn validated(self) -> Result<Self, Error> {
        let mut last = None;
        for command in self.commands {
            finite("commands.time", command.time)?;
            for i in 0..3 {
                finite("commands.euler", command.euler[i])?;
            }
            if last.is_some_and(|t| command.time < t) {
                return Err(Error::invalid("commands", Problem::NotSorted));
            }
            last = Some(command.time);
        }
        let mut last = None;
        for e in self.events {
            e.validated()?;
            if last.is_some_and(|t| e.time < t) {
                return Err(Error::invalid("events", Problem::NotSorted));
            }
            last = Some(e.time);
        }
        Ok(self)
    }
}

impl<T: Real> TimedEvent<T> {
    /// Check the time and the event, the one place an event is checked (errors name the
    /// bare field): `"time"` finite; a fault's `"rotor"` < [`NUM_ROTORS`], `"health"`
    /// in [0, 1], `"detection_delay"` ≥ 0; a payload's fields
    /// ([`PayloadChange::validated`]); a disturbance change's `"rate[k]"` or
    /// `"wind[k]"` finite.
    pub fn validated(self) -> Result<Self, Error> {
        finite("time", self.time)?;
        match self.event {
            Event::RotorFault {
                rotor,
                health,
                detection_delay,
            } => {
                if rotor >= NUM_ROTORS {
                    return Err(Error::invalid("rotor", Problem::OutOfRange));
                }
                if !(finite("health", health)? >= T::zero() && health <= T::one()) {
                    return Err(Error::invalid("health", Problem::OutOfRange));
                }
                non_negative("detection_delay", detection_delay)?;
            }
            Event::Payload(p) => {
                p.validated()?;
            }
            Event::Disturbance(DisturbanceChange::AngularAcceleration(v)) => {
                each3(crate::components!("rate"), &v, finite)?;
            }
            Event::Disturbance(DisturbanceChange::MeanWind(v)) => {
                each3(crate::components!("wind"), &v, finite)?;
            }
        }
        Ok(self)
    }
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
    /// [`ClosedLoop::advance`]) from a [`PlantState`] such as [`ClosedLoop::hover_state`].
    pub fn start<'p>(&self, plan: &FlightPlan<'p, T>) -> Result<FlightState<'p, T>, RunError<T>> {
        let at = |error: Error| RunError {
            time: T::zero(),
            error,
        };
        let plan = plan.validated().map_err(at)?;
        let sensors = Sensors::new(self.sensors).map_err(at)?;
        Ok(FlightState {
            plan,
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

    /// The first half of a control step of `flight`: the events due at its time (see
    /// [`FlightPlan`]), the sensors' measurement of `state`, and the compensated step
    /// ([`compensated_step_into`]: estimate → control → allocate → update) with
    /// `estimator`.
    /// Then [`ClosedLoop::advance`] integrates the plant over the period. The control half
    /// is kept in `flight` (written in place, not moved) until the next step.
    pub fn control<'f, D, E>(
        &self,
        flight: &'f mut FlightState<'_, T>,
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
        while let Some(e) = flight
            .plan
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
        let command = command_at(flight.plan.commands, time);
        let input = EstimatorInput {
            time,
            measurement,
            command,
        };
        if estimator.wants_truth() {
            let omega_dot = flight
                .plant
                .rate_derivative(state, &exogenous)
                .map_err(fail)?;
            estimator.observe_truth(&model_sees(&flight.autopilot, state, &omega_dot));
        }
        // The result straight into the flight's control half, where `advance` reads it.
        compensated_step_into(
            &flight.autopilot,
            estimator,
            &input,
            self.dt,
            OutputCheck::Unchecked,
            &mut flight.control.step,
        )
        .map_err(fail)?;
        let control = &mut flight.control;
        control.exogenous = exogenous;
        control.time = time;
        control.truth = truth;
        control.measurement = measurement;
        control.command = command;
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
        flight: &mut FlightState<'_, T>,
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
        flight: &mut FlightState<'_, T>,
        state: &mut PlantState<T>,
        disturbance: &mut D,
        estimator: &mut E,
    ) -> Result<Sample<T>, RunError<T>>
    where
        D: Disturbance<T> + ?Sized,
        E: DisturbanceEstimator<T> + ?Sized,
    {
        let time = self.control(flight, state, disturbance, estimator)?.time;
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
            self.control(&mut flight, state, disturbance, estimator)?;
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

/// A flight in progress (the state of [`ClosedLoop`]'s stepping, apart from its
/// configuration and from the [`PlantState`]): the plan and how far it has come, the
/// sensors' state, and the working copies of the plant and the autopilot.
#[derive(Debug, Clone)]
pub struct FlightState<'p, T: Real> {
    plan: FlightPlan<'p, T>,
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

impl<T: Real> FlightState<'_, T> {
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
