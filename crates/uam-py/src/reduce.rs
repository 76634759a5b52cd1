//! Metrics of a flight reduced while it flies (`simulate(..., reduce={...})`), so that a
//! Monte Carlo campaign keeps no history: per sample, a few sums, maxima and counts.
//!
//! What Python's `uamgpr.metrics.flight_metrics` computes from the histories, in the
//! same units (errors in degrees): the caller gives the time windows (steady-state
//! windows, the transients left out of the peak error, the first second of the
//! estimate error), the rotors known to have failed from a time on, and optionally the
//! nominal flight's attitude; the sums are compensated (Neumaier), so that they agree
//! with numpy's pairwise sums to rounding.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use uam_core::NUM_ROTORS;
use uam_core::sim::Sample;

use crate::convert::{finite_matrix, finite_real, integer};
use crate::invalid;

/// Neumaier's compensated sum.
#[derive(Clone, Copy, Default)]
struct Sum {
    sum: f64,
    c: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }
    fn value(self) -> f64 {
        self.sum + self.c
    }
}

/// What to reduce, and the running sums.
pub(crate) struct Reducer {
    windows: Vec<(f64, f64)>,
    transients: Vec<(f64, f64)>,
    first_end: f64,
    known_failed: Vec<(usize, f64)>,
    nominal: Option<Vec<f64>>,
    // running
    n: usize,
    first_times: [f64; 2],
    window_sums: Vec<[Sum; 3]>,
    window_counts: Vec<usize>,
    err_sq: [Sum; 3],
    nominal_sq: [Sum; 3],
    peak: [f64; 3],
    above: [usize; 3],
    moment_sq: [Sum; 3],
    saturated: usize,
    est_sq: [Sum; 3],
    est_first_sq: [Sum; 3],
    n_first: usize,
}

fn pairs(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for (k, item) in obj
        .try_iter()
        .map_err(|_| invalid(field, "must be a list of (start, end) pairs"))?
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

impl Reducer {
    /// The reduction asked for by `reduce` (a dict: `windows`, `transients`,
    /// `first_end`, `known_failed`, `nominal_euler` or None), for a flight of `steps`.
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
            .map_err(|_| invalid("reduce.known_failed", "must be a list"))?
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
        let nw = windows.len();
        Ok(Reducer {
            windows,
            transients,
            first_end,
            known_failed,
            nominal,
            n: 0,
            first_times: [f64::NAN; 2],
            window_sums: vec![[Sum::default(); 3]; nw],
            window_counts: vec![0; nw],
            err_sq: [Sum::default(); 3],
            nominal_sq: [Sum::default(); 3],
            peak: [0.0; 3],
            above: [0; 3],
            moment_sq: [Sum::default(); 3],
            saturated: 0,
            est_sq: [Sum::default(); 3],
            est_first_sq: [Sum::default(); 3],
            n_first: 0,
        })
    }

    /// Take one sample into the sums.
    pub(crate) fn push(&mut self, s: &Sample<f64>) {
        let deg = 180.0 / core::f64::consts::PI;
        let t = s.time;
        if self.n < 2 {
            self.first_times[self.n] = t;
        }
        let err: [f64; 3] = core::array::from_fn(|i| (s.euler[i] - s.command[i]) * deg);
        for (w, &(a, b)) in self.windows.iter().enumerate() {
            if t >= a && t < b {
                self.window_counts[w] += 1;
                for (sum, e) in self.window_sums[w].iter_mut().zip(err) {
                    sum.add(e.abs());
                }
            }
        }
        let settled = !self.transients.iter().any(|&(a, b)| t >= a && t < b);
        for (i, &err_i) in err.iter().enumerate() {
            self.err_sq[i].add(err_i * err_i);
            if settled {
                let e = err_i.abs();
                if e > self.peak[i] {
                    self.peak[i] = e;
                }
                if e > 1.0 {
                    self.above[i] += 1;
                }
            }
            self.moment_sq[i].add(s.moment_command[i] * s.moment_command[i]);
            let est = (s.estimate[i] - s.disturbance[i]) * deg;
            self.est_sq[i].add(est * est);
            if t < self.first_end {
                self.est_first_sq[i].add(est * est);
            }
        }
        if let Some(row) = self
            .nominal
            .as_ref()
            .and_then(|nominal| nominal.get(3 * self.n..3 * self.n + 3))
        {
            for (i, &nominal_i) in row.iter().enumerate() {
                let e = (s.euler[i] - nominal_i) * deg;
                self.nominal_sq[i].add(e * e);
            }
        }
        if t < self.first_end {
            self.n_first += 1;
        }
        let saturated = s.throttle.iter().enumerate().any(|(r, &u)| {
            (u <= 0.0 || u >= 1.0)
                && !self
                    .known_failed
                    .iter()
                    .any(|&(rotor, from)| rotor == r && t >= from)
        });
        self.saturated += usize::from(saturated);
        self.n += 1;
    }

    /// The sums as a dict of Python values (see `uamgpr.campaign`).
    pub(crate) fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        let three = |s: &[Sum; 3]| [s[0].value(), s[1].value(), s[2].value()];
        out.set_item("samples", self.n)?;
        out.set_item("dt", self.first_times[1] - self.first_times[0])?;
        let means: Vec<[f64; 3]> = self
            .window_sums
            .iter()
            .zip(&self.window_counts)
            .map(|(s, &c)| {
                let c = c as f64;
                [s[0].value() / c, s[1].value() / c, s[2].value() / c]
            })
            .collect();
        out.set_item("window_mean_abs_error", means)?;
        out.set_item("error_sq", three(&self.err_sq))?;
        out.set_item(
            "nominal_sq",
            self.nominal.as_ref().map(|_| three(&self.nominal_sq)),
        )?;
        out.set_item("peak", self.peak)?;
        out.set_item("above", self.above)?;
        out.set_item("moment_sq", three(&self.moment_sq))?;
        out.set_item("saturated", self.saturated)?;
        out.set_item("estimate_sq", three(&self.est_sq))?;
        out.set_item("estimate_first_sq", three(&self.est_first_sq))?;
        out.set_item("first_samples", self.n_first)?;
        Ok(out)
    }
}
