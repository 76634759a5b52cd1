//! A flight's plan: the attitude step commands and the time-ordered events (rotor
//! faults, payload changes, disturbance switches) of a [`super::ClosedLoop`] flight.

use crate::Real;
use crate::environment::DisturbanceChange;
use crate::error::{Error, Problem, each3, finite, non_negative};
use crate::vehicle::{NUM_ROTORS, PayloadChange};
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
