//! Metrics of a flight reduced while it flies (`simulate(..., reduce={...})`), so that a
//! Monte Carlo campaign keeps no history: the `reduce` dict converted to the core's
//! `uam_core::sim::MetricsSpec`, and the core's `MetricsReducer`'s sums back to a dict.
//! The maths is the core's (`uam_core::sim::reduce`).

use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::NUM_ROTORS;
use uam_core::sim::{ChangeSpec, MetricsReducer, MetricsSpec, Sample, WindowSum};

use crate::convert::{InputResult, finite_matrix, finite_real, integer};
use crate::{invalid, to_py};

/// What to reduce, converted from the `reduce` dict (owned here; the core borrows it).
pub(crate) struct ReduceSpec {
    windows: Vec<(f64, f64)>,
    transients: Vec<(f64, f64)>,
    first_end: f64,
    known_failed: Vec<(usize, f64)>,
    nominal: Option<Vec<f64>>,
    change: Option<ChangeSpec<f64>>,
}

fn pairs(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for (k, item) in obj
        .try_iter()
        .or_invalid(|| invalid(field, "must be a list of (start, end) pairs"))?
        .enumerate()
    {
        let item = item?;
        let (a, b): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item
            .extract()
            .map_err(|_| invalid(&format!("{field}[{k}]"), "must be a (start, end) pair"))?;
        let a = finite_real(&a, &format!("{field}[{k}][0]"))?;
        let b = finite_real(&b, &format!("{field}[{k}][1]"))?;
        out.push((a, b));
    }
    Ok(out)
}

fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| invalid(&format!("reduce.{key}"), "is missing"))
}

impl ReduceSpec {
    /// The reduction asked for by `reduce` (a dict: `windows`, `transients`,
    /// `first_end`, `known_failed`, `nominal_euler` or None, and optionally `change`:
    /// (time, window_end, band_deg) or None), for a flight of `steps`.
    pub(crate) fn from_py(obj: &Bound<'_, PyAny>, steps: usize) -> PyResult<Self> {
        let d = obj
            .cast::<PyDict>()
            .map_err(|_| invalid("reduce", "must be a dict"))?;
        let windows = pairs(&get(d, "windows")?, "reduce.windows")?;
        let transients = pairs(&get(d, "transients")?, "reduce.transients")?;
        let first_end = finite_real(&get(d, "first_end")?, "reduce.first_end")?;
        let mut known_failed = Vec::new();
        for (k, item) in get(d, "known_failed")?
            .try_iter()
            .or_invalid(|| invalid("reduce.known_failed", "must be a list"))?
            .enumerate()
        {
            let item = item?;
            let (r, from): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract().map_err(|_| {
                invalid(
                    &format!("reduce.known_failed[{k}]"),
                    "must be a (rotor, from_time) pair",
                )
            })?;
            let r = integer(&r, "reduce.known_failed rotor", 1, NUM_ROTORS as i64)? as usize;
            let from: f64 = from.extract()?;
            if from.is_nan() {
                return Err(invalid("reduce.known_failed from_time", "is NaN"));
            }
            known_failed.push((r - 1, from));
        }
        let nominal_obj = get(d, "nominal_euler")?;
        let nominal = if nominal_obj.is_none() {
            None
        } else {
            let (values, rows, _) = finite_matrix(&nominal_obj, "reduce.nominal_euler", Some(3))?;
            if rows != steps {
                return Err(invalid(
                    "reduce.nominal_euler",
                    &format!("must have one row per sample ({steps}), got {rows}"),
                ));
            }
            Some(values)
        };
        let change = match d.get_item("change")? {
            Some(obj) if !obj.is_none() => {
                let (time, window_end, band): (
                    Bound<'_, PyAny>,
                    Bound<'_, PyAny>,
                    Bound<'_, PyAny>,
                ) = obj.extract().map_err(|_| {
                    invalid(
                        "reduce.change",
                        "must be a (time, window_end, band_deg) triple",
                    )
                })?;
                Some(ChangeSpec {
                    time: finite_real(&time, "reduce.change time")?,
                    window_end: finite_real(&window_end, "reduce.change window_end")?,
                    band: finite_real(&band, "reduce.change band_deg")?,
                })
            }
            _ => None,
        };
        Ok(ReduceSpec {
            windows,
            transients,
            first_end,
            known_failed,
            nominal,
            change,
        })
    }

    /// The core's reducer of this spec, its window sums in `sums` (one per window: see
    /// [`ReduceSpec::window_sums`]).
    pub(crate) fn reducer<'a>(
        &'a self,
        sums: &'a mut [WindowSum<f64>],
    ) -> PyResult<MetricsReducer<'a, f64>> {
        let spec = MetricsSpec {
            windows: &self.windows,
            transients: &self.transients,
            first_end: self.first_end,
            known_failed: &self.known_failed,
            nominal_euler: self.nominal.as_deref(),
            change: self.change,
        };
        MetricsReducer::new(spec, sums).map_err(to_py)
    }

    /// Storage for the window sums of [`ReduceSpec::reducer`].
    pub(crate) fn window_sums(&self) -> Vec<WindowSum<f64>> {
        vec![WindowSum::default(); self.windows.len()]
    }
}

/// The reduced metrics as a dict of Python values (see `uamgpr.campaign`).
pub(crate) fn metrics_to_py<'py>(
    py: Python<'py>,
    reducer: &MetricsReducer<'_, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = reducer.metrics();
    let out = PyDict::new(py);
    out.set_item("samples", m.samples)?;
    out.set_item("dt", m.dt)?;
    let means: Vec<[f64; 3]> = reducer.windows().iter().map(WindowSum::mean).collect();
    out.set_item("window_mean_abs_error", means)?;
    out.set_item("error_sq", m.error_sq)?;
    out.set_item("nominal_sq", m.nominal_sq)?;
    out.set_item("peak", m.peak)?;
    out.set_item("above", m.above)?;
    out.set_item("moment_sq", m.moment_sq)?;
    out.set_item("saturated", m.saturated)?;
    out.set_item("throttle_rate_sq", m.throttle_rate_sq)?;
    out.set_item("throttle_rate_terms", m.throttle_rate_terms)?;
    out.set_item("estimate_sq", m.estimate_sq)?;
    out.set_item("estimate_first_sq", m.estimate_first_sq)?;
    out.set_item("first_samples", m.first_samples)?;
    if let Some(ch) = m.change {
        out.set_item("recovery_time", ch.recovery_time)?;
        out.set_item("estimate_after_change_sq", ch.estimate_sq)?;
        out.set_item("after_change_samples", ch.samples)?;
    }
    Ok(out)
}

/// A flight's recorded histories (time, true attitude, command, moment command,
/// throttles, estimate and true disturbance, one row per sample) reduced by the core's
/// `MetricsReducer` as `simulate(reduce=...)` reduces a flight while it flies: the one
/// metrics path of `uamgpr.sim.metrics`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub(crate) fn reduce_flight<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    euler: PyReadonlyArray2<'py, f64>,
    command: PyReadonlyArray2<'py, f64>,
    moment_command: PyReadonlyArray2<'py, f64>,
    throttle: PyReadonlyArray2<'py, f64>,
    estimate: PyReadonlyArray2<'py, f64>,
    disturbance: PyReadonlyArray2<'py, f64>,
    reduce: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = t.as_array();
    let n = t.len();
    let columns = [
        ("euler", euler.as_array(), 3),
        ("command", command.as_array(), 3),
        ("moment_command", moment_command.as_array(), 3),
        ("throttle", throttle.as_array(), NUM_ROTORS),
        ("estimate", estimate.as_array(), 3),
        ("disturbance", disturbance.as_array(), 3),
    ];
    for (name, a, width) in &columns {
        if a.dim() != (n, *width) {
            return Err(invalid(
                name,
                &format!(
                    "must have shape ({n}, {width}) (one row per time), got {:?}",
                    a.dim()
                ),
            ));
        }
    }
    let spec = ReduceSpec::from_py(reduce, n)?;
    let mut sums = spec.window_sums();
    let mut reducer = spec.reducer(&mut sums)?;
    let [euler, command, moment, throttle, estimate, disturbance] = columns.map(|(_, a, _)| a);
    let v3 = |a: &numpy::ndarray::ArrayView2<'_, f64>, k: usize| {
        nalgebra::Vector3::new(a[[k, 0]], a[[k, 1]], a[[k, 2]])
    };
    for k in 0..n {
        // What the reducer reads; the rest of the sample is not part of any metric.
        let zero = nalgebra::Vector3::zeros();
        reducer.push(&Sample {
            time: t[k],
            euler: v3(&euler, k),
            rates: zero,
            velocity: zero,
            position: zero,
            command: v3(&command, k),
            rate_command: zero,
            moment_command: v3(&moment, k),
            throttle: core::array::from_fn(|r| throttle[[k, r]]),
            unallocated: [0.0; 4],
            disturbance: v3(&disturbance, k),
            wind: zero,
            measured_euler: zero,
            measured_rates: zero,
            estimate: v3(&estimate, k),
            estimate_variance: zero,
        });
    }
    metrics_to_py(py, &reducer)
}
