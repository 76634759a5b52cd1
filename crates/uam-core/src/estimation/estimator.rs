//! Disturbance estimators that plug into the inner loop (eqs. 28-30) through one small
//! interface, [`DisturbanceEstimator`]. All are allocation-free and fit for a flight
//! computer.
//!
//! * [`NoEstimate`]: the baseline autopilot, d̂ = 0.
//! * [`Oracle`]: the injected disturbance, for reference only.
//! * [`DisturbanceObserver`]: the nonlinear disturbance observer of Chen (2004).
//! * [`GpEstimator`]: one Gaussian process per axis (section 3.2); posterior mean as d̂,
//!   posterior variance alongside.

use crate::error::{Error, Problem, finite, positive};
use crate::gp::{GaussianProcess, VarianceKind};
use crate::vehicle::Measurement;
use crate::vehicle::VehicleParams;
use crate::{Real, c};
use nalgebra::{SVector, Vector3};

/// What an estimator sees each control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorInput<T: Real> {
    /// Time (s).
    pub time: T,
    /// The measurement the autopilot uses.
    pub measurement: Measurement<T>,
    /// The attitude command (rad).
    pub command: Vector3<T>,
}

/// An estimate of the disturbance on the rate dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<T: Real> {
    /// d̂ (rad/s²).
    pub mean: Vector3<T>,
    /// Variance of d̂ ((rad/s²)²) where the estimator has one, else zero.
    pub variance: Vector3<T>,
}

impl<T: Real> Estimate<T> {
    /// A point estimate without variance.
    pub fn point(mean: Vector3<T>) -> Self {
        Estimate {
            mean,
            variance: Vector3::zeros(),
        }
    }
}

/// A disturbance estimator for the inner loop. Each control step: [`estimate`] for this
/// step's measurement (it changes nothing: calling it twice gives the same answer), then,
/// after allocation, [`update`] with the same input and the estimate it gave, which
/// advances the estimator's state.
///
/// [`estimate`]: DisturbanceEstimator::estimate
/// [`update`]: DisturbanceEstimator::update
pub trait DisturbanceEstimator<T: Real> {
    /// The estimate to use in this control step; no side effect.
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error>;

    /// After allocation: advance the state with this step's input, the `estimate` that
    /// [`DisturbanceEstimator::estimate`] returned for it (so that it is not computed
    /// twice), and the moment the allocator actually produced (not the one requested, so
    /// that an observer does not wind up while the rotors saturate).
    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        _allocated_moment: &Vector3<T>,
        _dt: T,
    ) -> Result<(), Error> {
        Ok(())
    }
}

impl<T: Real, E: DisturbanceEstimator<T> + ?Sized> DisturbanceEstimator<T> for &mut E {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        (**self).estimate(input)
    }
    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        (**self).update(input, estimate, m, dt)
    }
}

/// No compensation: the baseline autopilot.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoEstimate;

impl<T: Real> DisturbanceEstimator<T> for NoEstimate {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(Vector3::zeros()))
    }
}

/// The injected disturbance itself (rad/s²): a reference for what perfect knowledge of
/// the disturbance achieves. With an inertia error it is *not* the whole lumped
/// disturbance the model sees.
#[derive(Debug, Clone, Copy)]
pub struct Oracle<T: Real>(pub Vector3<T>);

impl<T: Real> DisturbanceEstimator<T> for Oracle<T> {
    fn estimate(&self, _input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(self.0))
    }
}

/// The nonlinear disturbance observer of Chen (2004) on the rate dynamics
/// ω̇ = f(ω) + I⁻¹M + d, with f(ω) = −I⁻¹(ω × Iω) from the autopilot's model:
///
/// d̂ = z + p(ω), ż = −L z − L(p(ω) + f(ω) + I⁻¹M), p(ω) = L ω,
///
/// so that the estimation error obeys d̂̇ = L (d − d̂): d̂ = L/(s + L) · d per axis.
/// Implemented in that error form, discretised exactly over each control period:
/// d̂ₖ = d̂ₖ₋₁ + (1 − e^{−L Δt}) (yₖ − d̂ₖ₋₁), with yₖ = (ωₖ − ωₖ₋₁)/Δt − f(ωₖ₋₁) − I⁻¹Mₖ₋₁
/// from the measured rates and the moment actually allocated. Configuration (model, gain)
/// is separate from the state (previous rates and moment, estimate), which
/// [`DisturbanceObserver::reset`] clears. [`DisturbanceEstimator::estimate`] returns the
/// d̂ₖ that this step's rates give without storing it; [`DisturbanceEstimator::update`]
/// integrates it and records the step's rates and allocated moment.
#[derive(Debug, Clone, Copy)]
pub struct DisturbanceObserver<T: Real> {
    model: VehicleParams<T>,
    gain: Vector3<T>,
    state: Option<ObserverState<T>>,
    estimate: Vector3<T>,
}

#[derive(Debug, Clone, Copy)]
struct ObserverState<T: Real> {
    rates: Vector3<T>,
    moment: Vector3<T>,
    dt: T,
    /// The part of the disturbance over the last step that is already known (the GP's
    /// feed-forward of a [`HybridEstimator`]); the observer estimates the rest.
    known: Vector3<T>,
}

/// Default observer gain L (1/s) on each axis: a 0.1 s time constant, as fast as the
/// inner loop (an assumption; the paper does not give Chen's gain).
pub const OBSERVER_GAIN: f64 = 10.0;

impl<T: Real> DisturbanceObserver<T> {
    /// An observer for the autopilot's vehicle `model` with gain `gain` = (L_p, L_q, L_r).
    pub fn new(model: &VehicleParams<T>, gain: Vector3<T>) -> Result<Self, Error> {
        const FIELDS: [&str; 3] = ["observer_gain[0]", "observer_gain[1]", "observer_gain[2]"];
        for i in 0..3 {
            positive(FIELDS[i], gain[i])?;
        }
        let model = model.validated()?;
        Ok(DisturbanceObserver {
            model,
            gain,
            state: None,
            estimate: Vector3::zeros(),
        })
    }

    /// Forget the history: the next estimate starts from zero.
    pub fn reset(&mut self) {
        self.state = None;
        self.estimate = Vector3::zeros();
    }
}

impl<T: Real> DisturbanceObserver<T> {
    /// d̂ after this step's measured rates: the discrete update of the error form
    /// (see the type's docs), not stored.
    fn advanced(&self, rates: &Vector3<T>) -> Vector3<T> {
        match self.state {
            Some(prev) => {
                let modelled = self.model.angular_acceleration(&prev.rates, &prev.moment);
                let y = (rates - prev.rates) / prev.dt - modelled - prev.known;
                let blend = (self.gain * (-prev.dt)).map(|x| T::one() - x.exp());
                self.estimate + blend.component_mul(&(y - self.estimate))
            }
            None => self.estimate,
        }
    }
}

impl<T: Real> DisturbanceEstimator<T> for DisturbanceObserver<T> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        Ok(Estimate::point(self.advanced(&input.measurement.rates)))
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        self.update_with_known(input, m, dt, &Vector3::zeros())
    }
}

impl<T: Real> DisturbanceObserver<T> {
    /// [`DisturbanceEstimator::update`] when the part `known` (rad/s²) of the disturbance
    /// over the coming step is compensated by other means: the observer then estimates
    /// the rest, d − known (the residual observer of [`HybridEstimator`]).
    pub fn update_with_known(
        &mut self,
        input: &EstimatorInput<T>,
        m: &Vector3<T>,
        dt: T,
        known: &Vector3<T>,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        let rates = input.measurement.rates;
        for i in 0..3 {
            finite("rates", rates[i])?;
            finite("allocated_moment", m[i])?;
            finite("known", known[i])?;
        }
        self.estimate = self.advanced(&rates);
        self.state = Some(ObserverState {
            rates,
            moment: *m,
            dt,
            known: *known,
        });
        Ok(())
    }

    /// The known part grew by `delta` (rad/s²) after the last update: the estimate of the
    /// rest gives it up, so that known + estimate stays as it was.
    fn transfer(&mut self, delta: &Vector3<T>) {
        self.estimate -= delta;
        if let Some(state) = self.state.as_mut() {
            state.known += delta;
        }
    }

    /// The current estimate d̂ (after the last update).
    pub fn current(&self) -> Vector3<T> {
        self.estimate
    }
}

/// An input of a disturbance GP: which measured or commanded quantity. `#[repr(u8)]`
/// with `VelocityU = 0`, so that a zero byte is a valid value (see [`GpEstimator`] on
/// zeroed storage).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Feature {
    /// Body velocity u, v, w (m/s).
    VelocityU = 0,
    /// Body velocity v (m/s).
    VelocityV,
    /// Body velocity w (m/s).
    VelocityW,
    /// Roll φ (rad).
    Roll,
    /// Pitch θ (rad).
    Pitch,
    /// Yaw ψ (rad).
    Yaw,
    /// Body rate p (rad/s).
    RateP,
    /// Body rate q (rad/s).
    RateQ,
    /// Body rate r (rad/s).
    RateR,
    /// Roll command φ_c (rad).
    RollCommand,
    /// Pitch command θ_c (rad).
    PitchCommand,
    /// Yaw command ψ_c (rad).
    YawCommand,
    /// The attitude command of the GP's own axis (φ_c, θ_c or ψ_c) (rad).
    AxisCommand,
    /// The body rate of the GP's own axis (p, q or r) (rad/s).
    AxisRate,
    /// Roll moment L acting now as the model sees it (N·m): the moments allocated up to
    /// the previous control step passed through the rotor lag (see
    /// [`GpEstimator::with_actuator_lag`]); one step late, so the estimate does not
    /// depend on itself.
    MomentRoll,
    /// Pitch moment M acting now as the model sees it (N·m), as [`Feature::MomentRoll`].
    MomentPitch,
    /// Yaw moment N acting now as the model sees it (N·m), as [`Feature::MomentRoll`].
    MomentYaw,
    /// The moment of the GP's own axis acting now as the model sees it (N·m): with an
    /// inertia error the lumped disturbance d + M (1/I − 1/Î) depends on it.
    AxisMoment,
}

/// The inputs of eq. 38: (u, v, w, φ, θ, ψ, that axis's command).
pub const PAPER_FEATURES: [Feature; 7] = [
    Feature::VelocityU,
    Feature::VelocityV,
    Feature::VelocityW,
    Feature::Roll,
    Feature::Pitch,
    Feature::Yaw,
    Feature::AxisCommand,
];

impl Feature {
    /// Every feature, in the order of [`Feature::name`]'s names.
    pub const ALL: [Feature; 18] = [
        Feature::VelocityU,
        Feature::VelocityV,
        Feature::VelocityW,
        Feature::Roll,
        Feature::Pitch,
        Feature::Yaw,
        Feature::RateP,
        Feature::RateQ,
        Feature::RateR,
        Feature::RollCommand,
        Feature::PitchCommand,
        Feature::YawCommand,
        Feature::AxisCommand,
        Feature::AxisRate,
        Feature::MomentRoll,
        Feature::MomentPitch,
        Feature::MomentYaw,
        Feature::AxisMoment,
    ];

    /// The short name used by the Python data sets: u, v, w, phi, theta, psi, p, q, r,
    /// phi_c, theta_c, psi_c, command, rate, moment_l, moment_m, moment_n, moment.
    pub const fn name(self) -> &'static str {
        match self {
            Feature::VelocityU => "u",
            Feature::VelocityV => "v",
            Feature::VelocityW => "w",
            Feature::Roll => "phi",
            Feature::Pitch => "theta",
            Feature::Yaw => "psi",
            Feature::RateP => "p",
            Feature::RateQ => "q",
            Feature::RateR => "r",
            Feature::RollCommand => "phi_c",
            Feature::PitchCommand => "theta_c",
            Feature::YawCommand => "psi_c",
            Feature::AxisCommand => "command",
            Feature::AxisRate => "rate",
            Feature::MomentRoll => "moment_l",
            Feature::MomentPitch => "moment_m",
            Feature::MomentYaw => "moment_n",
            Feature::AxisMoment => "moment",
        }
    }

    /// The feature called `name` (see [`Feature::name`]).
    pub fn from_name(name: &str) -> Option<Feature> {
        Feature::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The value of this feature for `axis` (0, 1, 2 = p, q, r) given this step's input
    /// and the moment acting (the allocated moments through the rotor lag, up to the
    /// previous step).
    pub fn value<T: Real>(
        self,
        input: &EstimatorInput<T>,
        axis: usize,
        previous_moment: &Vector3<T>,
    ) -> T {
        let m = &input.measurement;
        let axis = axis.min(2);
        match self {
            Feature::VelocityU => m.velocity.x,
            Feature::VelocityV => m.velocity.y,
            Feature::VelocityW => m.velocity.z,
            Feature::Roll => m.euler.x,
            Feature::Pitch => m.euler.y,
            Feature::Yaw => m.euler.z,
            Feature::RateP => m.rates.x,
            Feature::RateQ => m.rates.y,
            Feature::RateR => m.rates.z,
            Feature::RollCommand => input.command.x,
            Feature::PitchCommand => input.command.y,
            Feature::YawCommand => input.command.z,
            Feature::AxisCommand => input.command[axis],
            Feature::AxisRate => m.rates[axis],
            Feature::MomentRoll => previous_moment.x,
            Feature::MomentPitch => previous_moment.y,
            Feature::MomentYaw => previous_moment.z,
            Feature::AxisMoment => previous_moment[axis],
        }
    }
}

/// GPR disturbance estimation (section 3.2): one GP per axis (p, q, r) holding up to
/// `CAP` training points of up to `D` inputs; d̂ is the posterior mean (eq. 50), and, when
/// asked for, the latent posterior variance (eq. 51) is reported alongside. The only state
/// is the moment acting, for the moment features: m ← c + (m − c) e^{−Δt/τ} after each
/// step with the allocated moment c (held over the step) and the rotor time constant τ
/// (τ = 0: the moment allocated in the previous step); zero at the start.
///
/// Zeroed storage: all-zero bytes are a valid value (three empty models, which
/// [`GpEstimator::load`] then fills in place); keep every field an integer, scalar, bool,
/// array of those, [`GaussianProcess`] or [`Feature`].
#[derive(Debug, Clone)]
pub struct GpEstimator<T: Real, const CAP: usize, const D: usize> {
    models: [GaussianProcess<T, CAP, D>; 3],
    features: [Feature; D],
    with_variance: bool,
    actuator_time_constant: T,
    previous_moment: Vector3<T>,
}

impl<T: Real, const CAP: usize, const D: usize> GpEstimator<T, CAP, D> {
    /// Three fitted models (p, q, r axes) sharing the input `features`, one per model
    /// input. Errors: `"features"` [`Problem::WrongSize`] when their number differs from
    /// a model's input count.
    pub fn new(
        models: [GaussianProcess<T, CAP, D>; 3],
        features: &[Feature],
        with_variance: bool,
    ) -> Result<Self, Error> {
        let mut estimator = GpEstimator {
            models,
            features: [Feature::AxisCommand; D],
            with_variance,
            actuator_time_constant: T::zero(),
            previous_moment: Vector3::zeros(),
        };
        estimator.configure(features, with_variance)?;
        Ok(estimator)
    }

    /// The same estimator with the moment features passed through the rotors'
    /// first-order lag of time constant `tau` (s, ≥ 0; the model's
    /// [`VehicleParams`]`::actuator_time_constant`), as the training data were.
    pub fn with_actuator_lag(mut self, tau: T) -> Result<Self, Error> {
        self.set_actuator_lag(tau)?;
        Ok(self)
    }

    /// [`Self::new`] and [`Self::with_actuator_lag`] in place, into this estimator's
    /// storage: no model-sized value on the stack (for storage of its own, e.g. a C
    /// caller's, zero-filled first: all-zero bytes are a valid `GpEstimator`, as for
    /// [`GaussianProcess`]). `load(axis, model)` loads the model of axis 0, 1, 2 (p, q, r)
    /// into its slot, typically with [`GaussianProcess::load_parts`]; then `features`,
    /// `with_variance` and `actuator_time_constant` are checked and set as `new` and
    /// `with_actuator_lag` do, and the moment state starts from zero. Errors: the first of
    /// `load`'s, then those of `new` and `with_actuator_lag`; the estimator must then be
    /// loaded again before use.
    pub fn load(
        &mut self,
        features: &[Feature],
        with_variance: bool,
        actuator_time_constant: T,
        mut load: impl FnMut(usize, &mut GaussianProcess<T, CAP, D>) -> Result<(), Error>,
    ) -> Result<(), Error> {
        for (axis, model) in self.models.iter_mut().enumerate() {
            load(axis, model)?;
        }
        self.configure(features, with_variance)?;
        self.set_actuator_lag(actuator_time_constant)
    }

    /// Check `features` against the models and set them, `with_variance`, and a zero
    /// moment state.
    fn configure(&mut self, features: &[Feature], with_variance: bool) -> Result<(), Error> {
        if features.is_empty()
            || features.len() > D
            || self.models.iter().any(|m| m.dim() != features.len())
        {
            return Err(Error::invalid("features", Problem::WrongSize));
        }
        self.features = [Feature::AxisCommand; D];
        self.features[..features.len()].copy_from_slice(features);
        self.with_variance = with_variance;
        self.previous_moment = Vector3::zeros();
        Ok(())
    }

    fn set_actuator_lag(&mut self, tau: T) -> Result<(), Error> {
        if finite("actuator_time_constant", tau)? < T::zero() {
            return Err(Error::invalid("actuator_time_constant", Problem::Negative));
        }
        self.actuator_time_constant = tau;
        Ok(())
    }

    /// Back to the start of a flight: the moment state zero; the models and settings are
    /// kept.
    pub fn reset(&mut self) {
        self.previous_moment = Vector3::zeros();
    }

    /// The input features.
    pub fn features(&self) -> &[Feature] {
        &self.features[..self.models[0].dim()]
    }

    /// The three models (p, q, r).
    pub fn models(&self) -> &[GaussianProcess<T, CAP, D>; 3] {
        &self.models
    }

    /// The input vector of `axis` for this step (zero beyond the features).
    pub fn inputs(&self, input: &EstimatorInput<T>, axis: usize) -> SVector<T, D> {
        let dim = self.models[0].dim();
        SVector::<T, D>::from_fn(|k, _| {
            if k < dim {
                self.features[k].value(input, axis, &self.previous_moment)
            } else {
                T::zero()
            }
        })
    }

    /// Mean and (if `with_variance`, else zero) latent variance on every axis.
    fn predict(
        &self,
        input: &EstimatorInput<T>,
        with_variance: bool,
    ) -> Result<Estimate<T>, Error> {
        let mut out = Estimate::point(Vector3::zeros());
        for axis in 0..3 {
            let x = self.inputs(input, axis);
            for &v in x.iter() {
                finite("gp input", v)?;
            }
            let model = &self.models[axis];
            if with_variance {
                let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
                out.mean[axis] = mean;
                out.variance[axis] = var;
            } else {
                out.mean[axis] = model.mean(&x);
            }
        }
        Ok(out)
    }

    fn record_moment(&mut self, m: &Vector3<T>, dt: T) -> Result<(), Error> {
        for i in 0..3 {
            finite("allocated_moment", m[i])?;
        }
        let tau = self.actuator_time_constant;
        self.previous_moment = if tau > T::zero() {
            m + (self.previous_moment - m) * (-dt / tau).exp()
        } else {
            *m
        };
        Ok(())
    }
}

impl<T: Real, const CAP: usize, const D: usize> DisturbanceEstimator<T> for GpEstimator<T, CAP, D> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        self.predict(input, self.with_variance)
    }

    fn update(
        &mut self,
        _input: &EstimatorInput<T>,
        _estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        positive("dt", dt)?;
        self.record_moment(m, dt)
    }
}

/// An estimator of scalar `S` (e.g. an `f32` [`GpEstimator`], as a single-precision
/// flight computer holds it) inside a loop of scalar `T` (e.g. the `f64` simulation):
/// every input is converted down to `S` (rounded to nearest), the estimate is computed
/// and advanced entirely in `S`, and the estimate and variance are converted up to `T`
/// (exactly, when `T` holds every `S`). So a flight with it differs from one with the `T`
/// estimator only by the estimator's precision. No allocation, no state of its own: the
/// estimate that [`DisturbanceEstimator::update`] receives is converted down again, which
/// gives back the inner estimator's own estimate exactly when `S → T → S` round-trips
/// (f32 → f64 → f32 does).
#[derive(Debug, Clone)]
pub struct Narrowed<S, E> {
    inner: E,
    scalar: core::marker::PhantomData<fn() -> S>,
}

impl<S: Real, E: DisturbanceEstimator<S>> Narrowed<S, E> {
    /// Run `inner` (an estimator of scalar `S`) in a loop of another scalar.
    pub fn new(inner: E) -> Self {
        Narrowed {
            inner,
            scalar: core::marker::PhantomData,
        }
    }

    /// The estimator inside.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

/// `x` in the scalar `S`, rounded to nearest, by way of f64 (exact for f32 and f64, so
/// f64 → f32 rounds once and f32 → f64 is exact).
fn cast<T: Real, S: Real>(x: T) -> S {
    nalgebra::convert::<f64, S>(nalgebra::convert_unchecked::<T, f64>(x))
}

fn down3<T: Real, S: Real>(v: &Vector3<T>) -> Vector3<S> {
    v.map(cast)
}

fn down_input<T: Real, S: Real>(input: &EstimatorInput<T>) -> EstimatorInput<S> {
    let m = &input.measurement;
    EstimatorInput {
        time: cast(input.time),
        measurement: Measurement {
            euler: down3(&m.euler),
            rates: down3(&m.rates),
            velocity: down3(&m.velocity),
        },
        command: down3(&input.command),
    }
}

impl<T: Real, S: Real, E: DisturbanceEstimator<S>> DisturbanceEstimator<T> for Narrowed<S, E> {
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let e = self.inner.estimate(&down_input(input))?;
        Ok(Estimate {
            mean: e.mean.map(cast),
            variance: e.variance.map(cast),
        })
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        allocated_moment: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        let estimate = Estimate {
            mean: down3(&estimate.mean),
            variance: down3(&estimate.variance),
        };
        self.inner.update(
            &down_input(input),
            &estimate,
            &down3(allocated_moment),
            cast(dt),
        )
    }
}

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
/// steady flight; at 0.05 rad/s the estimate diverged in case 2, README).
pub const ONLINE_MAX_RATE: f64 = 0.002;

impl<T: Real> Default for LearningConfig<T> {
    /// The online estimator's defaults: [`ONLINE_WINDOW`], [`ONLINE_ERROR_THRESHOLD`],
    /// no insertion on variance (the largest finite threshold), [`ONLINE_MIN_INTERVAL`],
    /// [`ONLINE_MAX_RATE`], [`Removal::Nearest`].
    fn default() -> Self {
        LearningConfig {
            window: ONLINE_WINDOW,
            error_threshold: c(ONLINE_ERROR_THRESHOLD),
            variance_threshold: T::max_value().unwrap_or_else(T::one),
            min_interval: c(ONLINE_MIN_INTERVAL),
            max_rate: c(ONLINE_MAX_RATE),
            removal: Removal::Nearest,
        }
    }
}

impl<T: Real> LearningConfig<T> {
    fn validated<const CAP: usize>(self) -> Result<Self, Error> {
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
}

#[derive(Debug, Clone, Copy)]
struct Learning<T: Real> {
    config: LearningConfig<T>,
    next_check: [T; 3],
    stats: LearningStats,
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
/// so d̂ stays continuous (a bumpless transfer from the observer to the GP).
#[derive(Debug, Clone)]
pub struct HybridEstimator<T: Real, const CAP: usize, const D: usize> {
    gp: GpEstimator<T, CAP, D>,
    observer: DisturbanceObserver<T>,
    learning: Option<Learning<T>>,
}

impl<T: Real, const CAP: usize, const D: usize> HybridEstimator<T, CAP, D> {
    /// The GP estimator `gp` (its variance is always computed) with a residual observer
    /// `observer`; learning in flight when `learning` is given.
    ///
    /// Errors: `"window"` out of range (0, or CAP and above), a threshold or
    /// `"min_interval"` NaN or negative, a model already holding more points than the
    /// window (`"window"` [`Problem::WrongSize`]).
    pub fn new(
        gp: GpEstimator<T, CAP, D>,
        observer: DisturbanceObserver<T>,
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

    /// What the learning window did (all zero without learning).
    pub fn learning_stats(&self) -> LearningStats {
        self.learning.map(|l| l.stats).unwrap_or_default()
    }

    /// The feed-forward f on each axis and the prediction it came from.
    fn feed_forward(&self, input: &EstimatorInput<T>) -> Result<(Vector3<T>, Estimate<T>), Error> {
        let p = self.gp.predict(input, true)?;
        let mut ff = Vector3::zeros();
        for axis in 0..3 {
            ff[axis] = feed_forward(&self.gp.models[axis], p.mean[axis], p.variance[axis]);
        }
        Ok((ff, p))
    }

    /// Insert (x, target) on `axis` if the trigger fires; returns the change of f at x.
    fn learn(&mut self, input: &EstimatorInput<T>, axis: usize, target: T) -> Result<T, Error> {
        let Some(learning) = self.learning.as_mut() else {
            return Ok(T::zero());
        };
        if input.time < learning.next_check[axis] {
            return Ok(T::zero());
        }
        let config = learning.config;
        if input.measurement.rates[axis.min(2)].abs() > config.max_rate {
            return Ok(T::zero());
        }
        learning.next_check[axis] = input.time + config.min_interval;
        let x = self.gp.inputs(input, axis);
        let model = &mut self.gp.models[axis];
        let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
        let before = feed_forward(model, mean, var);
        let wrong = (target - mean).abs() > config.error_threshold;
        if !(wrong || var > config.variance_threshold) {
            return Ok(T::zero());
        }
        // A full window slides (append into the free slot, then remove): a refused point
        // leaves the window as it was.
        let nearest = match config.removal {
            Removal::Oldest => 0,
            Removal::Nearest => model.most_correlated(&x),
        };
        let inserted = if model.len() >= config.window {
            model.slide(&x, target, nearest).map(|()| true)
        } else {
            model.append(&x, target).map(|()| false)
        };
        match inserted {
            Ok(removed) => {
                learning.stats.inserted[axis] += 1;
                learning.stats.removed[axis] += u32::from(removed);
            }
            Err(_) => {
                learning.stats.refused[axis] += 1;
                return Ok(T::zero());
            }
        }
        let (mean, var) = model.mean_and_variance(&x, VarianceKind::Latent);
        Ok(feed_forward(model, mean, var) - before)
    }
}

/// The feed-forward m₀ + w (μ − m₀) of [`HybridEstimator`], with the variance-aware
/// weight w = clamp(1 − σ² / σ_p², 0, 1).
fn feed_forward<T: Real, const CAP: usize, const D: usize>(
    model: &GaussianProcess<T, CAP, D>,
    mean: T,
    variance: T,
) -> T {
    let w = (T::one() - variance / model.prior_variance())
        .max(T::zero())
        .min(T::one());
    let m0 = model.normalisation().output_offset;
    m0 + w * (mean - m0)
}

impl<T: Real, const CAP: usize, const D: usize> DisturbanceEstimator<T>
    for HybridEstimator<T, CAP, D>
{
    fn estimate(&self, input: &EstimatorInput<T>) -> Result<Estimate<T>, Error> {
        let (ff, p) = self.feed_forward(input)?;
        let residual = self.observer.estimate(input)?.mean;
        Ok(Estimate {
            mean: ff + residual,
            variance: p.variance,
        })
    }

    fn update(
        &mut self,
        input: &EstimatorInput<T>,
        estimate: &Estimate<T>,
        m: &Vector3<T>,
        dt: T,
    ) -> Result<(), Error> {
        // The feed-forward of this step is the estimate less the observer's part.
        let ff = estimate.mean - self.observer.estimate(input)?.mean;
        for i in 0..3 {
            finite("estimate", ff[i])?;
        }
        self.observer.update_with_known(input, m, dt, &ff)?;
        self.gp.record_moment(m, dt)?;
        if self.learning.is_some() {
            let total = estimate.mean;
            let mut delta = Vector3::zeros();
            for axis in 0..3 {
                delta[axis] = self.learn(input, axis, total[axis])?;
            }
            // The feed-forward at x grew by delta: the residual gives it up.
            self.observer.transfer(&delta);
        }
        Ok(())
    }
}
