//! `simulate` (a closed loop flown in the core with the interpreter released, its
//! samples kept or reduced in flight), and the turbulence and sensor series.

use crate::conditions::*;
use crate::control::*;
use crate::convert::*;
use crate::errors::*;
use crate::estimator::*;
use crate::events::*;
use crate::reduce::{ReduceSpec, metrics_to_py};
use crate::vehicle::*;
use uam_core::error::positive;
use uam_core::sim::MetricsReducer;

use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::environment::{Constant, Disturbance, Dryden, Gust, Gusts, MeanWind};
use uam_core::estimation::NoEstimate;
use uam_core::sim::{ClosedLoop, FlightPlan, Sample, StepCommand, TimedEvent};
use uam_core::vehicle::SensorConfig;
use uam_core::{Measurement, NUM_ROTORS, Plant};

/// Most gusts one flight can carry.
pub(crate) const MAX_GUSTS: usize = 8;

/// The disturbance models of a flight from Python: the paper's constant d, a mean wind,
/// up to [`MAX_GUSTS`] gusts and Dryden turbulence.
pub(crate) type Conditions = (
    (Constant<f64>, MeanWind<f64>),
    (Gusts<f64, MAX_GUSTS>, Option<Dryden<f64>>),
);

pub(crate) fn list<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    field: &str,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    obj.try_iter()
        .or_invalid(|| invalid(field, "must be a list"))?
        .collect()
}

/// A flight's configuration from Python, checked: the closed loop, its disturbance
/// models, its plan (commands and events, sorted and checked) and its length in control
/// steps. `simulate` flies it whole; `FlightStepper` one step at a time.
pub(crate) struct FlightSetup {
    pub(crate) closed: ClosedLoop<f64>,
    pub(crate) conditions: Conditions,
    pub(crate) commands: Vec<StepCommand<f64>>,
    pub(crate) events: Vec<TimedEvent<f64>>,
    pub(crate) steps: usize,
}

impl FlightSetup {
    pub(crate) fn plan(&self) -> FlightPlan<'_, f64> {
        FlightPlan {
            commands: &self.commands,
            events: &self.events,
        }
    }
}

/// The [`FlightSetup`] of `simulate`'s and `FlightStepper`'s arguments (named as they are
/// in Python in every error), with at most `max_samples` control steps.
#[allow(clippy::too_many_arguments)]
pub(crate) fn flight_setup(
    plant: &PyVehicleParams,
    autopilot: &PyAutopilot,
    disturbance: &Bound<'_, PyAny>,
    command_times: &Bound<'_, PyAny>,
    command_euler: &Bound<'_, PyAny>,
    duration: &Bound<'_, PyAny>,
    dt: &Bound<'_, PyAny>,
    substeps: Option<&Bound<'_, PyAny>>,
    plant_failed_rotors: Option<&Bound<'_, PyAny>>,
    cg_offset: Option<&Bound<'_, PyAny>>,
    aero: Option<&RotorAeroConfig>,
    wind: Option<&WindConfig>,
    gusts: Option<&Bound<'_, PyAny>>,
    turbulence: Option<&TurbulenceConfig>,
    sensors: Option<&PySensorConfig>,
    events: Option<&Bound<'_, PyAny>>,
    max_samples: u64,
) -> PyResult<FlightSetup> {
    let times = finite_vector(command_times, "command_times")?;
    let (euler, rows, _) = finite_matrix(command_euler, "command_euler", Some(3))?;
    if rows != times.len() {
        return Err(invalid(
            "command_euler",
            &format!(
                "must have one row per command time ({}), got {rows}",
                times.len()
            ),
        ));
    }
    let commands: Vec<StepCommand<f64>> = times
        .iter()
        .zip(euler.chunks_exact(3))
        .map(|(&time, e)| StepCommand {
            time,
            euler: Vector3::new(e[0], e[1], e[2]),
        })
        .collect();
    let duration = finite_real(duration, "duration")?;
    let dt = finite_real(dt, "dt")?;
    // The core's checks (ClosedLoop::new checks dt again, later): needed here first,
    // for the sample count.
    positive("duration", duration).map_err(to_py)?;
    positive("dt", dt).map_err(to_py)?;
    let substeps = substeps.map_or(Ok(1), |s| integer(s, "substeps", 1, MAX_SUBSTEPS))? as u32;
    let samples = (duration / dt).round();
    if samples < 1.0 {
        return Err(invalid(
            "duration",
            &format!("is shorter than one control period ({dt} s)"),
        ));
    }
    if samples > max_samples as f64 {
        return Err(invalid(
            "duration",
            &format!(
                "gives {samples:.3e} samples at dt = {dt} s ({:.3e} bytes of results), more than \
                 max_samples = {max_samples}; shorten the flight, lower the rate or raise max_samples",
                samples * (ROW * 8) as f64
            ),
        ));
    }
    let steps = samples as usize;
    if samples * f64::from(substeps) > MAX_INTEGRATION_STEPS {
        return Err(invalid(
            "substeps",
            &format!(
                "gives {:.3e} integration steps in all, more than {MAX_INTEGRATION_STEPS:.0e}",
                samples * f64::from(substeps)
            ),
        ));
    }
    let mut plant = Plant::new(
        plant.inner,
        failed_mask(plant_failed_rotors, "plant_failed_rotors")?,
    )
    .map_err(to_py)?;
    if let Some(r) = cg_offset {
        plant = plant.with_cg_offset(vec3(r, "cg_offset")?).map_err(to_py)?;
    }
    if let Some(a) = aero {
        plant = plant.with_aero(a.inner).map_err(to_py)?;
    }
    let mut closed = ClosedLoop::new(plant, autopilot.inner, dt, substeps).map_err(to_py)?;
    if let Some(s) = sensors {
        closed = closed.with_sensors(s.inner).map_err(to_py)?;
    }
    let constant = Constant::new(vec3(disturbance, "disturbance")?).map_err(to_py)?;
    let mean = MeanWind::new(wind.map_or_else(Vector3::zeros, |w| w.inner)).map_err(to_py)?;
    let gust_list = list(gusts, "gusts")?;
    if gust_list.len() > MAX_GUSTS {
        return Err(invalid(
            "gusts",
            &format!("holds {} gusts; at most {MAX_GUSTS}", gust_list.len()),
        ));
    }
    let gust_models: Vec<Gust<f64>> = gust_list
        .iter()
        .enumerate()
        .map(|(k, g)| {
            g.cast::<GustConfig>()
                .map(|g| g.get().inner)
                .map_err(|_| invalid(&format!("gusts[{k}]"), "must be a GustConfig"))
        })
        .collect::<PyResult<_>>()?;
    let gust_models = Gusts::new(&gust_models).map_err(to_py)?;
    let dryden = turbulence
        .map(|t| {
            Dryden::new(t.inner, closed.integration_step())
                .map_err(|e| at_path("turbulence", e, |_| ""))
        })
        .transpose()?;
    let conditions: Conditions = ((constant, mean), (gust_models, dryden));
    let mut event_list: Vec<TimedEvent<f64>> = Vec::new();
    for (k, e) in list(events, "events")?.iter().enumerate() {
        if let Ok(f) = e.cast::<RotorFaultEvent>() {
            event_list.push(f.get().inner);
        } else if let Ok(p) = e.cast::<PayloadEvent>() {
            event_list.push(p.get().inner);
        } else if let Ok(d) = e.cast::<DisturbanceEvent>() {
            event_list.extend(d.get().events());
        } else {
            return Err(invalid(
                &format!("events[{k}]"),
                "must be a RotorFaultEvent, PayloadEvent or DisturbanceEvent",
            ));
        }
    }
    FlightPlan {
        commands: &commands,
        events: &event_list,
    }
    .validated()
    .map_err(to_py)?;
    Ok(FlightSetup {
        closed,
        conditions,
        commands,
        events: event_list,
        steps,
    })
}

/// Fly a closed loop inside Rust with the interpreter released; returns a dict of arrays.
#[pyfunction]
#[pyo3(signature = (plant, autopilot, *, disturbance, command_times, command_euler,
    duration, dt, substeps=None, plant_failed_rotors=None, estimator=None, cg_offset=None,
    aero=None, wind=None, gusts=None, turbulence=None, sensors=None, events=None,
    max_samples=None, reduce=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    plant: &PyVehicleParams,
    autopilot: &PyAutopilot,
    disturbance: &Bound<'py, PyAny>,
    command_times: &Bound<'py, PyAny>,
    command_euler: &Bound<'py, PyAny>,
    duration: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    substeps: Option<&Bound<'py, PyAny>>,
    plant_failed_rotors: Option<&Bound<'py, PyAny>>,
    estimator: Option<&Estimator>,
    cg_offset: Option<&Bound<'py, PyAny>>,
    aero: Option<&RotorAeroConfig>,
    wind: Option<&WindConfig>,
    gusts: Option<&Bound<'py, PyAny>>,
    turbulence: Option<&TurbulenceConfig>,
    sensors: Option<&PySensorConfig>,
    events: Option<&Bound<'py, PyAny>>,
    max_samples: Option<&Bound<'py, PyAny>>,
    reduce: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let max_samples = max_samples.map_or(Ok(DEFAULT_MAX_SAMPLES), |m| {
        integer(m, "max_samples", 1, i64::MAX)
    })? as u64;
    let FlightSetup {
        closed,
        mut conditions,
        commands,
        events: event_list,
        steps,
    } = flight_setup(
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
        max_samples,
    )?;
    let plan = FlightPlan {
        commands: &commands,
        events: &event_list,
    };
    let initial = estimator.map(|e| &e.initial);
    // Metrics reduced while flying keep no history (issue 10); otherwise every sample is
    // a row.
    let spec = reduce.map(|r| ReduceSpec::from_py(r, steps)).transpose()?;
    let mut sums = spec
        .as_ref()
        .map(ReduceSpec::window_sums)
        .unwrap_or_default();
    let mut record = match &spec {
        Some(spec) => Record::Reduced(Box::new(spec.reducer(&mut sums)?)),
        None => Record::Rows(Vec::new()),
    };
    let (flown, learning) = py.detach(|| {
        big_stack(|| {
            let mut estimator =
                initial.map_or(EstimatorKind::None(NoEstimate), EstimatorKind::clone);
            if let Record::Rows(rows) = &mut record {
                rows.reserve_exact(steps * ROW);
            }
            let mut state = closed.hover_state();
            let flown = closed.run(
                &mut state,
                &plan,
                steps,
                &mut conditions,
                estimator.as_estimator_mut(),
                |s: &Sample<f64>| record.push(s),
            );
            (flown, estimator.learning_stats())
        })
    })?;
    flown.map_err(run_to_py)?;
    let out = PyDict::new(py);
    // What the in-flight learner did over the flight (None: the estimator does not learn).
    out.set_item("learning", learning.map(|l| stats_map(&l)))?;
    let rows = match record {
        Record::Reduced(reducer) => {
            out.set_item("reduced", metrics_to_py(py, &reducer)?)?;
            return Ok(out);
        }
        Record::Rows(rows) => rows,
    };
    let n = rows.len() / ROW;
    let data = PyArray1::from_vec(py, rows).reshape([n, ROW])?;
    out.set_item("data", data)?;
    out.set_item("layout", layout(py)?)?;
    Ok(out)
}

/// What a flight keeps of its samples: every one as a row, or the reduced metrics.
pub(crate) enum Record<'a> {
    Rows(Vec<f64>),
    Reduced(Box<MetricsReducer<'a, f64>>),
}

impl Record<'_> {
    fn push(&mut self, s: &Sample<f64>) {
        match self {
            Record::Rows(rows) => push_row(rows, s),
            Record::Reduced(reducer) => reducer.push(s),
        }
    }
}

/// Default bound on a flight's samples (control steps): 2 million, about 0.9 GB of
/// results at 57 values per sample.
pub(crate) const DEFAULT_MAX_SAMPLES: i64 = 2_000_000;
/// Most RK4 substeps per control period.
pub(crate) const MAX_SUBSTEPS: i64 = 10_000;
/// Most RK4 steps of one flight (about half an hour on this machine).
pub(crate) const MAX_INTEGRATION_STEPS: f64 = 2e9;

/// The samples of a series of `duration` (s) sampled every `dt` (s): round(duration/dt),
/// halves to even as Python rounds, refused naming `duration` with the size asked and the
/// budget ([`DEFAULT_MAX_SAMPLES`], a flight's) before anything is allocated.
fn series_length(duration: &Bound<'_, PyAny>, dt: &Bound<'_, PyAny>) -> PyResult<(f64, usize)> {
    let dt = finite_real(dt, "dt")?;
    positive("dt", dt).map_err(to_py)?;
    let duration = finite_real(duration, "duration")?;
    positive("duration", duration).map_err(to_py)?;
    let n = (duration / dt).round_ties_even();
    if n < 1.0 {
        return Err(invalid(
            "duration",
            &format!("is shorter than one sample of dt = {dt} s, got {duration} s"),
        ));
    }
    if n > DEFAULT_MAX_SAMPLES as f64 {
        return Err(invalid(
            "duration",
            &format!(
                "asks for {n:.0} samples of dt = {dt} s, more than the budget of \
                 {DEFAULT_MAX_SAMPLES} samples a series may hold"
            ),
        ));
    }
    Ok((dt, n as usize))
}

/// A Dryden turbulence time series (NED, m/s) over `duration` (s), sampled every `dt`
/// (s), from the configuration `turbulence`.
#[pyfunction]
pub(crate) fn turbulence_series<'py>(
    py: Python<'py>,
    turbulence: &TurbulenceConfig,
    duration: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (dt, n) = series_length(duration, dt)?;
    let mut model = Dryden::new(turbulence.inner, dt).map_err(to_py)?;
    let state = uam_core::PlantState::at_rest(0.0);
    let out = py.detach(|| {
        let mut out = Vec::with_capacity(3 * n);
        for k in 0..n {
            out.extend_from_slice(model.sample(dt * k as f64, &state).wind.as_slice());
        }
        out
    });
    PyArray1::from_vec(py, out).reshape([n, 3])
}

/// σ (m/s) and L (m) per turbulence axis (u, v, w) and the advection speed V (m/s) of the
/// configuration `turbulence`, from the core (MIL-F-8785C, low altitude).
#[pyfunction]
pub(crate) fn turbulence_scales(turbulence: &TurbulenceConfig) -> PyResult<TurbulenceScales> {
    let s = turbulence.inner.scales().map_err(to_py)?;
    let v = |v: &Vector3<f64>| (v.x, v.y, v.z);
    Ok((v(&s.sigma), v(&s.length), s.speed))
}

/// ((σ_u, σ_v, σ_w), (L_u, L_v, L_w), V).
pub(crate) type TurbulenceScales = ((f64, f64, f64), (f64, f64, f64), f64);

/// The measured rates minus the true rates of a vehicle at rest (rad/s), over `duration`
/// (s) in control steps of `dt` (s), from the sensor configuration `sensors`, and the
/// gyro bias at each step.
#[pyfunction]
pub(crate) fn gyro_errors<'py>(
    py: Python<'py>,
    sensors: &PySensorConfig,
    duration: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
) -> PyResult<ArrayPair<'py, PyArray2<f64>>> {
    let config = sensors.inner;
    let (dt, n) = series_length(duration, dt)?;
    let mut model = uam_core::vehicle::Sensors::new(SensorConfig {
        delay_steps: 0,
        ..config
    })
    .map_err(to_py)?;
    let truth = Measurement {
        euler: Vector3::zeros(),
        rates: Vector3::zeros(),
        velocity: Vector3::zeros(),
    };
    let (errors, bias) = py.detach(|| {
        let mut errors = Vec::with_capacity(3 * n);
        let mut bias = Vec::with_capacity(3 * n);
        for _ in 0..n {
            bias.extend_from_slice(model.gyro_bias().as_slice());
            errors.extend_from_slice(model.measure(&truth, dt).rates.as_slice());
        }
        (errors, bias)
    });
    Ok((
        PyArray1::from_vec(py, errors).reshape([n, 3])?,
        PyArray1::from_vec(py, bias).reshape([n, 3])?,
    ))
}

/// The columns of a simulation result and their widths, in row order.
pub(crate) const COLUMNS: [(&str, usize); 16] = [
    ("t", 1),
    ("euler", 3),
    ("rates", 3),
    ("velocity", 3),
    ("position", 3),
    ("command", 3),
    ("rate_command", 3),
    ("moment_command", 3),
    ("throttle", NUM_ROTORS),
    ("unallocated", 4),
    ("disturbance", 3),
    ("estimate", 3),
    ("estimate_variance", 3),
    ("wind", 3),
    ("measured_euler", 3),
    ("measured_rates", 3),
];

/// The layout of a sample row, name → (start, width) as [`COLUMNS`] lays it out.
pub(crate) fn layout(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let layout = PyDict::new(py);
    let mut start = 0;
    for (name, width) in COLUMNS {
        layout.set_item(name, (start, width))?;
        start += width;
    }
    Ok(layout)
}

/// Values per sample: the sum of the widths in [`COLUMNS`].
pub(crate) const ROW: usize = 1 + 3 * 13 + NUM_ROTORS + 4;

/// Append one sample as a row of [`ROW`] values laid out as [`COLUMNS`].
pub(crate) fn push_row(rows: &mut Vec<f64>, s: &Sample<f64>) {
    rows.extend_from_slice(&row_of(s));
}

/// One sample as a row of [`ROW`] values laid out as [`COLUMNS`].
pub(crate) fn row_of(s: &Sample<f64>) -> [f64; ROW] {
    let mut row = [0.0; ROW];
    let parts: [&[f64]; 16] = [
        core::slice::from_ref(&s.time),
        s.euler.as_slice(),
        s.rates.as_slice(),
        s.velocity.as_slice(),
        s.position.as_slice(),
        s.command.as_slice(),
        s.rate_command.as_slice(),
        s.moment_command.as_slice(),
        &s.throttle,
        &s.unallocated,
        s.disturbance.as_slice(),
        s.estimate.as_slice(),
        s.estimate_variance.as_slice(),
        s.wind.as_slice(),
        s.measured_euler.as_slice(),
        s.measured_rates.as_slice(),
    ];
    let mut at = 0;
    for part in parts {
        row[at..at + part.len()].copy_from_slice(part);
        at += part.len();
    }
    row
}
