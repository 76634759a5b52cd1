//! The events of a flight as frozen classes validated once, by the core
//! ([`TimedEvent::validated`]): `RotorFaultEvent`, `PayloadEvent`, `DisturbanceEvent`.
//! As in `conditions`, each takes SI keywords and a `path` (`"events[0]"`), and the
//! core's bare field is reported under it (`events[0].health`).

use crate::conditions::{WindConfig, at_path, no_note, tuple3};
use crate::convert::*;

use pyo3::prelude::*;
use uam_core::environment::DisturbanceChange;
use uam_core::sim::{Event, TimedEvent};
use uam_core::{NUM_ROTORS, PayloadChange};

fn fault_note(field: &str) -> &'static str {
    const { assert!(NUM_ROTORS == 8) };
    match field {
        "rotor" => ": rotors are numbered 1..8",
        "health" => ": 0..1",
        _ => "",
    }
}

fn event_at(
    path: &str,
    time: f64,
    event: Event<f64>,
    note: fn(&str) -> &'static str,
) -> PyResult<TimedEvent<f64>> {
    TimedEvent { time, event }
        .validated()
        .map_err(|e| at_path(path, e, note))
}

/// At `time` (s) rotor number `rotor` (1..8; the core's index is `rotor − 1`) keeps
/// `health` of its thrust, the allocator told `detection_delay` s later
/// ([`TimedEvent::validated`]'s check).
#[pyclass(
    frozen,
    name = "RotorFaultEvent",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct RotorFaultEvent {
    pub(crate) inner: TimedEvent<f64>,
}

#[pymethods]
impl RotorFaultEvent {
    #[new]
    #[pyo3(signature = (*, time, rotor, health, detection_delay, path="rotor_fault"))]
    fn new(
        time: &Bound<'_, PyAny>,
        rotor: &Bound<'_, PyAny>,
        health: &Bound<'_, PyAny>,
        detection_delay: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let number = integer(rotor, &format!("{path}.rotor"), i64::MIN, i64::MAX)?;
        // Rotor k is index k − 1; a number outside 1..8 becomes an index the core refuses.
        let index = usize::try_from(number - 1).unwrap_or(usize::MAX);
        let event = Event::RotorFault {
            rotor: index,
            health: real(health, &format!("{path}.health"))?,
            detection_delay: real(detection_delay, &format!("{path}.detection_delay"))?,
        };
        let time = real(time, &format!("{path}.time"))?;
        Ok(RotorFaultEvent {
            inner: event_at(path, time, event, fault_note)?,
        })
    }
    /// When (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time
    }
    /// Rotor number (1..8).
    #[getter]
    fn rotor(&self) -> usize {
        match self.inner.event {
            Event::RotorFault { rotor, .. } => rotor + 1,
            _ => unreachable!("a RotorFaultEvent holds a rotor fault"),
        }
    }
    /// Fraction of its thrust the rotor keeps.
    #[getter]
    fn health(&self) -> f64 {
        match self.inner.event {
            Event::RotorFault { health, .. } => health,
            _ => unreachable!("a RotorFaultEvent holds a rotor fault"),
        }
    }
    /// Until the allocator learns of it (s).
    #[getter]
    fn detection_delay(&self) -> f64 {
        match self.inner.event {
            Event::RotorFault {
                detection_delay, ..
            } => detection_delay,
            _ => unreachable!("a RotorFaultEvent holds a rotor fault"),
        }
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!(
            "RotorFaultEvent(time={}, rotor={}, health={}, detection_delay={})",
            self.time(),
            self.rotor(),
            self.health(),
            self.detection_delay()
        )
    }
}

/// At `time` (s) a payload of `mass` (kg, negative: released) at `position` (body FRD,
/// m) ([`TimedEvent::validated`]'s check).
#[pyclass(frozen, name = "PayloadEvent", module = "uamgpr._core", from_py_object)]
#[derive(Clone, Debug)]
pub struct PayloadEvent {
    pub(crate) inner: TimedEvent<f64>,
    payload: PayloadChange<f64>,
}

#[pymethods]
impl PayloadEvent {
    #[new]
    #[pyo3(signature = (*, time, mass, position, path="payload_change"))]
    fn new(
        time: &Bound<'_, PyAny>,
        mass: &Bound<'_, PyAny>,
        position: &Bound<'_, PyAny>,
        path: &str,
    ) -> PyResult<Self> {
        let payload = PayloadChange {
            mass: real(mass, &format!("{path}.mass"))?,
            position: real3(position, &format!("{path}.position"))?,
        };
        let time = real(time, &format!("{path}.time"))?;
        Ok(PayloadEvent {
            inner: event_at(path, time, Event::Payload(payload), no_note)?,
            payload,
        })
    }
    /// When (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time
    }
    /// Mass added (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.payload.mass
    }
    /// Where (body FRD, m).
    #[getter]
    fn position(&self) -> (f64, f64, f64) {
        tuple3(&self.payload.position)
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
    fn __repr__(&self) -> String {
        format!(
            "PayloadEvent(time={}, mass={}, position={:?})",
            self.time(),
            self.mass(),
            self.position()
        )
    }
}

/// At `time` (s) the constant rate disturbance becomes `rate` (rad/s²) and/or the mean
/// wind becomes `wind`: one or two core events, the rate first
/// ([`TimedEvent::validated`]'s check).
#[pyclass(
    frozen,
    name = "DisturbanceEvent",
    module = "uamgpr._core",
    from_py_object
)]
#[derive(Clone, Debug)]
pub struct DisturbanceEvent {
    pub(crate) time: f64,
    pub(crate) rate: Option<TimedEvent<f64>>,
    pub(crate) wind: Option<TimedEvent<f64>>,
}

impl DisturbanceEvent {
    /// The core events, in flight order.
    pub(crate) fn events(&self) -> impl Iterator<Item = TimedEvent<f64>> + '_ {
        self.rate.iter().chain(self.wind.iter()).copied()
    }
}

#[pymethods]
impl DisturbanceEvent {
    #[new]
    #[pyo3(signature = (*, time, rate=None, wind=None, path="disturbance_change"))]
    fn new(
        time: &Bound<'_, PyAny>,
        rate: Option<&Bound<'_, PyAny>>,
        wind: Option<&WindConfig>,
        path: &str,
    ) -> PyResult<Self> {
        let time = real(time, &format!("{path}.time"))?;
        let rate = rate
            .map(|r| {
                let v = real3(r, &format!("{path}.rate"))?;
                let change = Event::Disturbance(DisturbanceChange::AngularAcceleration(v));
                event_at(path, time, change, no_note)
            })
            .transpose()?;
        let wind = wind
            .map(|w| {
                let change = Event::Disturbance(DisturbanceChange::MeanWind(w.inner));
                event_at(path, time, change, no_note)
            })
            .transpose()?;
        if rate.is_none() && wind.is_none() {
            uam_core::error::finite("time", time).map_err(|e| at_path(path, e, no_note))?;
        }
        Ok(DisturbanceEvent { time, rate, wind })
    }
    /// When (s).
    #[getter]
    fn time(&self) -> f64 {
        self.time
    }
    /// The new rate disturbance (rad/s²), or None.
    #[getter]
    fn rate(&self) -> Option<(f64, f64, f64)> {
        match self.rate?.event {
            Event::Disturbance(DisturbanceChange::AngularAcceleration(v)) => Some(tuple3(&v)),
            _ => None,
        }
    }
    /// The new mean wind (NED, m/s), or None.
    #[getter]
    fn wind(&self) -> Option<(f64, f64, f64)> {
        match self.wind?.event {
            Event::Disturbance(DisturbanceChange::MeanWind(v)) => Some(tuple3(&v)),
            _ => None,
        }
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.time == other.time && self.rate == other.rate && self.wind == other.wind
    }
    fn __repr__(&self) -> String {
        format!(
            "DisturbanceEvent(time={}, rate={:?}, wind={:?})",
            self.time,
            self.rate(),
            self.wind()
        )
    }
}
