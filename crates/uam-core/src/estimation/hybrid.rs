//! GP + observer compensation (`hybrid`), learning in flight with a sliding window
//! (`online`), with the online estimator's defaults; the same structure with the truth as
//! its feed-forward (`TruthFeedForward`, the floor of a learner with that fallback).

use crate::error::{Error, Problem, finite};
use crate::estimation::DisturbanceEstimator;
use crate::estimation::DisturbanceObserver;
use crate::estimation::Estimate;
use crate::estimation::EstimatorInput;
use crate::estimation::GpEstimator;
use crate::estimation::TruthEstimator;
use crate::gp::{GaussianProcess, VarianceKind};
use crate::{Real, c};
use nalgebra::Vector3;

/// Which point a full learning window gives up for a new one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Removal {
    /// The oldest point (first in, first out; the offline data go first).
    Oldest,
    /// The point most correlated with the new one (largest k(x_i, x_new)): the one the
    /// new measurement makes obsolete, so that a changed disturbance replaces the old
    /// data where the vehicle flies instead of waiting for the whole window to turn over.
    Nearest,
}

/// When and how a [`HybridEstimator`] learns in flight (event-triggered, rate-limited
/// insertion into a sliding window).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearningConfig<T: Real> {
    /// Most points per axis, 1 ≤ window < CAP (one slot is kept free so that a slide
    /// appends before it removes, and a refused point leaves the window unchanged).
    pub window: usize,
    /// Insert when the training target and the GP mean differ by more than this (rad/s²).
    pub error_threshold: T,
    /// Or when the latent variance at the input exceeds this ((rad/s²)²).
    pub variance_threshold: T,
    /// Shortest time between two checks (and so insertions) on one axis (s).
    pub min_interval: T,
    /// Learn only while the axis's measured body rate is at most this (rad/s): in
    /// transients the observer's estimate lags the disturbance by its time constant, and
    /// a point learnt there teaches the GP that lag (and can destabilise the loop).
    pub max_rate: T,
    /// Which point a full window gives up.
    pub removal: Removal,
    /// Forget a point learnt in flight once it is older than this (s): at each check
    /// (at most every `min_interval`, in any flight state) the oldest such point is
    /// removed. The models' own points are never forgotten. The largest finite number
    /// (the default) keeps every point until the window needs its slot. Forgetting at 3 s
    /// halves the worst flights in wind and turbulence but raises case 2's actuator
    /// activity by half (docs/learning.md), so it is not the default.
    pub max_age: T,
}

/// Default gain L (1/s) of the residual observer of the hybrid and online estimators: the
/// well-tuned observer (`observer_fast`) the GP must beat.
pub const HYBRID_OBSERVER_GAIN: f64 = 30.0;
/// Default learning window of the online estimator (points per axis): what the study
/// flies.
pub const ONLINE_WINDOW: usize = 200;
/// Default insertion threshold on |d̂ − μ| of the online estimator (rad/s²).
pub const ONLINE_ERROR_THRESHOLD: f64 = 0.02;
/// Default shortest time between two insertions on one axis (s).
pub const ONLINE_MIN_INTERVAL: f64 = 0.02;
/// Default largest axis rate at which the online estimator learns (rad/s, 0.11 deg/s:
/// steady flight; at 0.05 rad/s the estimate diverged in case 2, docs/learning.md).
pub const ONLINE_MAX_RATE: f64 = 0.002;

impl<T: Real> Default for LearningConfig<T> {
    /// The online estimator's defaults: [`ONLINE_WINDOW`], [`ONLINE_ERROR_THRESHOLD`],
    /// no insertion on variance (the largest finite threshold), [`ONLINE_MIN_INTERVAL`],
    /// [`ONLINE_MAX_RATE`], [`Removal::Nearest`], no forgetting (`max_age` the largest
    /// finite number).
    fn default() -> Self {
        LearningConfig {
            window: ONLINE_WINDOW,
            error_threshold: c(ONLINE_ERROR_THRESHOLD),
            variance_threshold: largest_finite::<T>(),
            min_interval: c(ONLINE_MIN_INTERVAL),
            max_rate: c(ONLINE_MAX_RATE),
            removal: Removal::Nearest,
            max_age: largest_finite::<T>(),
        }
    }
}

impl<T: Real> LearningConfig<T> {
    pub(crate) fn validated<const CAP: usize>(self) -> Result<Self, Error> {
        if self.window == 0 || self.window >= CAP {
            return Err(Error::invalid("window", Problem::OutOfRange));
        }
        for (name, v) in [
            ("error_threshold", self.error_threshold),
            ("variance_threshold", self.variance_threshold),
            ("min_interval", self.min_interval),
            ("max_rate", self.max_rate),
        ] {
            if finite(name, v)? < T::zero() {
                return Err(Error::invalid(name, Problem::Negative));
            }
        }
        if finite("max_age", self.max_age)? <= T::zero() {
            return Err(Error::invalid("max_age", Problem::NotPositive));
        }
        Ok(self)
    }
}

/// What the learning window did so far, per axis (p, q, r).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LearningStats {
    /// Points inserted.
    pub inserted: [u32; 3],
    /// Points removed to make room.
    pub removed: [u32; 3],
    /// Points refused because the factor would have lost positive definiteness (the
    /// window unchanged).
    pub refused: [u32; 3],
    /// Points forgotten for their age (`max_age`).
    pub forgotten: [u32; 3],
}

#[derive(Debug, Clone)]
pub(crate) struct Learning<T: Real, const CAP: usize> {
    pub(crate) config: LearningConfig<T>,
    pub(crate) next_check: [T; 3],
    pub(crate) stats: LearningStats,
    /// When each point of each axis's model was learnt (s), in the model's order; the
    /// models' own points never expire (the largest finite number).
    pub(crate) learnt_at: [[T; CAP]; 3],
}

/// GP + observer compensation (`hybrid`; with learning, `online`).
///
/// With μ(x) the GP mean, σ²(x) its latent variance, σ_p² its prior variance and m₀ its
/// prior mean (the training targets' mean, `output_offset`), the feed-forward is
///
/// f(x) = m₀ + w (μ(x) − m₀),  w = clamp(1 − σ²(x) / σ_p², 0, 1)
///
/// (the GP where it has data, w → 1; its prior mean far from it, w → 0), and a
/// [`DisturbanceObserver`] estimates the residual r = d − f from the measured rates and
/// the allocated moment:
///
/// d̂ = f(x) + r̂,  r̂ₖ = r̂ₖ₋₁ + (1 − e^{−L Δt}) (yₖ − fₖ₋₁ − r̂ₖ₋₁),
///
/// yₖ the observer's measurement of the lumped disturbance (see its docs). Where the GP
/// knows the disturbance the observer only corrects what it got wrong; away from its data
/// the observer takes over, so the hybrid is never worse than the observer by more than
/// the GP's error over one observer time constant.
///
/// With a [`LearningConfig`] the GP also learns in flight: after each update, at most
/// once per `min_interval` per axis and only while that axis's rate is below `max_rate`
/// (quasi-steady flight, as the offline data), the pair (x, d̂) — the estimate the observer has
/// formed, eq. 41 online — is inserted into the axis's window when |d̂ − μ(x)| exceeds
/// `error_threshold` or σ²(x) exceeds `variance_threshold`; a full window first gives up
/// a point ([`Removal`]). The change of f at x that an insertion makes is taken off r̂,
/// so d̂ stays continuous (a bumpless transfer from the observer to the GP). With a finite
/// `max_age` a point learnt in flight is forgotten once that old, with the same transfer.
#[derive(Debug, Clone)]
pub struct HybridEstimator<
    T: Real,
    const CAP: usize,
    const D: usize,
    R: ResidualEstimator<T> = DisturbanceObserver<T>,
> {
    pub(crate) gp: GpEstimator<T, CAP, D>,
    pub(crate) observer: R,
    pub(crate) learning: Option<Learning<T, CAP>>,
}

/// The estimator of the residual r = d − f a [`HybridEstimator`] puts beside its GP's
/// feed-forward f: Chen's [`DisturbanceObserver`] (the default) or INDI's estimate
/// ([`IndiEstimator`](crate::estimation::IndiEstimator)).
pub trait ResidualEstimator<T: Real> {
    /// The residual's estimate after this step's measurement (no side effect).
    fn residual(&self, input: &EstimatorInput<T>) -> Result<Vector3<T>, Error>;
    /// Advance with this step's measurement and allocated moment `m`, when `known`
    /// (rad/s²) of the disturbance over the coming period is compensated by the
    /// feed-forward: the residual is then d − known.
    fn update_with_known(
        &mut self,
        input: &EstimatorInput<T>,
        m: &Vector3<T>,
        dt: T,
        known: &Vector3<T>,
    ) -> Result<(), Error>;
    /// The known part grew by `delta` after the last update: the residual's estimate gives
    /// it up, so that known + residual stays as it was (a bumpless transfer).
    fn transfer(&mut self, delta: &Vector3<T>);

    /// Advance beside a feed-forward whose sum with this residual was `estimate` this
    /// step: the feed-forward is the estimate less the residual's part (`"estimate"` not
    /// finite is refused). Returns the feed-forward.
    fn update_beside(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Vector3<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<Vector3<T>, Error> {
        let known = estimate - self.residual(input)?;
        for i in 0..3 {
            finite("estimate", known[i])?;
        }
        self.update_with_known(input, m, dt, &known)?;
        Ok(known)
    }
}

impl<T: Real> ResidualEstimator<T> for DisturbanceObserver<T> {
    fn residual(&self, input: &EstimatorInput<T>) -> Result<Vector3<T>, Error> {
        Ok(DisturbanceEstimator::estimate(self, input)?.mean)
    }
    fn update_with_known(
        &mut self,
        input: &EstimatorInput<T>,
        m: &Vector3<T>,
        dt: T,
        known: &Vector3<T>,
    ) -> Result<(), Error> {
        DisturbanceObserver::update_with_known(self, input, m, dt, known)
    }
    fn transfer(&mut self, delta: &Vector3<T>) {
        DisturbanceObserver::transfer(self, delta)
    }
}

impl<T: Real, const CAP: usize, const D: usize, R: ResidualEstimator<T>>
    HybridEstimator<T, CAP, D, R>
{
    /// The GP estimator `gp` (its variance is always computed) with a residual estimator
    /// `observer` (Chen's observer, or INDI); learning in flight when `learning` is given.
    ///
    /// Errors: `"window"` out of range (0, or CAP and above), a threshold or
    /// `"min_interval"` NaN or negative, a model already holding more points than the
    /// window (`"window"` [`Problem::WrongSize`]).
    pub fn new(
        gp: GpEstimator<T, CAP, D>,
        observer: R,
        learning: Option<LearningConfig<T>>,
    ) -> Result<Self, Error> {
        let learning = match learning {
            Some(config) => {
                let config = config.validated::<CAP>()?;
                if gp.models.iter().any(|m| m.len() > config.window) {
                    return Err(Error::invalid("window", Problem::WrongSize));
                }
                Some(Learning {
                    config,
                    next_check: [T::zero(); 3],
                    stats: LearningStats::default(),
                    learnt_at: [[largest_finite::<T>(); CAP]; 3],
                })
            }
            None => None,
        };
        Ok(HybridEstimator {
            gp,
            observer,
            learning,
        })
    }

    /// The models as they are now (with what was learnt).
    pub fn models(&self) -> &[GaussianProcess<T, CAP, D>; 3] {
        self.gp.models()
    }

    /// Whether it learns in flight (`online`, `online_indi`).
    pub fn learns(&self) -> bool {
        self.learning.is_some()
    }

    /// What the learning window did (all zero without learning).
    pub fn learning_stats(&self) -> LearningStats {
        self.learning.as_ref().map(|l| l.stats).unwrap_or_default()
    }

    /// The GP's part of the estimate, the feed-forward f on each axis (rad/s²; with
    /// learning, within the range of the targets each axis's model holds and its prior
    /// mean), and the prediction it came from. Errors: those of the GP's prediction.
    pub fn feed_forward(
        &self,
        input: &EstimatorInput<T>,
    ) -> Result<(Vector3<T>, Estimate<T>), Error> {
        let p = self.gp.predict(input, true)?;
        Ok((self.weighted(&p), p))
    }

    /// The feed-forward of the prediction `p` (see [`Self::feed_forward`]).
    fn weighted(&self, p: &Estimate<T>) -> Vector3<T> {
        let bounded = self.learning.is_some();
        Vector3::from_fn(|axis, _| {
            feed_forward(
                &self.gp.models[axis],
                p.mean[axis],
                p.variance[axis],
                bounded,
            )
        })
    }

    /// Insert (x, target) on `axis` if the trigger fires; returns the change of f at x.
    pub(crate) fn learn(
        &mut self,
        input: &EstimatorInput<T>,
        axis: usize,
        target: T,
    ) -> Result<T, Error> {
        let Some(learning) = self.learning.as_mut() else {
            return Ok(T::zero());
        };
        if input.time < learning.next_check[axis] {
            return Ok(T::zero());
        }
        let config = learning.config;
        let learnt_at = &mut learning.learnt_at[axis];
        let held = self.gp.models[axis].len();
        let expired = expired(&learnt_at[..held], input.time, config.max_age);
        let steady = input.measurement.rates[axis.min(2)].abs() <= config.max_rate;
        if !(steady || expired.is_some()) {
            return Ok(T::zero());
        }
        learning.next_check[axis] = input.time + config.min_interval;
        let x = self.gp.inputs(input, axis);
        let model = &mut self.gp.models[axis];
        let (mut mean, mut var) = model.mean_and_variance(&x, VarianceKind::Latent);
        let before = feed_forward(model, mean, var, true);
        let mut changed = false;
        if let Some(index) = expired {
            // Removing a point needs no pivot: it cannot fail for an index in range.
            if model.remove(index).is_ok() {
                remove_time(learnt_at, index, model.len());
                learning.stats.forgotten[axis] += 1;
                (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
                changed = true;
            }
        }
        // The change of f at x when nothing is inserted (a forgotten point's).
        let forgot = |model: &GaussianProcess<T, CAP, D>, mean, var| {
            if changed {
                feed_forward(model, mean, var, true) - before
            } else {
                T::zero()
            }
        };
        let wrong = (target - mean).abs() > config.error_threshold;
        if !(steady && (wrong || var > config.variance_threshold)) {
            return Ok(forgot(model, mean, var));
        }
        // A full window slides (append into the free slot, then remove): a refused point
        // leaves the window as it was.
        let nearest = match config.removal {
            Removal::Oldest => 0,
            Removal::Nearest => model.most_correlated(&x),
        };
        let n = model.len();
        let inserted = if n >= config.window {
            model.slide(&x, target, nearest).map(|()| true)
        } else {
            model.append(&x, target).map(|()| false)
        };
        match inserted {
            Ok(removed) => {
                learnt_at[n] = input.time;
                if removed {
                    remove_time(learnt_at, nearest, n);
                }
                learning.stats.inserted[axis] += 1;
                learning.stats.removed[axis] += u32::from(removed);
            }
            Err(_) => {
                learning.stats.refused[axis] += 1;
                return Ok(forgot(model, mean, var));
            }
        }
        let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
        Ok(feed_forward(model, mean, var, true) - before)
    }
}

/// The largest finite number of `T`: a threshold or an age that is never reached, and the
/// time the models' own points were "learnt" (they never expire).
fn largest_finite<T: Real>() -> T {
    T::max_value().unwrap_or_else(T::one)
}

/// The point of a window learnt longest ago, if it is older than `max_age` at `now`
/// (`learnt_at`: when each of the window's points was learnt).
fn expired<T: Real>(learnt_at: &[T], now: T, max_age: T) -> Option<usize> {
    let (index, &oldest) = learnt_at
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.partial_cmp(b.1).unwrap_or(core::cmp::Ordering::Equal))?;
    (now - oldest > max_age).then_some(index)
}

/// Point `index` left a window that now holds `n` points: the later times move down.
fn remove_time<T: Real>(learnt_at: &mut [T], index: usize, n: usize) {
    learnt_at.copy_within(index + 1..=n, index);
}

/// The feed-forward m₀ + w (μ − m₀) of [`HybridEstimator`], with the variance-aware
/// weight w = clamp(1 − σ² / σ_p², 0, 1); `bounded` (learning in flight): clamped to the
/// range of the targets the model holds, so that what it learns never feeds forward more
/// than the largest disturbance it was shown.
pub(crate) fn feed_forward<T: Real, const CAP: usize, const D: usize>(
    model: &GaussianProcess<T, CAP, D>,
    mean: T,
    variance: T,
    bounded: bool,
) -> T {
    let w = (T::one() - variance / model.prior_variance())
        .max(T::zero())
        .min(T::one());
    let m0 = model.normalisation().output_offset;
    let f = m0 + w * (mean - m0);
    match model.target_range() {
        Some((lo, hi)) if bounded => f.max(lo.min(m0)).min(hi.max(m0)),
        _ => f,
    }
}

impl<T: Real, const CAP: usize, const D: usize, R: ResidualEstimator<T>> DisturbanceEstimator<T>
    for HybridEstimator<T, CAP, D, R>
{
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        // Between two predictions (the GP's prediction interval) the feed-forward and its
        // variance are held; the residual estimator runs every step.
        let (ff, variance) = match self.gp.hold.held() {
            Some(held) => (held.mean, held.variance),
            None => {
                let p = self.gp.held_or_predict(input, true)?;
                (self.weighted(&p), p.variance)
            }
        };
        let residual = self.observer.residual(input)?;
        Ok(Estimate {
            mean: ff + residual,
            variance,
        })
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        let ff = self.observer.update_beside(input, &estimate.mean, m, dt)?;
        self.gp.record_moment(m, dt)?;
        self.gp.hold.advance(&ff, &estimate.variance);
        if self.learning.is_some() {
            let total = estimate.mean;
            let mut delta = Vector3::zeros();
            for axis in 0..3 {
                delta[axis] = self.learn(input, axis, total[axis])?;
            }
            // The feed-forward at x grew by delta: the residual gives it up (and a held
            // feed-forward takes it).
            self.observer.transfer(&delta);
            self.gp.hold.mean += delta;
        }
        Ok(())
    }
}

/// The hybrid's structure with a perfect learner: the plant's true lumped disturbance (a
/// [`TruthEstimator`]) as the feed-forward, and a residual estimator `R` beside it (INDI
/// or Chen's observer) as a [`HybridEstimator`] puts one beside its GP. d̂ = truth + the
/// residual's estimate of d − truth. A reference, never flown (a flight computer has no
/// truth; [`DisturbanceEstimator::estimate`] then refuses as the truth does): what any
/// learnt feed-forward with that fallback achieves at best, so the fallback's own error
/// (its answer to sensor noise and delay, with nothing left to estimate) is measured
/// apart from the learner's.
#[derive(Debug, Clone)]
pub struct TruthFeedForward<T: Real, R: ResidualEstimator<T>> {
    truth: TruthEstimator<T>,
    residual: R,
}

impl<T: Real, R: ResidualEstimator<T>> TruthFeedForward<T, R> {
    /// The truth of this step as the feed-forward, with `residual` beside it.
    pub fn new(residual: R) -> Self {
        TruthFeedForward {
            truth: TruthEstimator::new(),
            residual,
        }
    }
}

impl<T: Real, R: ResidualEstimator<T>> DisturbanceEstimator<T> for TruthFeedForward<T, R> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let known = self.truth.estimate(input)?.mean;
        Ok(Estimate::point(known + self.residual.residual(input)?))
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        self.residual.update_beside(input, &estimate.mean, m, dt)?;
        self.truth.update(input, estimate, m, dt)
    }

    fn wants_truth(&self) -> bool {
        true
    }

    fn observe_truth(&mut self, disturbance: &Vector3<T>) {
        self.truth.observe_truth(disturbance);
    }
}
