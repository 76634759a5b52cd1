//! `FlightStepper`: the closed loop of `simulate`, one control step per call, with an
//! external controller's command in place of one of the autopilot's loops (a Gymnasium
//! environment, `uamgpr.gym`). The flight is the core's (`ClosedLoop::sense`, `actuate`,
//! `advance`); this module converts and keeps the state between calls.

use crate::conditions::*;
use crate::control::*;
use crate::convert::*;
use crate::errors::*;
use crate::estimator::*;
use crate::sim::{FlightSetup, flight_setup, row_of};
use crate::vehicle::*;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::control::{ExternalCommand, attitude_error, euler_in_range};
use uam_core::estimation::NoEstimate;
use uam_core::sim::{FlightState, Sample};
use uam_core::{Error, NUM_ROTORS, PlantState};

/// Values of an observation: the measured Euler angles, rates and velocity and the
/// attitude command in force (12), then the previous step's disturbance estimate (3) when
/// observed.
const OBSERVATION: usize = 15;

/// A Gymnasium transition: observation, reward, terminated, truncated, info.
type Transition<'py> = (
    Bound<'py, PyArray1<f64>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// One flight of `simulate`'s arguments flown a control step per call. Construction
/// takes the first step's measurement (`observation`); each `step(action)` then runs the
/// step with the action in place of the loops `level` names ("attitude": none, the plan's
/// command through both loops; "rates": (p, q, r) rad/s; "moments": (L, M, N) N·m;
/// "throttles": 8 values in [0, 1]), refused by name outside `action_low`..`action_high`
/// (default unbounded; throttles [0, 1]), integrates the plant over the period, and takes
/// the next step's measurement. It returns the step's sample (one row laid out as
/// `simulate`'s `layout`), the next observation (measured φ θ ψ, p q r, u v w, the command
/// φ_c θ_c ψ_c, and with `observe_estimate` the step's disturbance estimate), the attitude
/// error after the step and whether control is lost. An error ends the flight (the step raises it, with the
/// time; later steps say the flight has ended).
#[pyclass(module = "uamgpr._core")]
pub struct FlightStepper {
    setup: FlightSetup,
    flight: FlightState<f64>,
    state: PlantState<f64>,
    estimator: Box<EstimatorKind>,
    observation: [f64; OBSERVATION],
    observed: usize,
    level: Level,
    loss_cost: f64,
    info_sample: bool,
    ended: Option<&'static str>,
}

/// The loops an external controller replaces, and the bounds of its action.
#[derive(Debug, Clone)]
struct Level {
    name: &'static str,
    size: usize,
    low: Vec<f64>,
    high: Vec<f64>,
}

impl Level {
    fn new(
        name: &str,
        low: Option<&Bound<'_, PyAny>>,
        high: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (name, size) = match name {
            "attitude" => ("attitude", 0),
            "rates" => ("rates", 3),
            "moments" => ("moments", 3),
            "throttles" => ("throttles", NUM_ROTORS),
            other => {
                return Err(invalid(
                    "level",
                    &format!(
                        "must be \"attitude\", \"rates\", \"moments\" or \"throttles\", got {other:?}"
                    ),
                ));
            }
        };
        let bound =
            |b: Option<&Bound<'_, PyAny>>, field: &str, default: f64| -> PyResult<Vec<f64>> {
                let Some(b) = b else {
                    return Ok(vec![default; size]);
                };
                let v = finite_vector(b, field)?;
                if v.len() != size {
                    return Err(invalid(
                        field,
                        &format!(
                            "must hold {size} values for level {name:?}, got {}",
                            v.len()
                        ),
                    ));
                }
                Ok(v)
            };
        let (lo, hi) = if name == "throttles" {
            (0.0, 1.0)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        let low = bound(low, "action_low", lo)?;
        let high = bound(high, "action_high", hi)?;
        if let Some(k) = (0..size).find(|&k| low[k] > high[k]) {
            return Err(invalid(
                "action_high",
                &format!("[{k}] = {} is below action_low[{k}] = {}", high[k], low[k]),
            ));
        }
        Ok(Level {
            name,
            size,
            low,
            high,
        })
    }

    /// The external command of `action` (checked: shape, finite, within the bounds).
    fn command(&self, action: Option<&Bound<'_, PyAny>>) -> PyResult<ExternalCommand<f64>> {
        let name = self.name;
        if self.size == 0 {
            if action.is_some_and(|a| !a.is_none()) {
                return Err(invalid(
                    "action",
                    "must be None at level \"attitude\" (the plan's command flies)",
                ));
            }
            return Ok(ExternalCommand::None);
        }
        let Some(a) = action else {
            return Err(invalid(
                "action",
                &format!("is missing: level {name:?} needs {} values", self.size),
            ));
        };
        // A contiguous float64 array read in place (an agent's usual action); anything
        // else through the bindings' conversion, which names the field.
        let mut buffer = [0.0; NUM_ROTORS];
        let fast = a
            .cast::<PyArray1<f64>>()
            .ok()
            .and_then(|array| {
                let array = array.try_readonly().ok()?;
                let values = array.as_slice().ok()?;
                (values.len() == self.size && values.iter().all(|x| x.is_finite())).then(|| {
                    buffer[..values.len()].copy_from_slice(values);
                })
            })
            .is_some();
        let converted;
        let v: &[f64] = if fast {
            &buffer[..self.size]
        } else {
            converted = finite_vector(a, "action")?;
            &converted
        };
        if v.len() != self.size {
            return Err(invalid(
                "action",
                &format!(
                    "must hold {} values at level {name:?}, got {}",
                    self.size,
                    v.len()
                ),
            ));
        }
        if let Some(k) = (0..self.size).find(|&k| v[k] < self.low[k] || v[k] > self.high[k]) {
            return Err(invalid(
                "action",
                &format!(
                    "has [{k}] = {}, outside [{}, {}], the action space of level {name:?}",
                    v[k], self.low[k], self.high[k]
                ),
            ));
        }
        let vec3 = || nalgebra::Vector3::new(v[0], v[1], v[2]);
        Ok(match name {
            "rates" => ExternalCommand::Rates(vec3()),
            "moments" => ExternalCommand::Moments(vec3()),
            _ => {
                let mut t = [0.0; NUM_ROTORS];
                t.copy_from_slice(v);
                ExternalCommand::Throttles(t)
            }
        })
    }
}

impl std::fmt::Debug for FlightStepper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FlightStepper")
            .field("steps", &self.flight.steps())
            .field("duration_steps", &self.setup.steps)
            .finish_non_exhaustive()
    }
}

impl FlightStepper {
    /// The measurement of the step about to be flown, as the observation.
    fn sense(&mut self) -> Result<(), uam_core::sim::RunError<f64>> {
        let setup = &mut self.setup;
        let plan = uam_core::sim::FlightPlan {
            commands: &setup.commands,
            events: &setup.events,
        };
        let control = setup.closed.sense(
            &mut self.flight,
            &plan,
            &self.state,
            &mut setup.conditions,
            self.estimator.as_estimator_mut(),
        )?;
        let m = &control.measurement;
        let parts: [&[f64]; 5] = [
            m.euler.as_slice(),
            m.rates.as_slice(),
            m.velocity.as_slice(),
            control.command.as_slice(),
            control.step.estimate.mean.as_slice(),
        ];
        let mut at = 0;
        for part in parts {
            self.observation[at..at + part.len()].copy_from_slice(part);
            at += part.len();
        }
        Ok(())
    }
}

#[pymethods]
impl FlightStepper {
    #[new]
    #[pyo3(signature = (plant, autopilot, *, disturbance, command_times, command_euler,
        duration, dt, substeps=None, plant_failed_rotors=None, estimator=None, cg_offset=None,
        aero=None, wind=None, gusts=None, turbulence=None, sensors=None, events=None,
        level="attitude", action_low=None, action_high=None, observe_estimate=false,
        loss_cost=None, info_sample=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        plant: &PyVehicleParams,
        autopilot: &PyAutopilot,
        disturbance: &Bound<'_, PyAny>,
        command_times: &Bound<'_, PyAny>,
        command_euler: &Bound<'_, PyAny>,
        duration: &Bound<'_, PyAny>,
        dt: &Bound<'_, PyAny>,
        substeps: Option<&Bound<'_, PyAny>>,
        plant_failed_rotors: Option<&Bound<'_, PyAny>>,
        estimator: Option<&Estimator>,
        cg_offset: Option<&Bound<'_, PyAny>>,
        aero: Option<&RotorAeroConfig>,
        wind: Option<&WindConfig>,
        gusts: Option<&Bound<'_, PyAny>>,
        turbulence: Option<&TurbulenceConfig>,
        sensors: Option<&PySensorConfig>,
        events: Option<&Bound<'_, PyAny>>,
        level: &str,
        action_low: Option<&Bound<'_, PyAny>>,
        action_high: Option<&Bound<'_, PyAny>>,
        observe_estimate: bool,
        loss_cost: Option<&Bound<'_, PyAny>>,
        info_sample: bool,
    ) -> PyResult<Self> {
        let loss_cost = loss_cost.map_or(Ok(0.0), |c| finite_real(c, "loss_cost"))?;
        uam_core::error::non_negative("loss_cost", loss_cost).map_err(to_py)?;
        let level = Level::new(level, action_low, action_high)?;
        let setup = flight_setup(
            plant,
            autopilot,
            disturbance,
            command_times,
            command_euler,
            duration,
            dt,
            substeps,
            plant_failed_rotors,
            cg_offset,
            aero,
            wind,
            gusts,
            turbulence,
            sensors,
            events,
            crate::sim::DEFAULT_MAX_SAMPLES as u64,
        )?;
        let initial = estimator.map(|e| &e.initial);
        // The estimator's copy is built on a large stack (a GP's is tens of KB), once.
        let estimator = big_stack(|| {
            Box::new(initial.map_or(EstimatorKind::None(NoEstimate), EstimatorKind::clone))
        })?;
        let flight = setup.closed.start(&setup.plan()).map_err(run_to_py)?;
        let state = setup.closed.hover_state();
        let mut stepper = FlightStepper {
            setup,
            flight,
            state,
            estimator,
            observation: [0.0; OBSERVATION],
            observed: if observe_estimate { 15 } else { 12 },
            level,
            loss_cost,
            info_sample,
            ended: None,
        };
        stepper.sense().map_err(run_to_py)?;
        Ok(stepper)
    }

    /// The observation of the step about to be flown: measured φ θ ψ (rad), p q r
    /// (rad/s), u v w (m/s), the command φ_c θ_c ψ_c (rad), and with `observe_estimate`
    /// the previous step's disturbance estimate (rad/s², zero before the first).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.observation[..self.observed])
    }

    /// Fly one control step with `action` at the stepper's level, as a Gymnasium
    /// environment's `step`: (the next observation, the reward, terminated, truncated,
    /// info). The reward is −(e_φ² + e_θ² + e_ψ²), e the attitude error after the step
    /// (the command in force minus the true attitude, rad, yaw wrapped: the outer loop's
    /// error); a loss of control (the true |φ| or |θ| beyond the Euler-angle limit, or
    /// the core refusing the step for it or for a diverging plant) terminates with
    /// −`loss_cost` per step left. `truncated` at the flight's duration. `info`: `time`
    /// (s), with `info_sample` `sample` (the step's row, laid out as `layout()`), and
    /// `lost` (why) on a loss of control. A refused action (shape, NaN, bounds) flies nothing; after the
    /// episode ended every step is refused.
    #[pyo3(signature = (action=None))]
    fn transition<'py>(
        &mut self,
        py: Python<'py>,
        action: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Transition<'py>> {
        if let Some(how) = self.ended {
            return Err(invalid(
                "step",
                &format!("comes after the episode ended ({how}): call reset() to start a new one"),
            ));
        }
        let external = self.level.command(action)?;
        let left = (self.setup.steps - self.flight.steps()) as f64;
        let mut sample: Option<Sample<f64>> = None;
        let flown = (|| {
            let closed = &self.setup.closed;
            closed.actuate(
                &mut self.flight,
                self.estimator.as_estimator_mut(),
                &external,
            )?;
            closed.advance(
                &mut self.flight,
                &mut self.state,
                &mut self.setup.conditions,
                |s: &Sample<f64>| sample = Some(*s),
            )?;
            self.sense()
        })();
        let info = PyDict::new(py);
        let observation = PyArray1::from_slice(py, &self.observation[..self.observed]);
        if let Err(e) = flown {
            if !matches!(
                e.error,
                Error::EulerSingularity { .. } | Error::Diverged { .. }
            ) {
                self.ended = Some("stopped by an error");
                return Err(run_to_py(e));
            }
            self.ended = Some("terminated");
            info.set_item("time", e.time)?;
            info.set_item("lost", format!("{e}"))?;
            return Ok((observation, -self.loss_cost * left, true, false, info));
        }
        let Some(s) = sample else {
            return Err(invalid("step", "flew no sample"));
        };
        info.set_item(pyo3::intern!(py, "time"), s.time)?;
        if self.info_sample {
            info.set_item(
                pyo3::intern!(py, "sample"),
                PyArray1::from_slice(py, &row_of(&s)),
            )?;
        }
        let control = self.flight.control();
        if euler_in_range(&control.truth.euler).is_err() {
            self.ended = Some("terminated");
            info.set_item("lost", "the attitude is beyond the Euler-angle limit")?;
            return Ok((observation, -self.loss_cost * left, true, false, info));
        }
        let e = attitude_error(&control.command, &control.truth.euler);
        let truncated = self.flight.steps() >= self.setup.steps;
        if truncated {
            self.ended = Some("truncated");
        }
        Ok((observation, -e.norm_squared(), false, truncated, info))
    }

    /// Control steps flown so far.
    #[getter]
    fn steps(&self) -> usize {
        self.flight.steps()
    }

    /// The flight's length in control steps (round(duration / dt)).
    #[getter]
    fn duration_steps(&self) -> usize {
        self.setup.steps
    }

    /// The control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.setup.closed.dt
    }

    /// The layout of a sample row: name → (start, width), as `simulate`'s.
    #[staticmethod]
    fn layout(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        crate::sim::layout(py)
    }
}
