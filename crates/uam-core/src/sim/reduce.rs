//! Metrics of a flight reduced while it flies, so that a Monte Carlo campaign keeps no
//! history: per [`Sample`], a few sums, maxima and counts. Allocation-free: the
//! configuration ([`MetricsSpec`]) borrows the caller's time windows, and the per-window
//! sums live in a slice the caller provides ([`WindowSum`]).
//!
//! What Python's `uamgpr.metrics.flight_metrics` computes from the histories, in the
//! same units (errors in degrees): the caller gives the time windows (steady-state
//! windows, the transients left out of the peak error, the first second of the
//! estimate error), the rotors known to have failed from a time on, and optionally the
//! nominal flight's attitude, and optionally a change to reduce the recovery from; the
//! sums are compensated (Neumaier), so that they agree with numpy's pairwise sums to
//! rounding. This is the project's one metrics path: `uamgpr.sim.metrics` reduces a
//! flight's histories through it as campaigns reduce flights in flight, and the numpy
//! reference lives in the tests.

use crate::error::{Error, Problem};
use crate::sim::Sample;
use crate::vehicle::NUM_ROTORS;
use crate::{Real, c};

/// Neumaier's compensated sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sum<T: Real> {
    sum: T,
    c: T,
}

impl<T: Real> Default for Sum<T> {
    fn default() -> Self {
        Sum {
            sum: T::zero(),
            c: T::zero(),
        }
    }
}

impl<T: Real> Sum<T> {
    /// Add `x`.
    pub fn add(&mut self, x: T) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// The sum.
    pub fn value(self) -> T {
        self.sum + self.c
    }
}

/// The three axes' compensated sums.
fn values<T: Real>(s: &[Sum<T>; 3]) -> [T; 3] {
    [s[0].value(), s[1].value(), s[2].value()]
}

/// What to reduce (borrowed, in the flight's time, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsSpec<'a, T: Real> {
    /// [start, end) windows of the mean absolute error (the steady-state windows).
    pub windows: &'a [(T, T)],
    /// [start, end) windows left out of the peak error and of the time above 1 deg.
    pub transients: &'a [(T, T)],
    /// The estimate error is also summed over t < first_end.
    pub first_end: T,
    /// (rotor, 0-based, from time): a rotor known to have failed, whose throttle at a
    /// bound is not saturation from then on.
    pub known_failed: &'a [(usize, T)],
    /// The nominal flight's Euler angles (rad), row-major, 3 per sample, if any.
    pub nominal_euler: Option<&'a [T]>,
    /// A change of the flight (a disturbance change) to reduce the recovery from, if any.
    pub change: Option<ChangeSpec<T>>,
}

/// What to reduce after a change at `time` (s): the recovery time into `band` (deg) of the
/// attitude error, and the estimate error over [`time`, `window_end`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChangeSpec<T: Real> {
    /// When the change happens (s).
    pub time: T,
    /// The end of the window of the estimate error after it (s).
    pub window_end: T,
    /// The attitude error below which the flight counts as recovered (deg).
    pub band: T,
}

/// The reduced recovery from a change (see [`ChangeSpec`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChangeMetrics<T: Real> {
    /// From the change until the attitude error stays below the band for the rest of the
    /// flight (s): 0 if it never leaves the band, `None` if it is still outside at the end
    /// (it never recovered within the flight).
    pub recovery_time: [Option<T>; 3],
    /// Σ (d̂ − d)² over the window after the change ((deg/s²)²).
    pub estimate_sq: [T; 3],
    /// Samples in that window.
    pub samples: usize,
}

/// The running state of a [`ChangeSpec`] reduction.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ChangeState<T: Real> {
    spec: ChangeSpec<T>,
    /// The error is outside the band at the latest sample after the change.
    outside: [bool; 3],
    /// The time of the first sample back inside the band after the latest excursion.
    back_inside: [T; 3],
    estimate_sq: [Sum<T>; 3],
    samples: usize,
}

/// The running sums of one mean-absolute-error window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSum<T: Real> {
    sums: [Sum<T>; 3],
    count: usize,
}

impl<T: Real> Default for WindowSum<T> {
    fn default() -> Self {
        WindowSum {
            sums: [Sum::default(); 3],
            count: 0,
        }
    }
}

impl<T: Real> WindowSum<T> {
    /// The mean absolute error per axis (deg) of the samples in the window (NaN without
    /// samples).
    pub fn mean(&self) -> [T; 3] {
        let n = c::<T>(self.count as f64);
        let v = values(&self.sums);
        [v[0] / n, v[1] / n, v[2] / n]
    }

    /// Samples in the window.
    pub fn count(&self) -> usize {
        self.count
    }
}

/// The reduced metrics of a flight so far (see [`MetricsReducer`]; errors in deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightMetrics<T: Real> {
    /// Samples taken.
    pub samples: usize,
    /// The time between the first two samples (s; NaN before two).
    pub dt: T,
    /// Σ e² of the attitude error per axis.
    pub error_sq: [T; 3],
    /// Σ (φ − φ_nominal)² per axis, with a nominal flight.
    pub nominal_sq: Option<[T; 3]>,
    /// Largest |e| outside the transients.
    pub peak: [T; 3],
    /// Samples with |e| > 1 deg outside the transients.
    pub above: [usize; 3],
    /// Σ M² of the moment command (N²·m²).
    pub moment_sq: [T; 3],
    /// Samples with a working rotor's throttle at 0 or 1.
    pub saturated: usize,
    /// Σ ((u_k − u_{k−1}) / (t_k − t_{k−1}))² over the samples after the first and the
    /// rotors working in both (1/s²): the actuator activity.
    pub throttle_rate_sq: T,
    /// The terms of `throttle_rate_sq`.
    pub throttle_rate_terms: usize,
    /// Σ (d̂ − d)² (deg/s²)².
    pub estimate_sq: [T; 3],
    /// Σ (d̂ − d)² over t < first_end.
    pub estimate_first_sq: [T; 3],
    /// Samples with t < first_end.
    pub first_samples: usize,
    /// The recovery from the change, with a [`ChangeSpec`].
    pub change: Option<ChangeMetrics<T>>,
}

/// The reduction of [`MetricsSpec`], fed one [`Sample`] at a time.
#[derive(Debug)]
pub struct MetricsReducer<'a, T: Real> {
    spec: MetricsSpec<'a, T>,
    windows: &'a mut [WindowSum<T>],
    n: usize,
    first_times: [T; 2],
    err_sq: [Sum<T>; 3],
    nominal_sq: [Sum<T>; 3],
    peak: [T; 3],
    above: [usize; 3],
    moment_sq: [Sum<T>; 3],
    saturated: usize,
    last_throttle: [T; NUM_ROTORS],
    throttle_rate_sq: Sum<T>,
    throttle_rate_terms: usize,
    est_sq: [Sum<T>; 3],
    est_first_sq: [Sum<T>; 3],
    n_first: usize,
    last_time: T,
    change: Option<ChangeState<T>>,
}

impl<'a, T: Real> MetricsReducer<'a, T> {
    /// A reducer of `spec` keeping the window sums in `windows` (one per
    /// `spec.windows`, reset here).
    ///
    /// Errors: `"windows"` [`Problem::WrongSize`] when `windows` has another length,
    /// `"known_failed"` [`Problem::OutOfRange`] for a rotor index ≥ [`NUM_ROTORS`],
    /// `"nominal_euler"` [`Problem::WrongSize`] when its length is not a multiple of 3.
    pub fn new(spec: MetricsSpec<'a, T>, windows: &'a mut [WindowSum<T>]) -> Result<Self, Error> {
        if windows.len() != spec.windows.len() {
            return Err(Error::invalid("windows", Problem::WrongSize));
        }
        if spec.known_failed.iter().any(|&(r, _)| r >= NUM_ROTORS) {
            return Err(Error::invalid("known_failed", Problem::OutOfRange));
        }
        if spec.nominal_euler.is_some_and(|v| v.len() % 3 != 0) {
            return Err(Error::invalid("nominal_euler", Problem::WrongSize));
        }
        for w in windows.iter_mut() {
            *w = WindowSum::default();
        }
        Ok(MetricsReducer {
            spec,
            windows,
            n: 0,
            first_times: [c::<T>(f64::NAN); 2],
            err_sq: [Sum::default(); 3],
            nominal_sq: [Sum::default(); 3],
            peak: [T::zero(); 3],
            above: [0; 3],
            moment_sq: [Sum::default(); 3],
            saturated: 0,
            last_throttle: [T::zero(); NUM_ROTORS],
            throttle_rate_sq: Sum::default(),
            throttle_rate_terms: 0,
            est_sq: [Sum::default(); 3],
            est_first_sq: [Sum::default(); 3],
            n_first: 0,
            last_time: c::<T>(f64::NAN),
            change: spec.change.map(|spec| ChangeState {
                spec,
                outside: [false; 3],
                back_inside: [T::zero(); 3],
                estimate_sq: [Sum::default(); 3],
                samples: 0,
            }),
        })
    }

    /// Take one sample into the sums.
    pub fn push(&mut self, s: &Sample<T>) {
        let deg = c::<T>(180.0 / core::f64::consts::PI);
        let t = s.time;
        if self.n < 2 {
            self.first_times[self.n] = t;
        }
        let err: [T; 3] = core::array::from_fn(|i| (s.euler[i] - s.command[i]) * deg);
        for (w, &(a, b)) in self.windows.iter_mut().zip(self.spec.windows) {
            if t >= a && t < b {
                w.count += 1;
                for (sum, e) in w.sums.iter_mut().zip(err) {
                    sum.add(e.abs());
                }
            }
        }
        let settled = !self.spec.transients.iter().any(|&(a, b)| t >= a && t < b);
        for (i, &err_i) in err.iter().enumerate() {
            self.err_sq[i].add(err_i * err_i);
            if settled {
                let e = err_i.abs();
                if e > self.peak[i] {
                    self.peak[i] = e;
                }
                if e > T::one() {
                    self.above[i] += 1;
                }
            }
            self.moment_sq[i].add(s.moment_command[i] * s.moment_command[i]);
            let est = (s.estimate[i] - s.disturbance[i]) * deg;
            self.est_sq[i].add(est * est);
            if t < self.spec.first_end {
                self.est_first_sq[i].add(est * est);
            }
        }
        if let Some(row) = self
            .spec
            .nominal_euler
            .and_then(|nominal| nominal.get(3 * self.n..3 * self.n + 3))
        {
            for (i, &nominal_i) in row.iter().enumerate() {
                let e = (s.euler[i] - nominal_i) * deg;
                self.nominal_sq[i].add(e * e);
            }
        }
        if t < self.spec.first_end {
            self.n_first += 1;
        }
        let known_failed = self.spec.known_failed;
        let failed_at = |r: usize, time: T| {
            known_failed
                .iter()
                .any(|&(rotor, from)| rotor == r && time >= from)
        };
        let saturated = s
            .throttle
            .iter()
            .enumerate()
            .any(|(r, &u)| (u <= T::zero() || u >= T::one()) && !failed_at(r, t));
        self.saturated += usize::from(saturated);
        if self.n > 0 {
            let h = t - self.last_time;
            for (r, (&u, &before)) in s.throttle.iter().zip(&self.last_throttle).enumerate() {
                if !failed_at(r, t) && !failed_at(r, self.last_time) {
                    let rate = (u - before) / h;
                    self.throttle_rate_sq.add(rate * rate);
                    self.throttle_rate_terms += 1;
                }
            }
        }
        self.last_throttle = s.throttle;
        if let Some(ch) = self.change.as_mut().filter(|ch| t >= ch.spec.time) {
            let in_window = t < ch.spec.window_end;
            for (i, err_i) in err.iter().enumerate() {
                if err_i.abs() >= ch.spec.band {
                    ch.outside[i] = true;
                } else if ch.outside[i] {
                    ch.outside[i] = false;
                    ch.back_inside[i] = t - ch.spec.time;
                }
                if in_window {
                    let est = (s.estimate[i] - s.disturbance[i]) * deg;
                    ch.estimate_sq[i].add(est * est);
                }
            }
            ch.samples += usize::from(in_window);
        }
        self.last_time = t;
        self.n += 1;
    }

    /// The window sums (in the order of `spec.windows`).
    pub fn windows(&self) -> &[WindowSum<T>] {
        self.windows
    }

    /// The metrics so far.
    pub fn metrics(&self) -> FlightMetrics<T> {
        FlightMetrics {
            samples: self.n,
            dt: self.first_times[1] - self.first_times[0],
            error_sq: values(&self.err_sq),
            nominal_sq: self.spec.nominal_euler.map(|_| values(&self.nominal_sq)),
            peak: self.peak,
            above: self.above,
            moment_sq: values(&self.moment_sq),
            saturated: self.saturated,
            throttle_rate_sq: self.throttle_rate_sq.value(),
            throttle_rate_terms: self.throttle_rate_terms,
            estimate_sq: values(&self.est_sq),
            estimate_first_sq: values(&self.est_first_sq),
            first_samples: self.n_first,
            change: self.change.map(|ch| ChangeMetrics {
                // Still outside at the end: it never recovered.
                recovery_time: core::array::from_fn(|i| {
                    (!ch.outside[i]).then_some(ch.back_inside[i])
                }),
                estimate_sq: values(&ch.estimate_sq),
                samples: ch.samples,
            }),
        }
    }
}
